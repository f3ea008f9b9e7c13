#include "pickplace/vision/color_classes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"

namespace pickplace::vision {
namespace {

constexpr int kFormatVersion = 2;
constexpr std::string_view kBuiltinColors = "colors.yaml";
constexpr std::string_view kUnknownName = "unknown";
constexpr double kFullTurnDeg = 360.0;
constexpr double kHalfTurnDeg = 180.0;
constexpr std::array<uint8_t, 3> kUnknownDisplayRgb{190, 190, 190};

// CIELAB's companding function f(t).
double LabF(double t) {
  constexpr double kDelta = 6.0 / 29.0;
  if (t > kDelta * kDelta * kDelta) return std::cbrt(t);
  return t / (3.0 * kDelta * kDelta) + 4.0 / 29.0;
}

void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
    }
  }
}

ColorShade ReadShade(const YamlNode& node, const std::string& class_name) {
  CheckKeys(node, {"name", "lch", "sigma", "samples"});
  ColorShade s;
  if (const auto name = node.Find("name")) s.name = name->AsString();
  const YamlNode lch = node["lch"];
  const std::vector<double> v = lch.AsDoubles(3);
  if (!(v[0] >= 0.0 && v[1] >= 0.0 && v[2] >= 0.0 && v[2] < kFullTurnDeg)) {
    lch.Fail(fmt::format("class '{}': L and C must be >= 0 and h in [0, 360), got [{}, {}, {}]",
                         class_name, v[0], v[1], v[2]));
  }
  s.center = {v[0], v[1], v[2]};
  const YamlNode sigma = node["sigma"];
  const std::vector<double> w = sigma.AsDoubles(3);
  for (double x : w) {
    if (!(x > 0.0)) {
      sigma.Fail(fmt::format("class '{}': spreads must be > 0, got {}", class_name, x));
    }
  }
  s.sigma = {w[0], w[1], w[2]};
  if (const auto n = node.Find("samples")) s.samples = n->AsInt();
  return s;
}

ColorClass ReadClass(const YamlNode& node) {
  CheckKeys(node, {"name", "shades", "radius_mm", "display_rgb"});
  ColorClass c;
  c.name = node["name"].AsString();
  if (c.name.empty()) node["name"].Fail("must not be empty");
  const YamlNode shades = node["shades"];
  for (size_t i = 0; i < shades.SequenceSize(); ++i) {
    c.shades.push_back(ReadShade(shades.At(i), c.name));
  }
  if (c.shades.empty()) shades.Fail(fmt::format("class '{}': no shade", c.name));
  if (const auto radius = node.Find("radius_mm")) {
    const double r = radius->AsDouble();
    if (!(r > 0.0)) radius->Fail(fmt::format("class '{}': must be > 0, got {}", c.name, r));
    c.radius_mm = r;
  }
  const YamlNode display = node["display_rgb"];
  const std::vector<double> rgb = display.AsDoubles(3);
  for (int i = 0; i < 3; ++i) {
    if (!(rgb[i] >= 0.0 && rgb[i] <= 255.0)) {
      display.Fail(fmt::format("channels must be in [0, 255], got {}", rgb[i]));
    }
    c.display_rgb[i] = static_cast<uint8_t>(std::lround(rgb[i]));
  }
  return c;
}

}  // namespace

double SrgbToLinear(double v) {
  // IEC 61966-2-1.
  constexpr double kLinearEnd = 0.04045, kSlope = 12.92, kOffset = 0.055, kGamma = 2.4;
  if (v <= kLinearEnd) return v / kSlope;
  return std::pow((v + kOffset) / (1.0 + kOffset), kGamma);
}

Lch LchFromRgb(double r, double g, double b) {
  return LchFromLinearRgb(SrgbToLinear(r), SrgbToLinear(g), SrgbToLinear(b));
}

Lch LchFromLinearRgb(double lr, double lg, double lb) {
  // Linear sRGB to XYZ (D65), each row divided by the white point's component so that the white
  // reference maps to (1, 1, 1).
  const double x = (0.4124564 * lr + 0.3575761 * lg + 0.1804375 * lb) / 0.95047;
  const double y = 0.2126729 * lr + 0.7151522 * lg + 0.0721750 * lb;
  const double z = (0.0193339 * lr + 0.1191920 * lg + 0.9503041 * lb) / 1.08883;
  const double fx = LabF(x), fy = LabF(y), fz = LabF(z);
  const double lightness = 116.0 * fy - 16.0;
  const double a = 500.0 * (fx - fy);
  const double bb = 200.0 * (fy - fz);
  double hue = std::atan2(bb, a) * kHalfTurnDeg / std::numbers::pi;
  if (hue < 0.0) hue += kFullTurnDeg;
  if (hue >= kFullTurnDeg) hue -= kFullTurnDeg;
  return {lightness, std::hypot(a, bb), hue};
}

double HueDifferenceDeg(double a_deg, double b_deg) {
  const double d = std::fmod(std::abs(a_deg - b_deg), kFullTurnDeg);
  return d > kHalfTurnDeg ? kFullTurnDeg - d : d;
}

bool ColorThresholds::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why != nullptr) *why = std::move(m);
    return false;
  };
  if (!(max_distance > 0.0))
    return fail(fmt::format("max_distance must be > 0, got {}", max_distance));
  if (!(pixel_max_hue_distance > 0.0)) {
    return fail(fmt::format("pixel_max_hue_distance must be > 0, got {}", pixel_max_hue_distance));
  }
  if (!(pixel_min_chroma_fraction >= 0.0 && pixel_min_chroma_fraction < 1.0)) {
    return fail(fmt::format("pixel_min_chroma_fraction must be in [0, 1), got {}",
                            pixel_min_chroma_fraction));
  }
  if (!(pixel_lc_weight >= 0.0)) {
    return fail(fmt::format("pixel_lc_weight must be >= 0, got {}", pixel_lc_weight));
  }
  if (!(min_chroma >= 0.0)) return fail(fmt::format("min_chroma must be >= 0, got {}", min_chroma));
  if (!(min_lightness >= 0.0 && unknown_min_lightness >= min_lightness)) {
    return fail(fmt::format("min_lightness ({}) must be >= 0 and unknown_min_lightness ({}) >= it",
                            min_lightness, unknown_min_lightness));
  }
  if (!(unknown_min_chroma >= min_chroma)) {
    return fail(fmt::format("unknown_min_chroma ({}) must be >= min_chroma ({})",
                            unknown_min_chroma, min_chroma));
  }
  return true;
}

ColorClasses::ColorClasses(std::vector<ColorClass> classes, const ColorThresholds& thresholds,
                           std::string_view source)
    : classes_(std::move(classes)), thresholds_(thresholds) {
  if (classes_.empty()) throw Error(fmt::format("{}: field 'classes': is empty", source));
  std::string why;
  if (!thresholds_.IsValid(&why)) throw Error(fmt::format("{}: {}", source, why));
  // Class indices are stored in 8-bit label images, with values kept for "none" and "unknown".
  constexpr int kMaxClasses = 250;
  if (size() > kMaxClasses) {
    throw Error(fmt::format("{}: field 'classes': {} classes, at most {} supported", source, size(),
                            kMaxClasses));
  }
  for (int i = 0; i < size(); ++i) {
    const ColorClass& a = classes_[i];
    if (a.name.empty() || a.name == kUnknownName) {
      throw Error(
          fmt::format("{}: field 'classes[{}].name': '{}' is not a class name ('{}' is "
                      "reserved for balls of no class)",
                      source, i, a.name, kUnknownName));
    }
    if (a.shades.empty()) {
      throw Error(fmt::format("{}: field 'classes[{}].shades': class '{}' has no shade", source, i,
                              a.name));
    }
    for (size_t s = 0; s < a.shades.size(); ++s) {
      const ColorShade& sh = a.shades[s];
      if (!(sh.sigma.lightness > 0.0 && sh.sigma.chroma > 0.0 && sh.sigma.hue_deg > 0.0)) {
        throw Error(
            fmt::format("{}: field 'classes[{}].shades[{}].sigma': class '{}': spreads "
                        "must be > 0",
                        source, i, s, a.name));
      }
    }
    for (int j = i + 1; j < size(); ++j) {
      if (a.name == classes_[j].name) {
        throw Error(
            fmt::format("{}: field 'classes[{}].name': duplicate class '{}' (also "
                        "classes[{}])",
                        source, j, a.name, i));
      }
    }
  }
}

int ColorClasses::Find(std::string_view name) const {
  for (int i = 0; i < size(); ++i) {
    if (classes_[i].name == name) return i;
  }
  return -1;
}

std::string ColorClasses::Name(int color) const {
  if (color >= 0 && color < size()) return classes_[color].name;
  return std::string(kUnknownName);
}

std::array<uint8_t, 3> ColorClasses::DisplayRgb(int color) const {
  if (color >= 0 && color < size()) return classes_[color].display_rgb;
  return kUnknownDisplayRgb;
}

double ColorClasses::Distance(const Lch& lch, const ColorShade& shade) {
  const double dl = (lch.lightness - shade.center.lightness) / shade.sigma.lightness;
  const double dc = (lch.chroma - shade.center.chroma) / shade.sigma.chroma;
  const double dh = HueDifferenceDeg(lch.hue_deg, shade.center.hue_deg) / shade.sigma.hue_deg;
  return std::sqrt(dl * dl + dc * dc + dh * dh);
}

ColorMatch ColorClasses::Match(const Lch& lch) const {
  ColorMatch best;
  best.distance = std::numeric_limits<double>::infinity();
  for (int k = 0; k < size(); ++k) {
    for (size_t s = 0; s < classes_[k].shades.size(); ++s) {
      const double d = Distance(lch, classes_[k].shades[s]);
      if (d < best.distance) best = {k, static_cast<int>(s), d};
    }
  }
  if (best.distance > thresholds_.max_distance || lch.chroma < thresholds_.min_chroma ||
      lch.lightness < thresholds_.min_lightness) {
    best.color = kUnknownColor;
  }
  return best;
}

int ColorClasses::PixelClass(const Lch& lch) const {
  if (lch.chroma < thresholds_.min_chroma || lch.lightness < thresholds_.min_lightness) {
    return kNoColor;
  }
  int best = kNoColor;
  double best_d = std::numeric_limits<double>::infinity();
  const double w2 = thresholds_.pixel_lc_weight * thresholds_.pixel_lc_weight;
  for (int k = 0; k < size(); ++k) {
    for (const ColorShade& s : classes_[k].shades) {
      const double dh = HueDifferenceDeg(lch.hue_deg, s.center.hue_deg) / s.sigma.hue_deg;
      if (dh > thresholds_.pixel_max_hue_distance ||
          lch.chroma < thresholds_.pixel_min_chroma_fraction * s.center.chroma) {
        continue;
      }
      const double dl = (lch.lightness - s.center.lightness) / s.sigma.lightness;
      const double dc = (lch.chroma - s.center.chroma) / s.sigma.chroma;
      const double d = dh * dh + w2 * (dl * dl + dc * dc);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
  }
  if (best != kNoColor) return best;
  return lch.chroma >= thresholds_.unknown_min_chroma &&
                 lch.lightness >= thresholds_.unknown_min_lightness
             ? kUnknownColor
             : kNoColor;
}

ColorClasses ReadColorClasses(const YamlNode& node) {
  CheckKeys(node, {"version", "max_distance", "pixel_max_hue_distance", "pixel_lc_weight",
                   "pixel_min_chroma_fraction", "min_chroma", "min_lightness", "unknown_min_chroma",
                   "unknown_min_lightness", "classes"});
  const YamlNode version = node["version"];
  if (version.AsInt() != kFormatVersion) {
    version.Fail(fmt::format(
        "unsupported version {} (expected {}; version 1 HSV thresholds are replaced by learned "
        "shades: see `pickplace colors learn` and the built-in colors.yaml)",
        version.AsInt(), kFormatVersion));
  }
  ColorThresholds t;
  if (const auto v = node.Find("max_distance")) t.max_distance = v->AsDouble();
  if (const auto v = node.Find("pixel_max_hue_distance")) t.pixel_max_hue_distance = v->AsDouble();
  if (const auto v = node.Find("pixel_lc_weight")) t.pixel_lc_weight = v->AsDouble();
  if (const auto v = node.Find("pixel_min_chroma_fraction")) {
    t.pixel_min_chroma_fraction = v->AsDouble();
  }
  if (const auto v = node.Find("min_chroma")) t.min_chroma = v->AsDouble();
  if (const auto v = node.Find("min_lightness")) t.min_lightness = v->AsDouble();
  if (const auto v = node.Find("unknown_min_chroma")) t.unknown_min_chroma = v->AsDouble();
  if (const auto v = node.Find("unknown_min_lightness")) {
    t.unknown_min_lightness = v->AsDouble();
  }
  const YamlNode list = node["classes"];
  std::vector<ColorClass> classes;
  for (size_t i = 0; i < list.SequenceSize(); ++i) classes.push_back(ReadClass(list.At(i)));
  return ColorClasses(std::move(classes), t, node.source());
}

ColorClasses ReadColorClassesFile(const std::filesystem::path& path) {
  return ReadColorClasses(YamlNode::LoadFile(path));
}

ColorClasses LoadColorClasses(const std::string& path) {
  const ConfigText text = LoadConfigText(path, kBuiltinColors);
  return ReadColorClasses(YamlNode::LoadString(text.text, text.source));
}

std::string ColorClassesYaml(const ColorClasses& classes, const std::string& header) {
  std::string out = header;
  if (!out.empty() && out.back() != '\n') out += '\n';
  const ColorThresholds& t = classes.thresholds();
  out += fmt::format("version: {}\n", kFormatVersion);
  out += fmt::format("max_distance: {:.3g}\npixel_max_hue_distance: {:.3g}\n", t.max_distance,
                     t.pixel_max_hue_distance);
  out += fmt::format("pixel_lc_weight: {:.3g}\npixel_min_chroma_fraction: {:.3g}\n",
                     t.pixel_lc_weight, t.pixel_min_chroma_fraction);
  out += fmt::format("min_chroma: {:.3g}\nmin_lightness: {:.3g}\n", t.min_chroma, t.min_lightness);
  out += fmt::format("unknown_min_chroma: {:.3g}\nunknown_min_lightness: {:.3g}\n",
                     t.unknown_min_chroma, t.unknown_min_lightness);
  out += "classes:\n";
  for (const ColorClass& c : classes.classes()) {
    out += fmt::format("  - name: {}\n", c.name);
    out += fmt::format("    display_rgb: [{}, {}, {}]\n", c.display_rgb[0], c.display_rgb[1],
                       c.display_rgb[2]);
    if (c.radius_mm) out += fmt::format("    radius_mm: {}\n", *c.radius_mm);
    out += "    shades:\n";
    for (const ColorShade& s : c.shades) {
      // Rounded as written, so the hue stays below 360.
      double hue = std::round(s.center.hue_deg * 10.0) / 10.0;
      if (hue >= kFullTurnDeg) hue -= kFullTurnDeg;
      out += fmt::format(
          "      - {{name: '{}', lch: [{:.1f}, {:.1f}, {:.1f}], sigma: [{:.2f}, {:.2f}, {:.2f}], "
          "samples: {}}}\n",
          s.name, s.center.lightness, s.center.chroma, hue, s.sigma.lightness, s.sigma.chroma,
          s.sigma.hue_deg, s.samples);
    }
  }
  return out;
}

}  // namespace pickplace::vision
