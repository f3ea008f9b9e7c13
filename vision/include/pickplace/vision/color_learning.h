// Colour classes learned from example balls (`pickplace colors learn`).
//
//   const BallLabels labels = ReadBallLabelsFile("truth.yaml");
//   std::vector<ColorExample> examples = ...;   // each image with its white balance and balls
//   ColorLearningSummary summary;
//   const ColorClasses classes = LearnColorClasses(examples, {}, &summary);
//
// Each labelled ball's extent is found from its centre: rays walk outward while the colour stays
// the centre's (hue within ray_max_hue_deg, chroma at least ray_min_chroma_fraction of the
// centre's); the median ray length is the ball's radius, so rays leaking through a gap or
// stopped by a highlight do not matter. The pixels within sample_fraction of that radius are the
// ball's samples. Pixels are pooled per (colour, shade) and summarised robustly in CIELAB LCh:
// medians (the hue's circular median) and 1.4826 x the median absolute deviation, with floors so
// a shade learned from one evenly lit ball still accepts the next one under another light.
//
// Labels file (the format of ../shared/datasets/real-balls/truth.yaml):
//   format: pickplace-real-balls
//   version: 1
//   colors: [{name: green, display_rgb: [0, 220, 60]}, ...]   # optional: the classes to learn
//   frames:
//     - file: frame.png                                       # relative to the labels file
//       balls:
//         - {color: green, center_px: [189, 435], shade: lime}   # shade optional
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/vision/color_classes.h"

namespace pickplace::vision {

struct BallLabel {
  std::string color;
  std::string shade;  // empty: the class's default shade
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  std::string region;  // as labelled ("on_board", "off_board"); may be empty
  std::string entry;   // where it is in the file, e.g. "frames[0].balls[2]" (for messages)
};

struct FrameLabels {
  std::string file;            // as written in the labels file
  std::filesystem::path path;  // resolved against the labels file's folder
  std::vector<BallLabel> balls;
  std::string entry;  // e.g. "frames[0]"
};

struct ClassDeclaration {
  std::string name;
  std::optional<std::array<uint8_t, 3>> display_rgb;
};

struct BallLabels {
  std::string source;                    // the labels file
  std::vector<ClassDeclaration> colors;  // declared classes; empty: those the balls name
  std::vector<FrameLabels> frames;
  // The frame whose file name (or path) is `image`, or nullptr.
  const FrameLabels* FindFrame(const std::filesystem::path& image) const;
};

// Throws pickplace::Error naming the file and entry for malformed labels (a missing colour or
// centre, a negative pixel, a declared colour that no ball has, a ball of an undeclared colour).
BallLabels ReadBallLabels(const YamlNode& node, const std::filesystem::path& folder);
BallLabels ReadBallLabelsFile(const std::filesystem::path& path);

// One image for learning: the image, the white-balance gains to apply (b, g, r; e.g. from
// BallDetector::BalanceWhite) and its labelled balls.
struct ColorExample {
  cv::Mat image_bgr;
  std::array<double, 3> gains_bgr{1.0, 1.0, 1.0};
  std::vector<BallLabel> balls;
  std::string name;  // for messages (the image's path)
};

struct ColorLearningOptions {
  // Colours are relative to this white level (BallDetectorOptions::white_level) [0-255].
  double white_level = 200.0;
  // Rays from each labelled centre (their median length is the ball's radius).
  int rays = 32;
  // The centre colour: the median over a square of this half size [px].
  int center_patch_px = 2;
  // A ray continues while the pixel's hue is within this of the centre's [deg] ...
  double ray_max_hue_deg = 25.0;
  // ... and its chroma at least this fraction of the centre's [-].
  double ray_min_chroma_fraction = 0.4;
  // Rays stop at this length [px] (a ball larger than this is not a ball of these images).
  double max_radius_px = 200.0;
  // Fewest pixels of radius a ball must have for its samples [px].
  double min_radius_px = 3.0;
  // Pixels within this fraction of the ball's radius are its samples (the rim is shaded and
  // mixed with the background).
  double sample_fraction = 0.7;
  // Floors of the learned spreads (L, C, h): one evenly lit ball's spread is smaller than the
  // differences between lights and cameras [L*, C*, deg].
  double min_lightness_sigma = 6.0;
  double min_chroma_sigma = 6.0;
  double min_hue_sigma_deg = 4.0;
  // The thresholds written with the classes.
  ColorThresholds thresholds;

  bool IsValid(std::string* why) const;
};

struct LearnedShade {
  std::string color, shade;
  int balls = 0;
  int pixels = 0;
};

enum class ColorLearningTermination { kLearned, kNoExamples };

struct ColorLearningSummary {
  ColorLearningTermination termination = ColorLearningTermination::kNoExamples;
  std::string message;
  std::vector<LearnedShade> shades;
  std::vector<double> ball_radii_px;  // of every labelled ball, in example order
  double time_s = 0.0;
  std::string BriefReport() const;
};

// Learns one class per colour (in the order of `declared`, then first appearance) with one shade
// per distinct shade label. Throws pickplace::Error naming the example and ball when a centre
// lies outside its image or shows no colour, and when there is no example ball; `declared`
// (optional) fixes the classes and their display colours.
ColorClasses LearnColorClasses(const std::vector<ColorExample>& examples,
                               const ColorLearningOptions& options,
                               const std::vector<ClassDeclaration>& declared = {},
                               ColorLearningSummary* summary = nullptr);

}  // namespace pickplace::vision
