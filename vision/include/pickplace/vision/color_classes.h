// Ball colour classes as data, judged in CIELAB's lightness-chroma-hue form (LCh) after white
// balance. Each class has one or more shades (a lab's green may be lime on one arm and leaf green
// on another); a shade is a robust centre and spread of L, C and h, learned from example balls
// (`pickplace colors learn`, color_learning.h) or written by hand. A colour far from every shade
// is `unknown`, never forced into the nearest class.
//
//   ColorClasses classes = LoadColorClasses("");            // the built-in colors.yaml
//   ColorMatch m = classes.Match(LchFromRgb(r, g, b));      // m.color: class index or kUnknown
//   std::string name = classes.Name(m.color);               // "unknown" for kUnknown
//
// File format (version 2):
//   version: 2
//   max_distance: 3.5        # shade distance (robust sigmas) beyond which a colour is unknown
//   pixel_max_hue_distance: 4   # a pixel belongs to a shade within this many hue sigmas
//   pixel_lc_weight: 0.35    # weight of L and C in choosing a pixel's shade
//   pixel_min_chroma_fraction: 0.55  # a pixel has at least this share of its shade's chroma
//   min_chroma: 12           # pixels and balls less colourful than this are grey [CIELAB C]
//   min_lightness: 20        # pixels and balls darker than this are not judged [CIELAB L]
//   unknown_min_chroma: 30   # an unknown-coloured ball must be at least this colourful ...
//   unknown_min_lightness: 35  # ... and this light
//   classes:
//     - name: green
//       display_rgb: [0, 220, 60]
//       radius_mm: 12.5      # optional: fixes the ball size (else measured)
//       shades:
//         - {name: lime, lch: [68, 52, 112], sigma: [9, 9, 6]}
// L in [0, 100+] (white paper is 100), C >= 0, h in [0, 360) deg; sigma are the robust spreads
// (1.4826 x median absolute deviation) of the ball pixels' L, C and h. The distance of a colour
// to a shade is the root sum of squares of the three differences in sigmas. Errors name the file,
// the field and the value.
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

// CIELAB lightness, chroma and hue angle.
struct Lch {
  double lightness = 0.0;  // L* [0, 100 for the white reference; more for highlights]
  double chroma = 0.0;     // C*ab [-]
  double hue_deg = 0.0;    // h_ab [deg, 0..360)
};

// LCh of a white-balanced, sRGB-encoded colour whose channels are relative to the white
// reference (1 = white paper; above 1 allowed), D65 white.
Lch LchFromRgb(double r, double g, double b);
// The same from linear-light channels (1 = white).
Lch LchFromLinearRgb(double r, double g, double b);
// sRGB decoding of one channel (0..1+) to linear light.
double SrgbToLinear(double v);
// Smallest difference between two hue angles [deg, 0..180].
double HueDifferenceDeg(double a_deg, double b_deg);

struct ColorShade {
  std::string name;          // e.g. "lime"; may be empty
  Lch center;                // robust centre (medians; circular median of the hue)
  Lch sigma{1.0, 1.0, 1.0};  // robust spreads of L, C and h (each > 0)
  int samples = 0;           // pixels it was learned from (0: written by hand)
};

struct ColorClass {
  std::string name;
  std::vector<ColorShade> shades;               // at least one
  std::optional<double> radius_mm;              // fixed ball radius [mm]; nullopt: measured
  std::array<uint8_t, 3> display_rgb{0, 0, 0};  // overlay colour, 0-255 RGB
};

// The colour index of a ball that is coloured but of no class.
constexpr int kUnknownColor = -1;
// A pixel that is no ball colour (grey, black, white, too pale).
constexpr int kNoColor = -2;

struct ColorMatch {
  int color = kUnknownColor;  // class index or kUnknownColor
  int shade = -1;             // shade index in that class
  double distance = 0.0;      // to the nearest shade [sigmas]
};

struct ColorThresholds {
  // A colour further than this from every shade (root sum of squares of the L, C, h differences
  // in each shade's sigmas) is unknown [-]. 3.5 keeps ~98% of a 3-D normal population.
  double max_distance = 3.5;
  // A pixel belongs to the shade with the nearest hue when it lies within this many of the
  // shade's hue sigmas (shading changes L and C across a ball, not its hue) [-].
  double pixel_max_hue_distance = 4.0;
  // Among the shades within that hue distance, a pixel goes to the nearest by hue plus this
  // weight times its L and C differences (in sigmas): light and chroma still tell a dark red
  // pixel from a magenta one of similar hue, without the ball's shading splitting it [-].
  double pixel_lc_weight = 0.35;
  // A pixel belongs to a shade only with at least this fraction of the shade's chroma: shading
  // lowers a ball's chroma towards its rim, but the table's wood and the cables are much greyer
  // versions of orange and red [-].
  double pixel_min_chroma_fraction = 0.55;
  // Pixels and balls with less chroma than this are grey: paper, ink, the arm [CIELAB C].
  double min_chroma = 12.0;
  // Pixels and balls darker than this are too dark to judge: black squares read as strongly
  // blue-violet in CIELAB after white balance (L 8-26, C 35-49 on the lab's frames) [L*].
  double min_lightness = 20.0;
  // A ball of no class must be at least this colourful and this light to be reported as unknown
  // [CIELAB C, L*].
  double unknown_min_chroma = 30.0;
  double unknown_min_lightness = 35.0;

  bool IsValid(std::string* why) const;
};

class ColorClasses {
 public:
  // Throws pickplace::Error (prefixed by `source`) when the classes are empty, a name is
  // duplicated or reserved ("unknown"), a class has no shade, or a value is out of range.
  ColorClasses(std::vector<ColorClass> classes, const ColorThresholds& thresholds,
               std::string_view source);

  int size() const { return static_cast<int>(classes_.size()); }
  const ColorClass& operator[](int i) const { return classes_[i]; }
  const std::vector<ColorClass>& classes() const { return classes_; }
  const ColorThresholds& thresholds() const { return thresholds_; }
  // Index of the class named `name`, or -1.
  int Find(std::string_view name) const;
  // The class's name, "unknown" for kUnknownColor.
  std::string Name(int color) const;
  // Display colour (0-255 RGB); grey for kUnknownColor.
  std::array<uint8_t, 3> DisplayRgb(int color) const;

  // Distance from `lch` to a shade [sigmas].
  static double Distance(const Lch& lch, const ColorShade& shade);
  // The nearest shade; color is kUnknownColor when it is further than max_distance (or the
  // colour is greyer than min_chroma or darker than min_lightness).
  ColorMatch Match(const Lch& lch) const;
  // Per-pixel class for segmentation: the class of the nearest shade (pixel_lc_weight) among
  // those within pixel_max_hue_distance of its hue, kUnknownColor for another colour at least
  // unknown_min_chroma, else kNoColor (also for colours greyer than min_chroma or darker than
  // min_lightness).
  int PixelClass(const Lch& lch) const;

 private:
  std::vector<ColorClass> classes_;
  ColorThresholds thresholds_;
};

// Reads the colour file's map.
ColorClasses ReadColorClasses(const YamlNode& node);
ColorClasses ReadColorClassesFile(const std::filesystem::path& path);
// The user's colour file when `path` is non-empty, else the built-in colors.yaml.
ColorClasses LoadColorClasses(const std::string& path);
// The colour file's text (version 2), with `header` (comment lines, may be empty) on top.
std::string ColorClassesYaml(const ColorClasses& classes, const std::string& header);

}  // namespace pickplace::vision
