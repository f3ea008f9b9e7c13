#include "pickplace/vision/color_classes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"

namespace pickplace::vision {
namespace {

constexpr int kFormatVersion = 1;
constexpr std::string_view kBuiltinColors = "colors.yaml";
constexpr double kFullTurnDeg = 360.0;

// The hue interval as one or two plain [lo, hi) intervals within [0, 360).
std::vector<std::array<double, 2>> HueIntervals(const ColorClass& c) {
  if (!c.Wraps()) return {{c.hue_min_deg, c.hue_max_deg}};
  return {{c.hue_min_deg, kFullTurnDeg}, {0.0, c.hue_max_deg}};
}

bool HueRangesOverlap(const ColorClass& a, const ColorClass& b) {
  for (const auto& ia : HueIntervals(a)) {
    for (const auto& ib : HueIntervals(b)) {
      // Ranges are half-open, so classes may share a boundary value.
      if (std::max(ia[0], ib[0]) < std::min(ia[1], ib[1])) return true;
    }
  }
  return false;
}

std::string HueText(const ColorClass& c) {
  return fmt::format("hue {}..{} deg", c.hue_min_deg, c.hue_max_deg);
}

void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
    }
  }
}

ColorClass ReadClass(const YamlNode& node) {
  CheckKeys(node, {"name", "hue_deg", "min_saturation", "min_value", "min_chroma", "radius_mm",
                   "display_rgb"});
  ColorClass c;
  c.name = node["name"].AsString();
  if (c.name.empty()) node["name"].Fail("must not be empty");
  const YamlNode hue = node["hue_deg"];
  const std::vector<double> h = hue.AsDoubles(2);
  for (int i = 0; i < 2; ++i) {
    if (!(h[i] >= 0.0 && h[i] < kFullTurnDeg)) {
      hue.Fail(fmt::format("hue must be in [0, 360) deg, got {}", h[i]));
    }
  }
  if (h[0] == h[1]) hue.Fail(fmt::format("empty hue range [{}, {}]", h[0], h[1]));
  c.hue_min_deg = h[0];
  c.hue_max_deg = h[1];
  c.min_saturation = node["min_saturation"].AsDoubleInRange(0.0, 1.0);
  c.min_value = node["min_value"].AsDoubleInRange(0.0, 1.0);
  if (const std::optional<YamlNode> chroma = node.Find("min_chroma")) {
    const double v = chroma->AsDouble();
    // A chroma of 1 (the white level) or more would reject every ball of the class.
    if (!(v >= 0.0 && v < 1.0)) {
      chroma->Fail(fmt::format("class '{}': must be in [0, 1), got {}", c.name, v));
    }
    c.min_chroma = v;
  }
  const YamlNode radius = node["radius_mm"];
  c.radius_mm = radius.AsDouble();
  if (!(c.radius_mm > 0.0)) radius.Fail(fmt::format("must be > 0, got {}", c.radius_mm));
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

double ColorClass::HueWidthDeg() const {
  return Wraps() ? hue_max_deg + kFullTurnDeg - hue_min_deg : hue_max_deg - hue_min_deg;
}

bool ColorClass::ContainsHue(double hue_deg) const {
  if (Wraps()) return hue_deg >= hue_min_deg || hue_deg < hue_max_deg;
  return hue_deg >= hue_min_deg && hue_deg < hue_max_deg;
}

bool ColorClass::Contains(double hue_deg, double saturation, double value) const {
  return saturation >= min_saturation && value >= min_value && ContainsHue(hue_deg);
}

ColorClasses::ColorClasses(std::vector<ColorClass> classes, std::string_view source)
    : classes_(std::move(classes)) {
  if (classes_.empty()) throw Error(fmt::format("{}: field 'classes': is empty", source));
  // Class indices are stored in 8-bit label images, with one value kept for "no class".
  constexpr int kMaxClasses = 254;
  if (size() > kMaxClasses) {
    throw Error(fmt::format("{}: field 'classes': {} classes, at most {} supported", source, size(),
                            kMaxClasses));
  }
  for (int i = 0; i < size(); ++i) {
    for (int j = i + 1; j < size(); ++j) {
      const ColorClass& a = classes_[i];
      const ColorClass& b = classes_[j];
      if (a.name == b.name) {
        throw Error(
            fmt::format("{}: field 'classes[{}].name': duplicate class '{}' (also "
                        "classes[{}])",
                        source, j, b.name, i));
      }
      if (HueRangesOverlap(a, b)) {
        throw Error(
            fmt::format("{}: field 'classes[{}].hue_deg': classes '{}' ({}) and '{}' ({}) overlap",
                        source, j, a.name, HueText(a), b.name, HueText(b)));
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

int ColorClasses::Classify(double hue_deg, double saturation, double value) const {
  for (int i = 0; i < size(); ++i) {
    if (classes_[i].Contains(hue_deg, saturation, value)) return i;
  }
  return -1;
}

std::array<double, 3> RgbToHsv(double r, double g, double b) {
  const double max = std::max({r, g, b});
  const double min = std::min({r, g, b});
  const double chroma = max - min;
  const double saturation = max > 0.0 ? chroma / max : 0.0;
  double hue = 0.0;
  if (chroma > 0.0) {
    // The standard hexcone: 60 degrees per sextant.
    constexpr double kSextantDeg = 60.0;
    if (max == r) {
      hue = kSextantDeg * std::fmod((g - b) / chroma + 6.0, 6.0);
    } else if (max == g) {
      hue = kSextantDeg * ((b - r) / chroma + 2.0);
    } else {
      hue = kSextantDeg * ((r - g) / chroma + 4.0);
    }
    if (hue >= kFullTurnDeg) hue -= kFullTurnDeg;
  }
  return {hue, saturation, max};
}

ColorClasses ReadColorClasses(const YamlNode& node) {
  CheckKeys(node, {"version", "classes"});
  const YamlNode version = node["version"];
  if (version.AsInt() != kFormatVersion) {
    version.Fail(
        fmt::format("unsupported version {} (expected {})", version.AsInt(), kFormatVersion));
  }
  const YamlNode list = node["classes"];
  std::vector<ColorClass> classes;
  for (size_t i = 0; i < list.SequenceSize(); ++i) classes.push_back(ReadClass(list.At(i)));
  return ColorClasses(std::move(classes), node.source());
}

ColorClasses ReadColorClassesFile(const std::filesystem::path& path) {
  return ReadColorClasses(YamlNode::LoadFile(path));
}

ColorClasses LoadColorClasses(const std::string& path) {
  const ConfigText text = LoadConfigText(path, kBuiltinColors);
  return ReadColorClasses(YamlNode::LoadString(text.text, text.source));
}

}  // namespace pickplace::vision
