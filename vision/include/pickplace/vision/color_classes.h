// Ball colour classes as data: each class is a hue range (which may wrap through red), minimum
// saturation and value, the ball radius and a display colour, read from a colour file (default
// config/colors.yaml, compiled in).
//
//   ColorClasses classes = LoadColorClasses("");             // the built-in colors.yaml
//   int k = classes.Classify(hue_deg, saturation, value);    // -1: no class
//
// File format:
//   version: 1
//   classes:
//     - {name: red, hue_deg: [338, 17], min_saturation: 0.45, min_value: 0.18, min_chroma: 0.31,
//        radius_mm: 10, display_rgb: [255, 40, 40]}
// Hue in degrees [0, 360); saturation and value in [0, 1] (HSV of 8-bit values / 255, after white
// balance). min_chroma (optional) is the least median chroma of a ball's pixels (max - min of the
// white-balanced RGB as a fraction of the white squares' level, BallDetectorOptions::white_level):
// it rejects dark or greyish blobs of the class's hue (black squares, wood); absent, the
// detector's BallDetectorOptions::min_chroma applies. Errors name the file, the field and the
// value: an empty class list, a duplicate name, a value out of range (naming the class), and
// overlapping hue ranges (naming both classes).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/core/yaml.h"

namespace pickplace::vision {

struct ColorClass {
  std::string name;
  double hue_min_deg = 0.0;     // start of the hue range [deg, 0..360)
  double hue_max_deg = 0.0;     // end of the hue range [deg]; < hue_min_deg wraps through 0
  double min_saturation = 0.0;  // HSV saturation below this is not the class [-]
  double min_value = 0.0;       // HSV value below this is too dark to judge [-]
  // Least median white-balanced chroma of a ball of this class [-, fraction of the white level];
  // nullopt: the detector's default.
  std::optional<double> min_chroma;
  double radius_mm = 10.0;                      // ball radius [mm]
  std::array<uint8_t, 3> display_rgb{0, 0, 0};  // overlay colour, 0-255 RGB

  bool Wraps() const { return hue_min_deg > hue_max_deg; }
  // Width of the hue range [deg].
  double HueWidthDeg() const;
  bool ContainsHue(double hue_deg) const;
  bool Contains(double hue_deg, double saturation, double value) const;
};

class ColorClasses {
 public:
  // Throws pickplace::Error (prefixed by `source`) when the classes are empty or contradictory.
  ColorClasses(std::vector<ColorClass> classes, std::string_view source);

  int size() const { return static_cast<int>(classes_.size()); }
  const ColorClass& operator[](int i) const { return classes_[i]; }
  const std::vector<ColorClass>& classes() const { return classes_; }
  // Index of the class named `name`, or -1.
  int Find(std::string_view name) const;
  // Index of the class containing (hue, saturation, value), or -1. Hue ranges do not overlap,
  // so at most one class matches.
  int Classify(double hue_deg, double saturation, double value) const;

 private:
  std::vector<ColorClass> classes_;
};

// HSV of an RGB triple in [0, 1]: hue [deg, 0..360), saturation and value [0, 1]. Grey has hue 0.
std::array<double, 3> RgbToHsv(double r, double g, double b);

// Reads the colour file's map.
ColorClasses ReadColorClasses(const YamlNode& node);
ColorClasses ReadColorClassesFile(const std::filesystem::path& path);
// The user's colour file when `path` is non-empty, else the built-in colors.yaml.
ColorClasses LoadColorClasses(const std::string& path);

}  // namespace pickplace::vision
