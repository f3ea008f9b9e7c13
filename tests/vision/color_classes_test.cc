#include "pickplace/vision/color_classes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "pickplace/core/error.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::vision {
namespace {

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
version: 2
max_distance: 3
classes:
  - name: red
    display_rgb: [255, 0, 0]
    shades:
      - {name: dull, lch: [42, 50, 5], sigma: [8, 6, 5]}
  - name: green
    display_rgb: [0, 255, 0]
    radius_mm: 12.5
    shades:
      - {name: lime, lch: [78, 60, 110], sigma: [8, 6, 5]}
      - {name: leaf, lch: [45, 25, 170], sigma: [8, 5, 8]}
)";

// Known answers of the sRGB -> CIELAB conversion (D65; values from the CIE formulas).
TEST(LchTest, KnownAnswers) {
  const Lch white = LchFromRgb(1.0, 1.0, 1.0);
  EXPECT_NEAR(white.lightness, 100.0, 1e-3);
  EXPECT_NEAR(white.chroma, 0.0, 1e-3);
  const Lch grey = LchFromRgb(0.5, 0.5, 0.5);
  EXPECT_NEAR(grey.lightness, 53.389, 0.01);
  EXPECT_NEAR(grey.chroma, 0.0, 1e-3);
  // sRGB red (255, 0, 0): L 53.24, a 80.09, b 67.20.
  const Lch red = LchFromRgb(1.0, 0.0, 0.0);
  EXPECT_NEAR(red.lightness, 53.24, 0.02);
  EXPECT_NEAR(red.chroma, std::hypot(80.09, 67.20), 0.05);
  EXPECT_NEAR(red.hue_deg, std::atan2(67.20, 80.09) * 180.0 / M_PI, 0.05);
  // sRGB blue (0, 0, 255): L 32.30, a 79.19, b -107.86 (hue in the fourth quadrant).
  const Lch blue = LchFromRgb(0.0, 0.0, 1.0);
  EXPECT_NEAR(blue.lightness, 32.30, 0.02);
  EXPECT_NEAR(blue.hue_deg, 360.0 + std::atan2(-107.86, 79.19) * 180.0 / M_PI, 0.05);
  EXPECT_NEAR(HueDifferenceDeg(350.0, 10.0), 20.0, 1e-12);
  EXPECT_NEAR(HueDifferenceDeg(10.0, 190.0), 180.0, 1e-12);
}

// The distance is the root sum of squares of the three differences in sigmas, with the hue
// difference taken the short way round; over random colours.
TEST(ColorClassesTest, DistanceIsNormalisedAndSymmetricInHue) {
  const ColorClasses classes = FromText(kTwoClasses);
  const ColorShade& s = classes[0].shades[0];
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  std::uniform_real_distribution<double> l(0, 100), c(0, 100), h(0, 360);
  for (int i = 0; i < 200; ++i) {
    const Lch x{l(rng), c(rng), h(rng)};
    const double dh = HueDifferenceDeg(x.hue_deg, s.center.hue_deg) / s.sigma.hue_deg;
    const double dl = (x.lightness - s.center.lightness) / s.sigma.lightness;
    const double dc = (x.chroma - s.center.chroma) / s.sigma.chroma;
    EXPECT_NEAR(ColorClasses::Distance(x, s), std::sqrt(dh * dh + dl * dl + dc * dc), 1e-9);
    const Lch mirrored{x.lightness, x.chroma,
                       std::fmod(2 * s.center.hue_deg - x.hue_deg + 720, 360)};
    EXPECT_NEAR(ColorClasses::Distance(mirrored, s), ColorClasses::Distance(x, s), 1e-9);
  }
}

TEST(ColorClassesTest, MatchesTheNearestShadeOrAnswersUnknown) {
  const ColorClasses classes = FromText(kTwoClasses);
  ASSERT_EQ(classes.size(), 2);
  EXPECT_FALSE(classes[0].radius_mm.has_value());
  EXPECT_DOUBLE_EQ(*classes[1].radius_mm, 12.5);
  EXPECT_EQ(classes[1].display_rgb[1], 255);
  EXPECT_EQ(classes[1].shades[1].name, "leaf");
  EXPECT_DOUBLE_EQ(classes.thresholds().max_distance, 3.0);
  // Each shade's own centre is its class.
  EXPECT_EQ(classes.Match({42, 50, 5}).color, 0);
  const ColorMatch leaf = classes.Match({45, 25, 170});
  EXPECT_EQ(leaf.color, 1);
  EXPECT_EQ(leaf.shade, 1);
  EXPECT_NEAR(leaf.distance, 0.0, 1e-12);
  // Red wraps through 0 degrees of hue.
  EXPECT_EQ(classes.Match({42, 50, 357}).color, 0);
  // 2.9 sigmas of hue away: still red; 3.1: unknown, not forced into the nearest class.
  EXPECT_EQ(classes.Match({42, 50, 5 + 2.9 * 5}).color, 0);
  const ColorMatch far = classes.Match({42, 50, 5 + 3.1 * 5});
  EXPECT_EQ(far.color, kUnknownColor);
  EXPECT_EQ(classes.Name(far.color), "unknown");
  // A blue ball: no class.
  EXPECT_EQ(classes.Match({40, 50, 290}).color, kUnknownColor);
  // Grey and very dark colours are no match even at a shade's hue.
  EXPECT_EQ(classes.Match({42, 5, 5}).color, kUnknownColor);
  EXPECT_EQ(classes.Match({10, 50, 5}).color, kUnknownColor);
}

TEST(ColorClassesTest, PixelClassesSegmentByHue) {
  const ColorClasses classes = FromText(kTwoClasses);
  // A pixel on a ball's shaded side (darker, less chroma) keeps its ball's class.
  EXPECT_EQ(classes.PixelClass({30, 35, 358}), 0);
  EXPECT_EQ(classes.PixelClass({60, 40, 112}), 1);
  // Greyer than the shade's chroma fraction: not the class; a strong colour of no class is
  // unknown; grey, white and black are no colour.
  EXPECT_EQ(classes.PixelClass({42, 20, 5}), kNoColor);
  EXPECT_EQ(classes.PixelClass({50, 60, 290}), kUnknownColor);
  EXPECT_EQ(classes.PixelClass({100, 2, 0}), kNoColor);
  EXPECT_EQ(classes.PixelClass({10, 45, 300}), kNoColor);
}

TEST(ColorClassesTest, BuiltInClassifiesTheLabColours) {
  const ColorClasses classes = LoadColorClasses("");
  for (const char* name : {"red", "orange", "yellow", "green", "blue", "purple"}) {
    EXPECT_GE(classes.Find(name), 0) << name;
  }
  EXPECT_EQ(classes.Find("black"), -1);
  // White-balanced colours measured on the lab's real balls (truth.yaml frames): each its class.
  auto name = [&](double l, double c, double h) {
    return classes.Name(classes.Match({l, c, h}).color);
  };
  EXPECT_EQ(name(42.9, 50.3, 13.6), "red");     // dull red, team18
  EXPECT_EQ(name(76.6, 67.0, 54.9), "orange");  // team18
  EXPECT_EQ(name(94.0, 69.2, 92.2), "yellow");  // pale yellow, team18
  EXPECT_EQ(name(76.9, 57.7, 109.7), "green");  // lime (hue 69 deg in HSV), team18
  EXPECT_EQ(name(82.3, 70.6, 108.9), "green");  // lime, mhb
  EXPECT_EQ(name(56.6, 58.2, 4.0), "purple");   // magenta, kohmeik
  // The board's black squares (bluish after white balance) and the table's wood: no class.
  EXPECT_EQ(name(14.5, 36.8, 303.2), "unknown");
  EXPECT_EQ(name(78.3, 30.1, 67.7), "unknown");
  // An unknown colour: cyan.
  EXPECT_EQ(name(70, 40, 230), "unknown");
}

TEST(ColorClassesTest, WritesWhatItReads) {
  const ColorClasses a = FromText(kTwoClasses);
  const ColorClasses b = FromText(ColorClassesYaml(a, "# round trip"));
  ASSERT_EQ(b.size(), a.size());
  for (int k = 0; k < a.size(); ++k) {
    EXPECT_EQ(b[k].name, a[k].name);
    EXPECT_EQ(b[k].radius_mm, a[k].radius_mm);
    EXPECT_EQ(b[k].display_rgb, a[k].display_rgb);
    ASSERT_EQ(b[k].shades.size(), a[k].shades.size());
    for (size_t s = 0; s < a[k].shades.size(); ++s) {
      EXPECT_EQ(b[k].shades[s].name, a[k].shades[s].name);
      EXPECT_NEAR(b[k].shades[s].center.hue_deg, a[k].shades[s].center.hue_deg, 0.05);
      EXPECT_NEAR(b[k].shades[s].sigma.chroma, a[k].shades[s].sigma.chroma, 0.005);
    }
  }
  EXPECT_DOUBLE_EQ(b.thresholds().max_distance, a.thresholds().max_distance);
}

TEST(ColorClassesTest, RejectsEmptyFiles) {
  EXPECT_THROW(FromText(""), Error);
  ExpectRejected("version: 2\nclasses: []\n", {"test.yaml", "classes", "empty"});
  ExpectRejected("version: 2\n", {"test.yaml", "classes", "missing"});
}

TEST(ColorClassesTest, RejectsBadFieldsNamingThem) {
  const std::string head = "version: 2\nclasses:\n  - {name: red, display_rgb: [255, 0, 0], ";
  const std::string tail = "}\n";
  ExpectRejected(head + "shades: [{lch: [40, 50, 360], sigma: [8, 6, 5]}]" + tail,
                 {"classes[0].shades[0].lch", "class 'red'", "360"});
  ExpectRejected(head + "shades: [{lch: [40, 50, 10], sigma: [8, 0, 5]}]" + tail,
                 {"classes[0].shades[0].sigma", "> 0"});
  ExpectRejected(head + "shades: [{lch: [40, 50], sigma: [8, 6, 5]}]" + tail,
                 {"classes[0].shades[0].lch"});
  ExpectRejected(head + "shades: []" + tail, {"classes[0].shades", "no shade"});
  ExpectRejected(head + "radius_mm: -3, shades: [{lch: [40, 50, 10], sigma: [8, 6, 5]}]" + tail,
                 {"classes[0].radius_mm", "-3"});
  ExpectRejected(
      "version: 2\nclasses:\n  - {name: red, display_rgb: [300, 0, 0], shades: [{lch: [40, 50, "
      "10], sigma: [8, 6, 5]}]}\n",
      {"classes[0].display_rgb", "300"});
  ExpectRejected(head + "hue: 3, shades: [{lch: [40, 50, 10], sigma: [8, 6, 5]}]" + tail,
                 {"classes[0]", "unknown key 'hue'"});
  ExpectRejected(
      "version: 2\nclasses:\n  - {name: unknown, display_rgb: [1, 2, 3], shades: [{lch: [40, 50, "
      "10], sigma: [8, 6, 5]}]}\n",
      {"classes[0].name", "reserved"});
  ExpectRejected(std::string(kTwoClasses) +
                     "  - {name: red, display_rgb: [1, 2, 3], shades: [{lch: [40, 50, 10], sigma: "
                     "[8, 6, 5]}]}\n",
                 {"classes[2].name", "duplicate", "'red'"});
  ExpectRejected("version: 2\nmax_distance: -1\n" + std::string(kTwoClasses).substr(12),
                 {"test.yaml", "max_distance"});
  // Version 1 (HSV thresholds) is named and pointed at the learner.
  ExpectRejected("version: 1\nclasses: []\n", {"version", "1", "colors learn"});
}

TEST(ColorClassesTest, MissingFileIsAnError) {
  EXPECT_THROW(LoadColorClasses("/nonexistent/colors.yaml"), Error);
}

}  // namespace
}  // namespace pickplace::vision
