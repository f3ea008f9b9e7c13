#include "pickplace/core/yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "pickplace/core/error.h"

namespace pickplace {
namespace {

using ::testing::HasSubstr;

// Expects `fn` to throw pickplace::Error whose message contains every string in `parts`.
template <typename F>
void ExpectErrorMentions(F fn, std::initializer_list<const char*> parts) {
  try {
    fn();
    FAIL() << "expected pickplace::Error";
  } catch (const Error& e) {
    for (const char* part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

TEST(YamlNodeTest, ReadsNestedValues) {
  const YamlNode root =
      YamlNode::LoadString("a: {b: [1.5, 2, 3]}\nname: arm\nn: 4\nflag: true", "test.yaml");
  EXPECT_EQ(root["a"]["b"].AsDoubles(3), (std::vector<double>{1.5, 2, 3}));
  EXPECT_EQ(root["name"].AsString(), "arm");
  EXPECT_EQ(root["n"].AsInt(), 4);
  EXPECT_TRUE(root["flag"].AsBool());
  EXPECT_EQ(root["a"]["b"].At(2).path(), "a.b[2]");
  EXPECT_FALSE(root.Find("missing").has_value());
}

TEST(YamlNodeTest, DuplicateKeysAreRefusedWithTheirLine) {
  ExpectErrorMentions([] { YamlNode::LoadString("a: 1\nb: 2\na: 3\n", "cell.yaml"); },
                      {"cell.yaml:3", "duplicate key 'a'"});
  ExpectErrorMentions(
      [] { YamlNode::LoadString("bins:\n  - {color: red, color: blue}\n", "cell.yaml"); },
      {"cell.yaml:2", "duplicate key 'color'"});
  EXPECT_NO_THROW(YamlNode::LoadString("a: {x: 1}\nb: {x: 2}\n", "ok.yaml"));
}

TEST(YamlNodeTest, AliasBombsAreRefused) {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i) {
    text += fmt::format("a{}: &a{} [", i, i);
    for (int k = 0; k < 10; ++k) text += fmt::format("{}*a{}", k ? ", " : "", i - 1);
    text += "]\n";
  }
  ExpectErrorMentions([&] { YamlNode::LoadString(text, "bomb.yaml"); }, {"bomb.yaml", "values"});
}

TEST(YamlNodeTest, MissingFieldNamesFileAndPath) {
  const YamlNode root = YamlNode::LoadString("a: {b: 1}", "robot.yaml");
  ExpectErrorMentions([&] { root["a"]["c"].AsDouble(); }, {"robot.yaml", "a.c", "missing"});
}

TEST(YamlNodeTest, RejectsNanInfinityAndText) {
  const YamlNode root = YamlNode::LoadString("x: .nan\ny: .inf\nz: hello", "f.yaml");
  ExpectErrorMentions([&] { root["x"].AsDouble(); }, {"f.yaml", "'x'", "finite", "nan"});
  ExpectErrorMentions([&] { root["y"].AsDouble(); }, {"'y'", "finite"});
  ExpectErrorMentions([&] { root["z"].AsDouble(); }, {"'z'", "hello"});
}

TEST(YamlNodeTest, RangeAndSizeChecks) {
  const YamlNode root = YamlNode::LoadString("x: 5\nv: [1, 2]", "f.yaml");
  EXPECT_EQ(root["x"].AsDoubleInRange(0, 10), 5);
  ExpectErrorMentions([&] { root["x"].AsDoubleInRange(0, 1); }, {"'x'", "within"});
  ExpectErrorMentions([&] { root["v"].AsDoubles(3); }, {"'v'", "3 numbers"});
  ExpectErrorMentions([&] { root["v"].At(5); }, {"index 5"});
}

TEST(YamlNodeTest, InvalidYamlAndEmptyFile) {
  ExpectErrorMentions([] { YamlNode::LoadString("a: [1, 2", "bad.yaml"); }, {"bad.yaml", "YAML"});
  ExpectErrorMentions([] { YamlNode::LoadString("", "empty.yaml"); }, {"empty.yaml", "empty"});
  ExpectErrorMentions([] { YamlNode::LoadFile("/nonexistent/x.yaml"); },
                      {"/nonexistent/x.yaml", "not found"});
}

TEST(YamlNodeTest, PoseRoundTripAndValidation) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(50, -100, 3.25);
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "pose" << YAML::Value;
  EmitPose(out, pose);
  out << YAML::EndMap;
  const YamlNode root = YamlNode::LoadString(out.c_str(), "pose.yaml");
  const Eigen::Isometry3d read = root["pose"].AsPose();
  EXPECT_LT((read.matrix() - pose.matrix()).cwiseAbs().maxCoeff(), 1e-12);

  const YamlNode bad = YamlNode::LoadString(
      "p: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
      "q: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n"
      "m: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
      "pose.yaml");
  ExpectErrorMentions([&] { bad["p"].AsPose(); }, {"'p'", "not a rotation"});
  ExpectErrorMentions([&] { bad["q"].AsPose(); }, {"'q'", "last row"});
  ExpectErrorMentions([&] { bad["m"].AsPose(); }, {"'m'", "not a rotation"});
}

}  // namespace
}  // namespace pickplace
