#include "pickplace/vision/color_classes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pickplace/core/error.h"

namespace pickplace::vision {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

ColorClasses FromText(const std::string& text) {
  return ReadColorClasses(YamlNode::LoadString(text, "test.yaml"));
}

// Expects `text` to be rejected with a message containing every one of `parts`.
void ExpectRejected(const std::string& text, const std::vector<std::string>& parts) {
  try {
    FromText(text);
    FAIL() << "accepted:\n" << text;
  } catch (const Error& e) {
    for (const std::string& p : parts) EXPECT_THAT(e.what(), HasSubstr(p)) << text;
  }
}

constexpr const char* kTwoClasses = R"(
version: 1
classes:
  - {name: red, hue_deg: [340, 20], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
  - {name: green, hue_deg: [80, 160], min_saturation: 0.3, min_value: 0.1, radius_mm: 12.5, display_rgb: [0, 255, 0]}
)";

TEST(RgbToHsvTest, KnownAnswers) {
  struct Case {
    std::array<double, 3> rgb, hsv;
  };
  const std::vector<Case> cases = {{{1, 0, 0}, {0, 1, 1}},
                                   {{0, 1, 0}, {120, 1, 1}},
                                   {{0, 0, 1}, {240, 1, 1}},
                                   {{1, 1, 0}, {60, 1, 1}},
                                   {{1, 0, 1}, {300, 1, 1}},
                                   {{0.5, 0.5, 0.5}, {0, 0, 0.5}},
                                   {{1, 0.5, 0}, {30, 1, 1}},
                                   {{0.2, 0.1, 0.4}, {260, 0.75, 0.4}},
                                   {{0.4, 0.1, 0.2}, {340, 0.75, 0.4}}};
  for (const Case& c : cases) {
    const std::array<double, 3> hsv = RgbToHsv(c.rgb[0], c.rgb[1], c.rgb[2]);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(hsv[i], c.hsv[i], 1e-12) << c.rgb[0] << " " << c.rgb[1];
  }
}

TEST(ColorClassesTest, BuiltInHasTheSixColours) {
  const ColorClasses classes = LoadColorClasses("");
  ASSERT_EQ(classes.size(), 6);
  for (const char* name : {"red", "orange", "yellow", "green", "blue", "purple"}) {
    EXPECT_GE(classes.Find(name), 0) << name;
  }
  EXPECT_EQ(classes.Find("black"), -1);
  // Saturated primaries and secondaries land in the expected classes.
  auto classify = [&](double r, double g, double b) {
    const auto [h, s, v] = RgbToHsv(r, g, b);
    const int k = classes.Classify(h, s, v);
    return k < 0 ? std::string("none") : classes[k].name;
  };
  EXPECT_EQ(classify(0.8, 0.05, 0.05), "red");
  EXPECT_EQ(classify(0.8, 0.05, 0.2), "red");  // wraps through 0
  EXPECT_EQ(classify(0.9, 0.45, 0.05), "orange");
  EXPECT_EQ(classify(0.85, 0.8, 0.1), "yellow");
  EXPECT_EQ(classify(0.1, 0.7, 0.15), "green");
  EXPECT_EQ(classify(0.1, 0.2, 0.8), "blue");
  EXPECT_EQ(classify(0.5, 0.1, 0.7), "purple");
  EXPECT_EQ(classify(0.8, 0.8, 0.8), "none");     // paper
  EXPECT_EQ(classify(0.03, 0.02, 0.02), "none");  // ink: too dark to judge
}

TEST(ColorClassesTest, ReadsFieldsAndWraps) {
  const ColorClasses classes = FromText(kTwoClasses);
  ASSERT_EQ(classes.size(), 2);
  const ColorClass& red = classes[0];
  EXPECT_TRUE(red.Wraps());
  EXPECT_DOUBLE_EQ(red.HueWidthDeg(), 40.0);
  EXPECT_TRUE(red.ContainsHue(350.0));
  EXPECT_TRUE(red.ContainsHue(5.0));
  EXPECT_FALSE(red.ContainsHue(20.0));  // half-open
  EXPECT_FALSE(red.ContainsHue(180.0));
  EXPECT_DOUBLE_EQ(classes[1].radius_mm, 12.5);
  EXPECT_EQ(classes[1].display_rgb[1], 255);
  EXPECT_EQ(classes.Classify(350.0, 0.5, 0.5), 0);
  EXPECT_EQ(classes.Classify(350.0, 0.3, 0.5), -1);   // below min_saturation
  EXPECT_EQ(classes.Classify(100.0, 0.5, 0.05), -1);  // below min_value
  EXPECT_EQ(classes.Classify(100.0, 0.5, 0.5), 1);
  // Without min_chroma the detector's default applies.
  EXPECT_FALSE(red.min_chroma.has_value());
}

TEST(ColorClassesTest, MinChromaPerClass) {
  const ColorClasses classes = FromText(R"(
version: 1
classes:
  - {name: red, hue_deg: [340, 20], min_saturation: 0.4, min_value: 0.1, min_chroma: 0.45, radius_mm: 10, display_rgb: [255, 0, 0]}
  - {name: green, hue_deg: [80, 160], min_saturation: 0.3, min_value: 0.1, min_chroma: 0, radius_mm: 10, display_rgb: [0, 255, 0]}
)");
  ASSERT_TRUE(classes[0].min_chroma && classes[1].min_chroma);
  EXPECT_DOUBLE_EQ(*classes[0].min_chroma, 0.45);
  EXPECT_DOUBLE_EQ(*classes[1].min_chroma, 0.0);
  // The built-in file sets one for every class, below its twin balls' chroma (0.35 and more).
  const ColorClasses builtin = LoadColorClasses("");
  for (const ColorClass& c : builtin.classes()) {
    ASSERT_TRUE(c.min_chroma.has_value()) << c.name;
    EXPECT_GT(*c.min_chroma, 0.1) << c.name;
    EXPECT_LT(*c.min_chroma, 0.55) << c.name;
  }
}

TEST(ColorClassesTest, RejectsEmptyFiles) {
  EXPECT_THROW(FromText(""), Error);
  ExpectRejected("version: 1\nclasses: []\n", {"test.yaml", "classes", "empty"});
  ExpectRejected("version: 1\n", {"test.yaml", "classes", "missing"});
}

TEST(ColorClassesTest, RejectsOverlappingHueRangesNamingBothClasses) {
  ExpectRejected(R"(
version: 1
classes:
  - {name: red, hue_deg: [340, 20], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
  - {name: orange, hue_deg: [15, 40], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 128, 0]}
)",
                 {"test.yaml", "classes[1].hue_deg", "'red'", "'orange'", "overlap"});
  // Two wrapping ranges always overlap (both contain 0).
  ExpectRejected(R"(
version: 1
classes:
  - {name: a, hue_deg: [350, 10], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
  - {name: b, hue_deg: [300, 5], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
)",
                 {"'a'", "'b'", "overlap"});
  // Sharing a boundary is not an overlap.
  EXPECT_NO_THROW(FromText(R"(
version: 1
classes:
  - {name: a, hue_deg: [350, 10], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
  - {name: b, hue_deg: [10, 350], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]}
)"));
}

TEST(ColorClassesTest, RejectsBadFieldsNamingThem) {
  const std::string head = "version: 1\nclasses:\n  - {name: red, ";
  const std::string tail = "}\n";
  const std::string ok_rest =
      "min_saturation: 0.4, min_value: 0.1, radius_mm: 10, display_rgb: [255, 0, 0]";
  ExpectRejected(head + "hue_deg: [340, 360], " + ok_rest + tail,
                 {"classes[0].hue_deg", "[0, 360)", "360"});
  ExpectRejected(head + "hue_deg: [20, 20], " + ok_rest + tail, {"classes[0].hue_deg", "empty"});
  ExpectRejected(head + "hue_deg: [20], " + ok_rest + tail, {"classes[0].hue_deg"});
  ExpectRejected(head +
                     "hue_deg: [0, 20], min_saturation: 1.5, min_value: 0.1, radius_mm: 10, "
                     "display_rgb: [255, 0, 0]" +
                     tail,
                 {"classes[0].min_saturation", "1.5"});
  ExpectRejected(head +
                     "hue_deg: [0, 20], min_saturation: 0.4, min_value: 0.1, radius_mm: -3, "
                     "display_rgb: [255, 0, 0]" +
                     tail,
                 {"classes[0].radius_mm", "-3"});
  ExpectRejected(head +
                     "hue_deg: [0, 20], min_saturation: 0.4, min_value: 0.1, radius_mm: 10, "
                     "display_rgb: [300, 0, 0]" +
                     tail,
                 {"classes[0].display_rgb", "300"});
  for (const std::string bad : {"1.2", "-0.1", "1"}) {
    ExpectRejected(head + "hue_deg: [0, 20], min_chroma: " + bad + ", " + ok_rest + tail,
                   {"test.yaml", "classes[0].min_chroma", "class 'red'"});
  }
  ExpectRejected(head + "hue_deg: [0, 20], saturation: 0.4, " + ok_rest + tail,
                 {"classes[0]", "unknown key 'saturation'"});
  ExpectRejected(std::string("version: 2\nclasses: []\n"), {"version", "2"});
  ExpectRejected(std::string(kTwoClasses) +
                     "  - {name: red, hue_deg: [200, 220], min_saturation: 0.4, min_value: 0.1, "
                     "radius_mm: 10, display_rgb: [255, 0, 0]}\n",
                 {"classes[2].name", "duplicate", "'red'"});
}

TEST(ColorClassesTest, MissingFileIsAnError) {
  EXPECT_THROW(LoadColorClasses("/nonexistent/colors.yaml"), Error);
}

}  // namespace
}  // namespace pickplace::vision
