#include "pickplace/vision/color_learning.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::vision {
namespace {

// Median absolute deviation to standard deviation for a normal population.
constexpr double kMadToSigma = 1.4826;
constexpr double kFullTurnDeg = 360.0;
constexpr double kHalfTurnDeg = 180.0;
// Ray steps [px].
constexpr double kRayStepPx = 0.5;
// A declared class without display_rgb is drawn in its first shade's colour, scaled so its
// brightest channel is this (0-255).
constexpr double kDisplayPeak = 255.0;

void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
    }
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double MedianAbsoluteDeviation(const std::vector<double>& v, double center) {
  std::vector<double> d;
  d.reserve(v.size());
  for (double x : v) d.push_back(std::abs(x - center));
  return Median(std::move(d));
}

// Signed hue difference a - b in (-180, 180] [deg].
double SignedHueDeg(double a, double b) {
  double d = std::fmod(a - b, kFullTurnDeg);
  if (d > kHalfTurnDeg) d -= kFullTurnDeg;
  if (d <= -kHalfTurnDeg) d += kFullTurnDeg;
  return d;
}

struct Balanced {
  const cv::Mat& image;
  std::array<double, 3> gains;
  double white_level;
  Lch At(int x, int y) const {
    const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
    auto ch = [&](int c) { return std::min(255.0, std::round(p[c] * gains[c])) / white_level; };
    return LchFromRgb(ch(2), ch(1), ch(0));
  }
};

// Pixels of one shade: its colour and shade label, and the first ball's robust centre.
struct Pool {
  std::string color, shade;
  std::vector<double> l, c, h;
  int balls = 0;
  std::array<double, 3> rgb_sum{0.0, 0.0, 0.0};  // balanced, for the display colour
  Lch first;                                     // the first ball's centre
  std::string shade_name;                        // when not `shade` (a second shade of a label)
};

// Medians (the hue's circular median) and 1.4826 x the median absolute deviations, floored.
ColorShade Stats(const Pool& p, const ColorLearningOptions& options) {
  ColorShade s;
  s.name = p.shade_name.empty() ? p.shade : p.shade_name;
  s.samples = static_cast<int>(p.l.size());
  double sx = 0.0, sy = 0.0;
  for (double hv : p.h) {
    sx += std::cos(hv * std::numbers::pi / kHalfTurnDeg);
    sy += std::sin(hv * std::numbers::pi / kHalfTurnDeg);
  }
  const double mean_h = std::atan2(sy, sx) * kHalfTurnDeg / std::numbers::pi;
  std::vector<double> dh;
  dh.reserve(p.h.size());
  for (double hv : p.h) dh.push_back(SignedHueDeg(hv, mean_h));
  const double med_dh = Median(dh);
  const double hue = std::fmod(mean_h + med_dh + 2.0 * kFullTurnDeg, kFullTurnDeg);
  s.center = {Median(p.l), Median(p.c), hue};
  s.sigma.lightness = std::max(options.min_lightness_sigma,
                               kMadToSigma * MedianAbsoluteDeviation(p.l, s.center.lightness));
  s.sigma.chroma = std::max(options.min_chroma_sigma,
                            kMadToSigma * MedianAbsoluteDeviation(p.c, s.center.chroma));
  s.sigma.hue_deg =
      std::max(options.min_hue_sigma_deg, kMadToSigma * MedianAbsoluteDeviation(dh, med_dh));
  return s;
}

// A shade at `center` with the floor spreads.
ColorShade FloorShade(const Lch& center, const ColorLearningOptions& options) {
  ColorShade s;
  s.center = center;
  s.sigma = {options.min_lightness_sigma, options.min_chroma_sigma, options.min_hue_sigma_deg};
  return s;
}

}  // namespace

const FrameLabels* BallLabels::FindFrame(const std::filesystem::path& image) const {
  for (const FrameLabels& f : frames) {
    if (f.path == image || std::filesystem::path(f.file).filename() == image.filename()) return &f;
  }
  return nullptr;
}

BallLabels ReadBallLabels(const YamlNode& node, const std::filesystem::path& folder) {
  BallLabels labels;
  labels.source = node.source();
  if (const auto colors = node.Find("colors")) {
    for (size_t i = 0; i < colors->SequenceSize(); ++i) {
      const YamlNode c = colors->At(i);
      CheckKeys(c, {"name", "display_rgb"});
      ClassDeclaration d;
      d.name = c["name"].AsString();
      if (d.name.empty()) c["name"].Fail("must not be empty");
      if (const auto rgb = c.Find("display_rgb")) {
        const std::vector<double> v = rgb->AsDoubles(3);
        std::array<uint8_t, 3> out{};
        for (int k = 0; k < 3; ++k) {
          if (!(v[k] >= 0.0 && v[k] <= 255.0)) {
            rgb->Fail(fmt::format("channels must be in [0, 255], got {}", v[k]));
          }
          out[k] = static_cast<uint8_t>(std::lround(v[k]));
        }
        d.display_rgb = out;
      }
      labels.colors.push_back(d);
    }
  }
  const YamlNode frames = node["frames"];
  for (size_t i = 0; i < frames.SequenceSize(); ++i) {
    const YamlNode f = frames.At(i);
    FrameLabels frame;
    frame.entry = f.path();
    frame.file = f["file"].AsString();
    if (frame.file.empty()) f["file"].Fail("must not be empty");
    frame.path = folder / frame.file;
    if (const auto balls = f.Find("balls")) {
      for (size_t j = 0; j < balls->SequenceSize(); ++j) {
        const YamlNode b = balls->At(j);
        BallLabel ball;
        ball.entry = b.path();
        ball.color = b["color"].AsString();
        if (ball.color.empty()) b["color"].Fail("must not be empty");
        const YamlNode center = b["center_px"];
        const std::vector<double> c = center.AsDoubles(2);
        if (!(c[0] >= 0.0 && c[1] >= 0.0)) {
          center.Fail(fmt::format("pixel must not be negative, got [{}, {}]", c[0], c[1]));
        }
        ball.center_px = Eigen::Vector2d(c[0], c[1]);
        if (const auto shade = b.Find("shade")) ball.shade = shade->AsString();
        if (const auto region = b.Find("region")) ball.region = region->AsString();
        if (!labels.colors.empty() &&
            std::none_of(labels.colors.begin(), labels.colors.end(),
                         [&](const ClassDeclaration& d) { return d.name == ball.color; })) {
          b["color"].Fail(fmt::format("colour '{}' is not among the declared colors", ball.color));
        }
        frame.balls.push_back(std::move(ball));
      }
    }
    labels.frames.push_back(std::move(frame));
  }
  for (size_t i = 0; i < labels.colors.size(); ++i) {
    bool used = false;
    for (const FrameLabels& f : labels.frames) {
      for (const BallLabel& b : f.balls) used = used || b.color == labels.colors[i].name;
    }
    if (!used) {
      throw Error(fmt::format("{}: field 'colors[{}]': colour '{}' has no ball", labels.source, i,
                              labels.colors[i].name));
    }
  }
  return labels;
}

BallLabels ReadBallLabelsFile(const std::filesystem::path& path) {
  return ReadBallLabels(YamlNode::LoadFile(path), path.parent_path());
}

bool ColorLearningOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why != nullptr) *why = std::move(m);
    return false;
  };
  if (!(white_level > 0.0 && white_level <= 255.0)) return fail("white_level must be in (0, 255]");
  if (rays < 4) return fail(fmt::format("rays must be >= 4, got {}", rays));
  if (center_patch_px < 0) return fail("center_patch_px must be >= 0");
  if (!(ray_max_hue_deg > 0.0) ||
      !(ray_min_chroma_fraction >= 0.0 && ray_min_chroma_fraction < 1.0))
    return fail("ray_max_hue_deg must be > 0 and ray_min_chroma_fraction in [0, 1)");
  if (!(min_radius_px > 0.0 && max_radius_px > min_radius_px))
    return fail("min_radius_px and max_radius_px must satisfy 0 < min < max");
  if (!(sample_fraction > 0.0 && sample_fraction <= 1.0))
    return fail("sample_fraction must be in (0, 1]");
  if (!(min_lightness_sigma > 0.0 && min_chroma_sigma > 0.0 && min_hue_sigma_deg > 0.0))
    return fail("the sigma floors must be > 0");
  return thresholds.IsValid(why);
}

std::string ColorLearningSummary::BriefReport() const {
  int balls = 0, pixels = 0;
  for (const LearnedShade& s : shades) {
    balls += s.balls;
    pixels += s.pixels;
  }
  return fmt::format("{}: {} shades from {} balls ({} pixels), {:.1f} ms", message, shades.size(),
                     balls, pixels, 1e3 * time_s);
}

ColorClasses LearnColorClasses(const std::vector<ColorExample>& examples,
                               const ColorLearningOptions& options,
                               const std::vector<ClassDeclaration>& declared,
                               ColorLearningSummary* summary) {
  Stopwatch watch;
  std::string why;
  if (!options.IsValid(&why)) throw Error("colour learning options: " + why);
  ColorLearningSummary local;
  ColorLearningSummary& sum = summary != nullptr ? *summary : local;
  sum = {};
  std::vector<Pool> pools;  // in first-seen order
  for (const ColorExample& ex : examples) {
    if (ex.image_bgr.empty() || ex.image_bgr.type() != CV_8UC3) {
      throw Error(fmt::format("{}: not an 8-bit colour image", ex.name));
    }
    const Balanced img{ex.image_bgr, ex.gains_bgr, options.white_level};
    const int w = ex.image_bgr.cols, h = ex.image_bgr.rows;
    for (const BallLabel& ball : ex.balls) {
      const int cx = static_cast<int>(std::lround(ball.center_px.x()));
      const int cy = static_cast<int>(std::lround(ball.center_px.y()));
      if (cx < 0 || cy < 0 || cx >= w || cy >= h) {
        throw Error(fmt::format("{}: {}: centre ({:.1f}, {:.1f}) lies outside the {}x{} image {}",
                                ex.name, ball.entry, ball.center_px.x(), ball.center_px.y(), w, h,
                                ex.name));
      }
      // The centre's colour: per-channel median over the patch.
      const int pr = options.center_patch_px;
      std::array<std::vector<double>, 3> ch;
      for (int y = std::max(0, cy - pr); y <= std::min(h - 1, cy + pr); ++y) {
        for (int x = std::max(0, cx - pr); x <= std::min(w - 1, cx + pr); ++x) {
          const cv::Vec3b p = ex.image_bgr.at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) {
            ch[c].push_back(std::min(255.0, std::round(p[c] * ex.gains_bgr[c])) /
                            options.white_level);
          }
        }
      }
      const Lch center = LchFromRgb(Median(ch[2]), Median(ch[1]), Median(ch[0]));
      if (center.chroma < options.thresholds.min_chroma) {
        throw Error(fmt::format(
            "{}: {}: the {} ball's centre ({:.0f}, {:.0f}) shows no colour (chroma {:.1f} below "
            "{:.1f}): is the centre right?",
            ex.name, ball.entry, ball.color, ball.center_px.x(), ball.center_px.y(), center.chroma,
            options.thresholds.min_chroma));
      }
      // The ball's radius: the median length of rays that keep the centre's colour.
      std::vector<double> lengths;
      for (int r = 0; r < options.rays; ++r) {
        const double a = 2.0 * std::numbers::pi * r / options.rays;
        const Eigen::Vector2d dir(std::cos(a), std::sin(a));
        double t = 0.0;
        while (t < options.max_radius_px) {
          const Eigen::Vector2d q = ball.center_px + (t + kRayStepPx) * dir;
          const int x = static_cast<int>(std::lround(q.x())),
                    y = static_cast<int>(std::lround(q.y()));
          if (x < 0 || y < 0 || x >= w || y >= h) break;
          const Lch p = img.At(x, y);
          if (HueDifferenceDeg(p.hue_deg, center.hue_deg) > options.ray_max_hue_deg ||
              p.chroma < options.ray_min_chroma_fraction * center.chroma) {
            break;
          }
          t += kRayStepPx;
        }
        lengths.push_back(t);
      }
      const double radius = Median(lengths);
      sum.ball_radii_px.push_back(radius);
      if (radius < options.min_radius_px) {
        throw Error(fmt::format(
            "{}: {}: the {} ball at ({:.0f}, {:.0f}) is {:.1f} px in radius, below {:.1f} px: is "
            "the centre right?",
            ex.name, ball.entry, ball.color, ball.center_px.x(), ball.center_px.y(), radius,
            options.min_radius_px));
      }
      Pool ball_pixels{ball.color, ball.shade, {}, {}, {}, 1, {}, {}, {}};
      const double rs = options.sample_fraction * radius;
      for (int y = static_cast<int>(std::floor(ball.center_px.y() - rs));
           y <= static_cast<int>(std::ceil(ball.center_px.y() + rs)); ++y) {
        for (int x = static_cast<int>(std::floor(ball.center_px.x() - rs));
             x <= static_cast<int>(std::ceil(ball.center_px.x() + rs)); ++x) {
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          if ((Eigen::Vector2d(x, y) - ball.center_px).squaredNorm() > rs * rs) continue;
          const Lch p = img.At(x, y);
          ball_pixels.l.push_back(p.lightness);
          ball_pixels.c.push_back(p.chroma);
          ball_pixels.h.push_back(p.hue_deg);
          const cv::Vec3b v = ex.image_bgr.at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) {
            ball_pixels.rgb_sum[c] += std::min(255.0, v[2 - c] * ex.gains_bgr[2 - c]);
          }
        }
      }
      // The ball joins the first shade of its colour and shade label whose first ball it is
      // close to (within max_distance at the spread floors); else it starts a shade of its own
      // (the same colour under another light or another lab's ball).
      ball_pixels.first = Stats(ball_pixels, options).center;
      auto it = std::find_if(pools.begin(), pools.end(), [&](const Pool& p) {
        return p.color == ball.color && p.shade == ball.shade &&
               ColorClasses::Distance(ball_pixels.first, FloorShade(p.first, options)) <=
                   options.thresholds.max_distance;
      });
      if (it == pools.end()) {
        const int same =
            static_cast<int>(std::count_if(pools.begin(), pools.end(), [&](const Pool& p) {
              return p.color == ball.color && p.shade == ball.shade;
            }));
        if (same > 0) {
          ball_pixels.shade_name =
              fmt::format("{}{}{}", ball.shade, ball.shade.empty() ? "shade" : "-", same + 1);
        }
        pools.push_back(std::move(ball_pixels));
        continue;
      }
      ++it->balls;
      it->l.insert(it->l.end(), ball_pixels.l.begin(), ball_pixels.l.end());
      it->c.insert(it->c.end(), ball_pixels.c.begin(), ball_pixels.c.end());
      it->h.insert(it->h.end(), ball_pixels.h.begin(), ball_pixels.h.end());
      for (int c = 0; c < 3; ++c) it->rgb_sum[c] += ball_pixels.rgb_sum[c];
    }
  }
  if (pools.empty()) {
    sum.termination = ColorLearningTermination::kNoExamples;
    sum.message = "no labelled ball";
    throw Error("colour learning: no labelled ball in the examples");
  }
  // Classes in declared order, then first appearance.
  std::vector<std::string> order;
  for (const ClassDeclaration& d : declared) order.push_back(d.name);
  for (const Pool& p : pools) {
    if (std::find(order.begin(), order.end(), p.color) == order.end()) order.push_back(p.color);
  }
  std::vector<ColorClass> classes;
  for (const std::string& name : order) {
    ColorClass k;
    k.name = name;
    std::array<double, 3> rgb{0.0, 0.0, 0.0};
    for (const Pool& p : pools) {
      if (p.color != name) continue;
      const ColorShade s = Stats(p, options);
      k.shades.push_back(s);
      sum.shades.push_back({p.color, s.name, p.balls, static_cast<int>(p.l.size())});
      if (k.shades.size() == 1) {
        for (int c = 0; c < 3; ++c) rgb[c] = p.rgb_sum[c] / std::max<size_t>(1, p.l.size());
      }
    }
    const auto d = std::find_if(declared.begin(), declared.end(),
                                [&](const ClassDeclaration& x) { return x.name == name; });
    if (d != declared.end() && d->display_rgb) {
      k.display_rgb = *d->display_rgb;
    } else {
      const double peak = std::max({rgb[0], rgb[1], rgb[2], 1.0});
      for (int c = 0; c < 3; ++c) {
        k.display_rgb[c] = static_cast<uint8_t>(std::lround(kDisplayPeak * rgb[c] / peak));
      }
    }
    if (k.shades.empty()) {
      throw Error(fmt::format("colour learning: colour '{}' has no ball", name));
    }
    classes.push_back(std::move(k));
  }
  sum.termination = ColorLearningTermination::kLearned;
  sum.message = "learned";
  sum.time_s = watch.ElapsedSeconds();
  return ColorClasses(std::move(classes), options.thresholds, "(learned colour classes)");
}

}  // namespace pickplace::vision
