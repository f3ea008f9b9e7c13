#include "pickplace/motion/robot_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <limits>
#include <numbers>
#include <string>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/testing/motion_models.h"

namespace pickplace::motion {
namespace {

using testing::Deg;
using ::testing::HasSubstr;

std::string BuiltinText() { return std::string(*FindBuiltinConfig(RobotModel::kBuiltinFile)); }

// The built-in text with the first occurrence of `from` replaced by `to`.
std::string Edited(const std::string& from, const std::string& to) {
  std::string text = BuiltinText();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' is not in rbe3001.yaml";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Loading `text` throws pickplace::Error whose message contains every one of `parts`.
void ExpectLoadError(const std::string& text, std::initializer_list<const char*> parts) {
  try {
    RobotModel::FromYaml(YamlNode::LoadString(text, "arm.yaml"));
    ADD_FAILURE() << "expected pickplace::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("arm.yaml")) << e.what();
    for (const char* part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

TEST(RobotModelTest, BuiltinFileHoldsTheArmsFacts) {
  const RobotModel model = RobotModel::Load();
  EXPECT_EQ(model.name(), "rbe3001");
  EXPECT_EQ(model.source(), "<builtin>/rbe3001.yaml");
  // Table I of the seed paper: (theta offset, d, a, alpha).
  const double kPi = std::numbers::pi;
  const std::array<DhRow, kNumDhRows> table = {DhRow{0, 55, 0, 0}, DhRow{0, 40, 0, -kPi / 2},
                                               DhRow{-kPi / 2, 0, 100, 0},
                                               DhRow{kPi / 2, 0, 100, 0}};
  for (int r = 0; r < kNumDhRows; ++r) {
    EXPECT_DOUBLE_EQ(model.dh(r).theta_offset, table[r].theta_offset) << r;
    EXPECT_DOUBLE_EQ(model.dh(r).d, table[r].d) << r;
    EXPECT_DOUBLE_EQ(model.dh(r).a, table[r].a) << r;
    EXPECT_DOUBLE_EQ(model.dh(r).alpha, table[r].alpha) << r;
  }
  EXPECT_EQ(model.LowerLimits(), Deg(-90, -45, -90));
  EXPECT_EQ(model.UpperLimits(), Deg(90, 100, 63));
  for (int i = 0; i < kNumJoints; ++i) {
    EXPECT_EQ(model.joint(i).name, "J" + std::to_string(i + 1));
    EXPECT_GT(model.joint(i).max_velocity, 0.0);
    EXPECT_GT(model.joint(i).max_acceleration, 0.0);
  }
  EXPECT_EQ(model.gripper().min_command, 0);
  EXPECT_EQ(model.gripper().max_command, 180);
  EXPECT_EQ(model.gripper().open_command, 180);
  EXPECT_EQ(model.gripper().closed_command, 0);
  EXPECT_DOUBLE_EQ(model.MinPlanarReach(), 0.0);
  EXPECT_DOUBLE_EQ(model.MaxPlanarReach(), 200.0);
}

TEST(RobotModelTest, DerivedGeometryOfTheRbe3001) {
  const RobotModel model = RobotModel::Load();
  const ArmGeometry& g = model.geometry();
  EXPECT_EQ(g.base_R_1, Eigen::Matrix3d::Identity());
  EXPECT_EQ(g.base_t_1, Eigen::Vector3d(0, 0, 55));
  EXPECT_EQ(g.sigma, -1.0);
  EXPECT_EQ(g.cos_alpha[1], 0.0);  // exact, not cos(-pi/2) = 6e-17
  EXPECT_EQ(g.w, 0.0);
  EXPECT_EQ(g.a1, 0.0);
  EXPECT_EQ(g.d1, 40.0);
  EXPECT_EQ(g.a2, 100.0);
  EXPECT_EQ(g.a3, 100.0);
}

TEST(RobotModelTest, UserFileIsRead) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("robot_model_test_" + std::to_string(getpid()));
  WriteFileAtomically(
      path, Edited("a_mm: 100, alpha_deg: 0}   # T2->T3", "a_mm: 120, alpha_deg: 0}   # T2->T3"));
  const RobotModel model = RobotModel::Load(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(model.source(), path.string());
  EXPECT_EQ(model.geometry().a2, 120.0);
  EXPECT_DOUBLE_EQ(model.MaxPlanarReach(), 220.0);
}

TEST(RobotModelTest, MissingFileNamesThePath) {
  try {
    RobotModel::Load("/nonexistent/arm.yaml");
    ADD_FAILURE() << "expected pickplace::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/arm.yaml"));
  }
}

TEST(RobotModelTest, MalformedFilesNameTheField) {
  ExpectLoadError(Edited("d_mm: 55, ", ""), {"dh[0].d_mm", "missing"});
  ExpectLoadError(
      Edited("a_mm: 100, alpha_deg: 0}   # T2->T3", "a_mm: .nan, alpha_deg: 0}   # T2->T3"),
      {"dh[2].a_mm", "finite", "nan"});
  ExpectLoadError(Edited("[-45, 100]", "[100, -45]"), {"joints[1].limits_deg", "min 100"});
  ExpectLoadError(Edited("[-90, 90]", "[.nan, 90]"), {"joints[0].limits_deg[0]", "finite"});
  ExpectLoadError(Edited("[-90, 63]", "[-90, 63, 70]"), {"joints[2].limits_deg", "2 numbers"});
  ExpectLoadError(Edited("[-90, 63]", "[-90, 200]"), {"joints[2].limits_deg", "[-180, 180]"});
  ExpectLoadError(Edited("alpha_deg: -90", "alpha_deg: -80"), {"dh[1].alpha_deg", "-80"});
  ExpectLoadError(
      Edited("a_mm: 100, alpha_deg: 0}   # T2->T3", "a_mm: 100, alpha_deg: 5}   # T2->T3"),
      {"dh[2].alpha_deg", "parallel"});
  ExpectLoadError(
      Edited("a_mm: 100, alpha_deg: 0}    # T3->T4", "a_mm: -1, alpha_deg: 0}    # T3->T4"),
      {"dh[3].a_mm", "> 0"});
  ExpectLoadError(Edited("joint: J2", "joint: J5"), {"dh[2].joint", "'J2'", "'J5'"});
  ExpectLoadError(
      Edited("- {theta_offset_deg: 0, d_mm: 55", "- {joint: J1, theta_offset_deg: 0, d_mm: 55"),
      {"dh[0].joint", "fixed"});
  ExpectLoadError(Edited("  - {joint: J3, theta_offset_deg: 90", "  # - {joint: J3, th: 90"),
                  {"'dh'", "4 rows", "has 3"});
  ExpectLoadError(Edited("{name: J2,", "{name: J1,"), {"joints[1].name", "joints[0]"});
  ExpectLoadError(Edited("max_velocity_deg_s: 90", "max_velocity_deg_s: 0"),
                  {"joints[0].max_velocity_deg_s", "> 0"});
  ExpectLoadError(Edited("max_acceleration_deg_s2: 360}\n  - {name: J3",
                         "max_acceleration_deg_s2: -1}\n  - {name: J3"),
                  {"joints[1].max_acceleration_deg_s2", "> 0"});
  ExpectLoadError(Edited("open_command: 180", "open_command: 200"),
                  {"gripper.open_command", "200"});
  ExpectLoadError(Edited("closed_command: 0", "closed_command: 180"),
                  {"gripper.closed_command", "differ"});
  ExpectLoadError(Edited("command_range: [0, 180]", "command_range: [0, 300]"),
                  {"gripper.command_range", "255"});
  ExpectLoadError(Edited("open_command: 180", "open_command: half"),
                  {"gripper.open_command", "integer", "half"});
  ExpectLoadError(Edited("name: rbe3001", "title: rbe3001"), {"'name'", "missing"});
  ExpectLoadError("dh: 3\n", {"'name'", "missing"});
}

TEST(RobotModelTest, ConstructorValidatesProgrammaticDescriptions) {
  RobotDescription d = RobotModel::Load().description();
  d.source = "calibrated";
  d.dh[3].d = std::numeric_limits<double>::quiet_NaN();
  try {
    RobotModel model(d);
    ADD_FAILURE() << "expected pickplace::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("calibrated: field 'dh[3].d_mm': must be finite"));
  }
}

TEST(RobotModelTest, LimitViolationsFlagEachJoint) {
  const RobotModel model = RobotModel::Load();
  EXPECT_EQ(model.LimitViolations(Deg(0, 0, 0)), 0u);
  EXPECT_EQ(model.LimitViolations(Deg(90, 100, 63)), 0u);  // limits are inclusive
  EXPECT_EQ(model.LimitViolations(Deg(91, 0, 0)), 0b001u);
  EXPECT_EQ(model.LimitViolations(Deg(0, -46, 64)), 0b110u);
  EXPECT_EQ(model.LimitViolations(JointVector(0, std::nan(""), 0)), 0b010u);
  EXPECT_TRUE(model.WithinLimits(Deg(90, 0, 0) + JointVector(1e-10, 0, 0), 1e-9));
  EXPECT_FALSE(model.WithinLimits(Deg(90, 0, 0) + JointVector(1e-8, 0, 0), 1e-9));
}

TEST(RobotModelTest, SkewedTestArmLoads) {
  const RobotModel model = testing::SkewedArm();
  EXPECT_EQ(model.geometry().sigma, 1.0);
  EXPECT_DOUBLE_EQ(model.geometry().w, 5.0);
  EXPECT_DOUBLE_EQ(model.MinPlanarReach(), 40.0);
  EXPECT_DOUBLE_EQ(model.MaxPlanarReach(), 200.0);
}

}  // namespace
}  // namespace pickplace::motion
