#include "pickplace/vision/ball_detector.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "internal/outline_refinement.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::vision {
namespace {

constexpr uint8_t kNoClass = 0;
// The pixel class of a strong colour of no class (ColorClasses::PixelClass's kUnknownColor).
constexpr uint8_t kUnknownLabel = 255;
constexpr uint8_t kMaskOn = 255;
// Coarse blobs with fewer samples than this are noise (a ball covers tens of samples), ...
constexpr int kMinCoarseSamples = 2;
// ... as are blobs smaller than this fraction of the smallest ball's area.
constexpr double kMinCoarseAreaFraction = 0.25;
// Iterations of the robust circle fit (outline points cut by occluders are dropped each time).
constexpr int kCircleFitIterations = 4;
// Angular bins for measuring how much of a ball's outline was seen.
constexpr int kOutlineBins = 72;
// An outline seen over at least this fraction is complete: the blob is the whole silhouette and
// its area centroid is used.
constexpr double kCompleteOutline = 0.98;
// Below this outline fraction an ellipse is poorly constrained; the circle's centre is used.
constexpr double kMinEllipseOutline = 0.6;
// Subpixel outline passes, each centring the edge profiles on the previous pass's circle. More
// than one pass measured worse on the twin: profiles drift into the balls' cast shadows.
constexpr int kRefinementPasses = 1;
// Contour points sit on boundary pixel centres, half a pixel inside the true edge [px].
constexpr double kContourInsetPx = 0.5;
// The distance transform's maximum (to the nearest background pixel centre) exceeds the radius
// of the contour through boundary pixel centres by about one pixel [px].
constexpr double kInscribedToContourPx = 1.0;
// Outline normals for centre voting come from the chord between the points this many steps
// before and after (a pixel contour's direction is too coarse from neighbours alone).
constexpr int kNormalSpan = 3;
// Fewest votes in a centre's 3x3 cell for a seed (a ball's arc gives dozens).
constexpr int kMinCentreVotes = 12;
// The retry threshold for splitting lies this far from split_core_fraction towards 1.
constexpr double kOverlapCoreStep = 0.35;
// Cores smaller than this fraction of the expected core area are noise, not a separate ball.
constexpr double kMinCoreAreaFraction = 0.15;
// The rest of an oversized blob beyond its one ball: the ball's disc is cleared this far beyond
// its radius [px], and a rest smaller than this fraction of a ball's area is nothing.
constexpr double kRemainderClearPx = 1.0;
constexpr double kMinRemainderFraction = 0.3;
// Two detections of one class closer than this fraction of their radius are the same ball.
constexpr double kDuplicateFraction = 0.5;
// A circle with at least this share of its outline inside the image is not cut by its edge (a
// whole ball near the edge, squashed by the lens, fits a circle reaching slightly beyond it).
constexpr double kWholeInImage = 0.85;
// There, it needs sharp edges on at least this share of the in-image outline.
constexpr double kBorderMinEdgeFraction = 0.3;
// Ellipses flatter than this are no ball seen through the lens.
constexpr double kMaxEllipseAxisRatio = 1.6;
// ... and a blob filling less than this share of its ellipse (or more than its inverse) is not
// one ball.
constexpr double kMinEllipseFill = 0.85;
// The fitted circle's radius lies within [tolerance x minor, major / tolerance] semi-axis.
constexpr double kEllipseSizeTolerance = 0.8;
// The radius used for the on-board test when no radius is known [mm].
constexpr double kNominalRadiusMm = 10.0;
// White-square samples darker than this fraction of the median are covered by something dark.
constexpr double kMinWhiteFraction = 0.6;
// The bright-neutral white balance samples one pixel in this many per row and column.
constexpr int kFallbackStride = 4;
// Fewest bright near-neutral pixels for that white balance.
constexpr int kMinFallbackPixels = 50;
// The Hough retry over unknown sizes tries radii this factor apart (the vote's 3x3 cells absorb
// a few percent).
constexpr double kRadiusStepFactor = 1.12;
// The smallest ball in the image is looked for on a kSizeGrid x kSizeGrid grid of image points;
// towards the corners the lens shrinks balls by up to this factor more.
constexpr int kSizeGrid = 3;
constexpr double kSizeGridMargin = 0.8;

int LabelOf(int pixel_class) {
  return pixel_class == kUnknownColor ? kUnknownLabel
         : pixel_class == kNoColor    ? kNoClass
                                      : pixel_class + 1;
}

}  // namespace

bool BallDetectorOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (lut_bits < 4 || lut_bits > 8)
    return fail(fmt::format("lut_bits must be in [4, 8], got {}", lut_bits));
  if (coarse_step_px < 1)
    return fail(fmt::format("coarse_step_px must be >= 1, got {}", coarse_step_px));
  if (!(white_level > 0.0 && white_level <= 255.0)) {
    return fail(fmt::format("white_level must be in (0, 255], got {}", white_level));
  }
  if (!(white_max_saturation > 0.0 && white_max_saturation <= 1.0)) {
    return fail(
        fmt::format("white_max_saturation must be in (0, 1], got {}", white_max_saturation));
  }
  if (white_patch_radius_px < 0 || min_white_samples < 1 || !(max_gain >= 1.0)) {
    return fail("white_patch_radius_px must be >= 0, min_white_samples >= 1 and max_gain >= 1");
  }
  if (!(min_radius_px > 0.0 && max_radius_px > min_radius_px)) {
    return fail(fmt::format("radius range must satisfy 0 < min < max, got {} and {}", min_radius_px,
                            max_radius_px));
  }
  if (!(min_radius_mm > 0.0 && max_radius_mm > min_radius_mm)) {
    return fail(
        fmt::format("min_radius_mm and max_radius_mm must satisfy 0 < min < max, got {} "
                    "and {}",
                    min_radius_mm, max_radius_mm));
  }
  if (!(min_radius_fraction > 0.0 && max_radius_fraction > min_radius_fraction)) {
    return fail(fmt::format("radius fractions must satisfy 0 < min < max, got {} and {}",
                            min_radius_fraction, max_radius_fraction));
  }
  if (fixed_radius_mm && !(*fixed_radius_mm > 0.0)) {
    return fail(fmt::format("fixed_radius_mm must be > 0, got {}", *fixed_radius_mm));
  }
  if (!(fallback_percentile >= 0.0 && fallback_percentile < 1.0) || fallback_clip_level < 1 ||
      fallback_clip_level > 256) {
    return fail("fallback_percentile must be in [0, 1) and fallback_clip_level in [1, 256]");
  }
  if (!(min_radius_ratio > 0.0 && max_radius_ratio > min_radius_ratio)) {
    return fail(fmt::format("radius ratios must satisfy 0 < min < max, got {} and {}",
                            min_radius_ratio, max_radius_ratio));
  }
  if (!(split_area_ratio > 1.0) || !(split_core_fraction > 0.0 && split_core_fraction < 1.0)) {
    return fail("split_area_ratio must be > 1 and split_core_fraction in (0, 1)");
  }
  if (!(partial_max_color_distance > 0.0) || !(off_board_max_color_distance > 0.0) ||
      !(partial_min_radius_mm >= 0.0)) {
    return fail(fmt::format(
        "partial_max_color_distance and off_board_max_color_distance must be > 0, "
        "partial_min_radius_mm >= 0, got {}, {} and {}",
        partial_max_color_distance, off_board_max_color_distance, partial_min_radius_mm));
  }
  if (!(border_max_color_distance > 0.0)) {
    return fail(
        fmt::format("border_max_color_distance must be > 0, got {}", border_max_color_distance));
  }
  if (!(partial_max_color_distance > 0.0)) {
    return fail(
        fmt::format("partial_max_color_distance must be > 0, got {}", partial_max_color_distance));
  }
  for (const double f : {unknown_min_outline_fraction, unknown_min_edge_fraction,
                         off_board_min_outline_fraction, partial_outline_fraction}) {
    if (!(f >= 0.0 && f <= 1.0)) {
      return fail(fmt::format(
          "unknown_min_outline_fraction, unknown_min_edge_fraction, "
          "off_board_min_outline_fraction and partial_outline_fraction must be in [0, 1], got {}",
          f));
    }
  }

  if (!(outline_inlier_px > 0.0) || !(min_outline_fraction > 0.0 && min_outline_fraction <= 1.0) ||
      !(max_fit_rms_px > 0.0)) {
    return fail("outline_inlier_px and max_fit_rms_px must be > 0, min_outline_fraction in (0, 1]");
  }
  if (!std::isfinite(board_margin_mm)) return fail("board_margin_mm must be finite");
  if (static_cast<double>(coarse_step_px) > min_radius_px) {
    return fail(fmt::format("coarse_step_px ({}) must not exceed min_radius_px ({})",
                            coarse_step_px, min_radius_px));
  }
  return true;
}

std::string_view BallRegionName(BallRegion region) {
  switch (region) {
    case BallRegion::kOnBoard:
      return "on_board";
    case BallRegion::kOffBoard:
      return "off_board";
    case BallRegion::kUnknown:
      return "unknown";
  }
  return "unknown";
}

std::string_view WhiteSourceName(WhiteSource source) {
  switch (source) {
    case WhiteSource::kNone:
      return "none";
    case WhiteSource::kBoard:
      return "board";
    case WhiteSource::kBrightNeutral:
      return "bright_neutral";
  }
  return "none";
}

std::string BallDetectionSummary::BriefReport() const {
  return fmt::format(
      "white gains (b, g, r) = ({:.3f}, {:.3f}, {:.3f}) from {} {}, {} coarse blobs, {} "
      "rejected, {} split, {:.3f} ms",
      white_gains_bgr[0], white_gains_bgr[1], white_gains_bgr[2], white_samples,
      white_source == WhiteSource::kBoard           ? "white squares"
      : white_source == WhiteSource::kBrightNeutral ? "bright neutral pixels"
                                                    : "(none)",
      coarse_blobs, rejected_blobs, split_blobs, 1e3 * time_s);
}

struct BallDetector::Impl {
  ColorClasses classes;
  BallDetectorOptions options;
  std::vector<uint8_t> lut;  // quantised RGB index -> class + 1 (kNoClass: none)
  // Per-channel parts of the lookup index under the current white balance.
  std::array<uint32_t, 256> index_b{}, index_g{}, index_r{};
  std::array<double, 3> gains{1.0, 1.0, 1.0};

  // Reusable buffers.
  cv::Mat coarse;                   // class + 1 per coarse sample
  std::vector<int> coarse_visited;  // component id per coarse sample, -1 unvisited
  std::vector<int> stack;
  std::vector<int> component_labels;
  cv::Mat crop_mask, crop_labels, crop_stats, crop_centroids;
  std::vector<int> votes, voted_cells;  // centre votes of KnownRadiusCentre, cells voted for
  cv::Mat blob, filled, distance, cores, core_labels, core_stats, core_centroids, part;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<Eigen::Vector2d> contour_points, refined_points;
  std::vector<internal::OutlinePoint> refined;
  std::vector<cv::Point2f> ellipse_points;
  std::vector<char> use;
  std::array<std::array<int, 256>, 3> channel_histogram{};
  // The white-balanced 8-bit value, min(255, round(gain x value)), per channel (b, g, r).
  std::array<std::array<uint8_t, 256>, 3> balanced{};
  std::vector<std::array<int, 4>> fallback_samples;  // b, g, r, brightness
  internal::OutlineRefinementOptions refinement;

  Impl(ColorClasses c, const BallDetectorOptions& o) : classes(std::move(c)), options(o) {
    std::string why;
    if (!options.IsValid(&why)) throw Error("ball detector options: " + why);
    BuildLookupTable();
    SetGains({1.0, 1.0, 1.0});
  }

  void BuildLookupTable() {
    const int bits = options.lut_bits;
    const int levels = 1 << bits;
    const double bin = 256.0 / levels;
    lut.assign(static_cast<size_t>(levels) * levels * levels, kNoClass);
    // The centre of the quantisation bin stands for all values in it; colours are relative to
    // the white level.
    std::vector<double> linear(levels);
    for (int i = 0; i < levels; ++i)
      linear[i] = SrgbToLinear((i + 0.5) * bin / options.white_level);
    for (int r = 0; r < levels; ++r) {
      for (int g = 0; g < levels; ++g) {
        for (int b = 0; b < levels; ++b) {
          const Lch lch = LchFromLinearRgb(linear[r], linear[g], linear[b]);
          lut[(static_cast<size_t>(r) << (2 * bits)) | (g << bits) | b] =
              static_cast<uint8_t>(LabelOf(classes.PixelClass(lch)));
        }
      }
    }
  }

  void SetGains(const std::array<double, 3>& gains_bgr) {
    gains = gains_bgr;
    const int bits = options.lut_bits;
    const int shift = 8 - bits;
    for (int v = 0; v < 256; ++v) {
      auto q = [&](double gain) {
        return static_cast<uint32_t>(std::clamp(std::lround(v * gain), 0L, 255L)) >> shift;
      };
      index_b[v] = q(gains[0]);
      index_g[v] = q(gains[1]) << bits;
      index_r[v] = q(gains[2]) << (2 * bits);
      for (int c = 0; c < 3; ++c) {
        balanced[c][v] = static_cast<uint8_t>(std::clamp(std::lround(v * gains[c]), 0L, 255L));
      }
    }
  }

  uint8_t ClassAt(const uint8_t* bgr) const {
    return lut[index_b[bgr[0]] | index_g[bgr[1]] | index_r[bgr[2]]];
  }

  // Gains that map the image's brightest near-neutral pixels to white_level; false when there
  // are too few.
  bool BrightNeutralGains(const cv::Mat& image, std::array<double, 3>* g, int* used) {
    fallback_samples.clear();
    const int clip = options.fallback_clip_level;
    for (int y = kFallbackStride / 2; y < image.rows; y += kFallbackStride) {
      const uint8_t* row = image.ptr<uint8_t>(y);
      for (int x = kFallbackStride / 2; x < image.cols; x += kFallbackStride) {
        const uint8_t* p = row + 3 * x;
        const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
        if (hi >= clip || hi == 0) continue;
        if (hi - lo > options.white_max_saturation * hi) continue;
        fallback_samples.push_back({p[0], p[1], p[2], p[0] + p[1] + p[2]});
      }
    }
    if (static_cast<int>(fallback_samples.size()) < kMinFallbackPixels) return false;
    const auto nth = fallback_samples.begin() +
                     static_cast<std::ptrdiff_t>(options.fallback_percentile *
                                                 static_cast<double>(fallback_samples.size() - 1));
    std::nth_element(fallback_samples.begin(), nth, fallback_samples.end(),
                     [](const auto& a, const auto& b) { return a[3] < b[3]; });
    const int bright = static_cast<int>(fallback_samples.end() - nth);
    if (bright < 1) return false;
    for (int c = 0; c < 3; ++c) {
      std::vector<int> values;
      values.reserve(bright);
      for (auto it = nth; it != fallback_samples.end(); ++it) values.push_back((*it)[c]);
      std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
      (*g)[c] = std::clamp(options.white_level / std::max(values[values.size() / 2], 1),
                           1.0 / options.max_gain, options.max_gain);
    }
    *used = bright;
    return true;
  }

  // Gains that map the board's white squares to white_level, else (white_balance_fallback) the
  // brightest near-neutral pixels; leaves gains at 1 when neither is usable.
  int WhiteBalance(const cv::Mat& image, const BoardRegion* region, WhiteSource* source) {
    std::array<double, 3> g{1.0, 1.0, 1.0};
    int used = 0;
    *source = WhiteSource::kNone;
    if (options.white_balance && region != nullptr) {
      const int pr = options.white_patch_radius_px;
      std::vector<std::array<double, 3>> samples;
      for (const Eigen::Vector2d& p : region->white_square_centers_px()) {
        const int x0 = static_cast<int>(std::lround(p.x())) - pr;
        const int y0 = static_cast<int>(std::lround(p.y())) - pr;
        if (x0 < 0 || y0 < 0 || x0 + 2 * pr >= image.cols || y0 + 2 * pr >= image.rows) continue;
        std::array<double, 3> sum{0.0, 0.0, 0.0};
        for (int y = y0; y <= y0 + 2 * pr; ++y) {
          const uint8_t* row = image.ptr<uint8_t>(y);
          for (int x = x0; x <= x0 + 2 * pr; ++x) {
            for (int c = 0; c < 3; ++c) sum[c] += row[3 * x + c];
          }
        }
        // HSV saturation: (max - min) / max.
        const double hi = std::max({sum[0], sum[1], sum[2]});
        const double lo = std::min({sum[0], sum[1], sum[2]});
        if (hi > 0.0 && hi - lo <= options.white_max_saturation * hi) samples.push_back(sum);
      }
      // Dark samples are covered by the arm or a shadow.
      auto brightness = [](const std::array<double, 3>& s) { return s[0] + s[1] + s[2]; };
      std::vector<double> levels;
      for (const auto& s : samples) levels.push_back(brightness(s));
      if (!levels.empty()) {
        std::nth_element(levels.begin(), levels.begin() + levels.size() / 2, levels.end());
        const double median = levels[levels.size() / 2];
        std::erase_if(samples,
                      [&](const auto& s) { return brightness(s) < kMinWhiteFraction * median; });
      }
      if (static_cast<int>(samples.size()) >= options.min_white_samples) {
        const double patch = (2.0 * pr + 1.0) * (2.0 * pr + 1.0);
        for (int c = 0; c < 3; ++c) {
          std::vector<double> values;
          for (const auto& s : samples) values.push_back(s[c] / patch);
          std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
          const double median = values[values.size() / 2];
          g[c] = std::clamp(options.white_level / std::max(median, 1.0), 1.0 / options.max_gain,
                            options.max_gain);
        }
        used = static_cast<int>(samples.size());
        *source = WhiteSource::kBoard;
      }
    }
    if (options.white_balance && options.white_balance_fallback && used == 0 &&
        BrightNeutralGains(image, &g, &used)) {
      *source = WhiteSource::kBrightNeutral;
    }
    if (g != gains) SetGains(g);
    return used;
  }

  struct CoarseBlob {
    uint8_t label = 0;
    int id = 0;  // its cells' value in coarse_visited
    int count = 0;
    int min_x = 0, min_y = 0, max_x = 0, max_y = 0;  // coarse cells
  };

  // The smallest image radius a ball may have anywhere in the image [px]: with a board region,
  // a ball of min_radius_mm (or the fixed radius) at a grid of image points, else the image-size
  // range's lower end.
  double SmallestBallPx(const cv::Mat& image, const BoardRegion* region) const {
    const double diagonal = std::hypot(image.cols, image.rows);
    const double no_board = std::max(options.min_radius_px, options.min_radius_fraction * diagonal);
    if (region == nullptr) return no_board;
    double r_mm = options.fixed_radius_mm.value_or(options.min_radius_mm);
    for (const ColorClass& c : classes.classes()) r_mm = std::min(r_mm, c.radius_mm.value_or(r_mm));
    double smallest = std::numeric_limits<double>::infinity();
    for (int gy = 0; gy < kSizeGrid; ++gy) {
      for (int gx = 0; gx < kSizeGrid; ++gx) {
        const Eigen::Vector2d p((gx + 0.5) * image.cols / kSizeGrid,
                                (gy + 0.5) * image.rows / kSizeGrid);
        if (const std::optional<double> e = region->ExpectedRadiusPx(p, r_mm)) {
          smallest = std::min(smallest, *e);
        }
      }
    }
    if (!std::isfinite(smallest)) return no_board;
    // Towards the image's corners the lens shrinks balls further than at the grid's points.
    return std::max(options.min_radius_px, kSizeGridMargin * smallest);
  }

  void CoarsePass(const cv::Mat& image, double smallest_ball_px, std::vector<CoarseBlob>* blobs) {
    const int step = options.coarse_step_px;
    const int cw = image.cols / step, ch = image.rows / step;
    coarse.create(ch, cw, CV_8U);
    for (int y = 0; y < ch; ++y) {
      const uint8_t* row = image.ptr<uint8_t>(y * step + step / 2);
      uint8_t* out = coarse.ptr<uint8_t>(y);
      for (int x = 0; x < cw; ++x) out[x] = ClassAt(row + 3 * (x * step + step / 2));
    }
    coarse_visited.assign(static_cast<size_t>(cw) * ch, -1);
    int next_id = 0;
    const int min_samples = std::max(
        kMinCoarseSamples, static_cast<int>(kMinCoarseAreaFraction * std::numbers::pi *
                                            smallest_ball_px * smallest_ball_px / (step * step)));
    blobs->clear();
    for (int y = 0; y < ch; ++y) {
      for (int x = 0; x < cw; ++x) {
        const uint8_t label = coarse.at<uint8_t>(y, x);
        if (label == kNoClass || coarse_visited[y * cw + x] >= 0) continue;
        const int id = next_id++;
        CoarseBlob blob{label, id, 0, x, y, x, y};
        stack.clear();
        stack.push_back(y * cw + x);
        coarse_visited[y * cw + x] = id;
        while (!stack.empty()) {
          const int i = stack.back();
          stack.pop_back();
          const int px = i % cw, py = i / cw;
          ++blob.count;
          blob.min_x = std::min(blob.min_x, px);
          blob.max_x = std::max(blob.max_x, px);
          blob.min_y = std::min(blob.min_y, py);
          blob.max_y = std::max(blob.max_y, py);
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const int nx = px + dx, ny = py + dy;
              if (nx < 0 || ny < 0 || nx >= cw || ny >= ch) continue;
              const int j = ny * cw + nx;
              if (coarse_visited[j] >= 0 || coarse.at<uint8_t>(ny, nx) != label) continue;
              coarse_visited[j] = id;
              stack.push_back(j);
            }
          }
        }
        // Too few samples for the smallest ball (a quarter of its area allows for occlusion).
        if (blob.count >= min_samples) blobs->push_back(blob);
      }
    }
  }

  // The per-channel median of the white-balanced colour over the mask's pixels (mask at
  // `offset` in the image), as LCh relative to white_level. A median per channel ignores the
  // highlight and the shaded rim, which a mean would mix in.
  Lch MedianColour(const cv::Mat& image, const cv::Mat& mask, const cv::Point& offset) {
    for (auto& h : channel_histogram) std::fill(h.begin(), h.end(), 0);
    int n = 0;
    // Locals, so the histogram's stores do not force reloads in the loop.
    int* hb = channel_histogram[0].data();
    int* hg = channel_histogram[1].data();
    int* hr = channel_histogram[2].data();
    const uint8_t* bb = balanced[0].data();
    const uint8_t* bg = balanced[1].data();
    const uint8_t* br = balanced[2].data();
    for (int y = 0; y < mask.rows; ++y) {
      if (offset.y + y < 0 || offset.y + y >= image.rows) continue;  // the empty border
      const uint8_t* m = mask.ptr<uint8_t>(y);
      const uint8_t* row = image.ptr<uint8_t>(offset.y + y);
      for (int x = 0; x < mask.cols; ++x) {
        if (!m[x]) continue;
        const uint8_t* bgr = row + 3 * (offset.x + x);
        ++hb[bb[bgr[0]]];
        ++hg[bg[bgr[1]]];
        ++hr[br[bgr[2]]];
        ++n;
      }
    }
    if (n == 0) return {};
    std::array<double, 3> median{};
    for (int c = 0; c < 3; ++c) {
      int rank = (n - 1) / 2, v = 0;
      while (rank >= channel_histogram[c][v]) rank -= channel_histogram[c][v++];
      median[c] = v;
    }
    const double w = options.white_level;
    return LchFromRgb(median[2] / w, median[1] / w, median[0] / w);
  }

  // Robust circle fit: drops points further than outline_inlier_px inside the circle (cut by an
  // occluder or a split line) or twice that outside, and refits.
  // With `seed`, the first inlier selection is made against it instead of a fit to all points.
  internal::CircleFit RobustCircle(const std::vector<Eigen::Vector2d>& points,
                                   const internal::CircleFit* seed = nullptr) {
    use.assign(points.size(), 1);
    internal::CircleFit fit = seed != nullptr ? *seed : internal::FitCircle(points, use);
    for (int it = 0; it < kCircleFitIterations && fit.ok; ++it) {
      for (size_t i = 0; i < points.size(); ++i) {
        const double d = (points[i] - fit.center).norm() - fit.radius;
        use[i] = d > -options.outline_inlier_px && d < 2.0 * options.outline_inlier_px;
      }
      fit = internal::FitCircle(points, use);
    }
    return fit;
  }

  // The radii a blob's fitted circle may have at its place.
  struct SizeRange {
    double lo_px = 0.0, hi_px = 0.0;  // accepted radius (free size) [px]
    double expected_px = 0.0;         // the fixed radius's image radius; 0: free size
    bool from_board = false;          // the range comes from the board's scale
  };

  struct OutlineFit {
    internal::CircleFit circle;     // through the contour points (boundary pixel centres)
    double radius = 0.0;            // of the silhouette edge [px]
    double outline_fraction = 0.0;  // angular share of the circle with inliers
    double rms = 0.0;               // of the inliers from the circle [px]
    double size_score = 0.0;        // min(ratio, 1 / ratio) against a fixed radius, else 1
    bool accepted = false;          // passes the outline, roundness and size filters
  };

  // Robust circle through contour_points (leaves the inliers in `use`) and the filters on it.
  OutlineFit FitOutline(const internal::CircleFit* seed, const SizeRange& size) {
    OutlineFit f;
    f.circle = RobustCircle(contour_points, seed);
    if (!f.circle.ok) return f;
    // Completeness: angular bins around the centre holding an inlier; roundness: inlier RMS.
    std::array<bool, kOutlineBins> seen{};
    double sum_sq = 0.0;
    int inliers = 0;
    for (size_t i = 0; i < contour_points.size(); ++i) {
      if (!use[i]) continue;
      const Eigen::Vector2d d = contour_points[i] - f.circle.center;
      const double angle = std::atan2(d.y(), d.x()) + std::numbers::pi;
      seen[std::min(kOutlineBins - 1,
                    static_cast<int>(angle / (2.0 * std::numbers::pi) * kOutlineBins))] = true;
      const double e = d.norm() - f.circle.radius;
      sum_sq += e * e;
      ++inliers;
    }
    f.outline_fraction =
        static_cast<double>(std::count(seen.begin(), seen.end(), true)) / kOutlineBins;
    f.rms = std::sqrt(sum_sq / std::max(inliers, 1));
    f.radius = f.circle.radius + kContourInsetPx;
    spdlog::debug(
        "ball candidate at ({:.1f}, {:.1f}){}: r {:.2f} px (accepted {:.2f}-{:.2f}, fixed "
        "{:.2f}), outline {:.2f}, rms {:.2f} px",
        f.circle.center.x(), f.circle.center.y(), seed != nullptr ? " (seeded)" : "", f.radius,
        size.lo_px, size.hi_px, size.expected_px, f.outline_fraction, f.rms);
    if (f.outline_fraction < options.min_outline_fraction || f.rms > options.max_fit_rms_px) {
      return f;
    }
    f.size_score = 1.0;
    if (size.expected_px > 0.0) {
      const double ratio = f.radius / size.expected_px;
      if (ratio < options.min_radius_ratio || ratio > options.max_radius_ratio) return f;
      f.size_score = std::min(ratio, 1.0 / ratio);
    } else if (f.radius < size.lo_px || f.radius > size.hi_px) {
      return f;
    }
    f.accepted = true;
    return f;
  }

  // The centre of the circle of radius `radius` that most of contour_points (one closed outline,
  // in order) lie on: each point votes for the point `radius` inside along its outline normal
  // (a circle Hough transform with known radius), and the best 3x3 cell of votes wins.
  internal::CircleFit KnownRadiusCentre(double radius, int* votes_out = nullptr) {
    internal::CircleFit seed;
    if (votes_out != nullptr) *votes_out = 0;
    const int n = static_cast<int>(contour_points.size());
    if (n < 2 * kNormalSpan + 1 || !(radius > 0.0)) return seed;
    // The shoelace sign tells on which side of the walking direction the inside lies.
    double twice_area = 0.0;
    Eigen::AlignedBox2d box;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = contour_points[i];
      const Eigen::Vector2d& b = contour_points[(i + 1) % n];
      twice_area += a.x() * b.y() - b.x() * a.y();
      box.extend(a);
    }
    const double side = twice_area > 0.0 ? 1.0 : -1.0;
    const Eigen::Vector2d origin = box.min() - Eigen::Vector2d::Constant(radius + 1.0);
    const Eigen::Vector2d extent = box.sizes() + Eigen::Vector2d::Constant(2.0 * radius + 3.0);
    const int cols = static_cast<int>(extent.x()), rows = static_cast<int>(extent.y());
    votes.assign(static_cast<size_t>(cols) * rows, 0);
    voted_cells.clear();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d t =
          contour_points[(i + kNormalSpan) % n] - contour_points[(i - kNormalSpan + n) % n];
      if (t.squaredNorm() == 0.0) continue;
      const Eigen::Vector2d inward = side * Eigen::Vector2d(-t.y(), t.x()).normalized();
      const Eigen::Vector2d c = contour_points[i] + radius * inward - origin;
      const int x = static_cast<int>(std::lround(c.x())), y = static_cast<int>(std::lround(c.y()));
      // Cells on the accumulator's rim are skipped so every 3x3 sum below stays inside it.
      if (x < 1 || y < 1 || x >= cols - 1 || y >= rows - 1) continue;
      ++votes[static_cast<size_t>(y) * cols + x];
      voted_cells.push_back(y * cols + x);
    }
    // The best 3x3 sum lies around a voted cell (votes are few: only those are summed).
    int best = 0, best_cell = 0;
    for (const int cell : voted_cells) {
      int sum = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) sum += votes[cell + dy * cols + dx];
      }
      if (sum > best) {
        best = sum;
        best_cell = cell;
      }
    }
    const cv::Point peak(best_cell % cols, best_cell / cols);
    if (best < kMinCentreVotes) return seed;
    if (votes_out != nullptr) *votes_out = best;
    seed.center = origin + Eigen::Vector2d(peak.x, peak.y);
    seed.radius = radius;
    seed.ok = true;
    return seed;
  }

  // Share of the circle's outline inside the image.
  static double InImageFraction(const cv::Mat& image, const Eigen::Vector2d& center,
                                double radius) {
    int inside = 0;
    for (int k = 0; k < kOutlineBins; ++k) {
      const double a = 2.0 * std::numbers::pi * (k + 0.5) / kOutlineBins;
      const double x = center.x() + radius * std::cos(a), y = center.y() + radius * std::sin(a);
      inside += x >= 0.0 && y >= 0.0 && x <= image.cols - 1.0 && y <= image.rows - 1.0;
    }
    return static_cast<double>(inside) / kOutlineBins;
  }

  // Share of an ellipse fitted to the outline that the outline follows (angular bins around its
  // centre holding a point within outline_inlier_px of it); 0 for an ellipse flatter than
  // kMaxEllipseAxisRatio. Near the image's edge the lens squashes a ball into an ellipse, whose
  // outline a circle follows only in part.
  double EllipseOutlineFraction(const std::vector<cv::Point>& outline, double area_px,
                                double radius_px) {
    if (outline.size() < 5) return 0.0;
    const cv::RotatedRect e = cv::fitEllipseDirect(outline);
    const double a = 0.5 * std::max(e.size.width, e.size.height);
    const double b = 0.5 * std::min(e.size.width, e.size.height);
    if (!(b > 0.0) || a / b > kMaxEllipseAxisRatio) return 0.0;
    // The squashed ball's ellipse is the fitted circle's size: its circle lies between the axes.
    if (radius_px < kEllipseSizeTolerance * b || radius_px > a / kEllipseSizeTolerance) return 0.0;
    // A ball's blob fills its ellipse; an L- or U-shaped blob (a bin's walls) does not.
    const double fill = area_px / (std::numbers::pi * a * b);
    if (fill < kMinEllipseFill || fill > 1.0 / kMinEllipseFill) return 0.0;
    const double angle = e.angle * std::numbers::pi / 180.0;
    const double c = std::cos(angle), s = std::sin(angle);
    // cv::RotatedRect's width lies along its angle.
    const double along = 0.5 * e.size.width, across = 0.5 * e.size.height;
    std::array<bool, kOutlineBins> seen{};
    for (const cv::Point& p : outline) {
      const double dx = p.x - e.center.x, dy = p.y - e.center.y;
      const double u = (c * dx + s * dy) / along, v = (-s * dx + c * dy) / across;
      const double rho = std::hypot(u, v);
      // Radial distance to the ellipse, in pixels along the ray from the centre.
      const double d = std::abs(rho - 1.0) * std::hypot(dx, dy) / std::max(rho, 1e-9);
      if (d > options.outline_inlier_px) continue;
      const double phi = std::atan2(v, u) + std::numbers::pi;
      seen[std::min(kOutlineBins - 1,
                    static_cast<int>(phi / (2.0 * std::numbers::pi) * kOutlineBins))] = true;
    }
    return static_cast<double>(std::count(seen.begin(), seen.end(), true)) / kOutlineBins;
  }

  // Measures a blob (mask at `offset` in the image): circle fit to its outline, filters, then the
  // subpixel outline and the centre. Returns false when it is no ball.
  bool MeasureBlob(const cv::Mat& image, const cv::Mat& mask, const cv::Point& offset,
                   const SizeRange& size, bool split, DetectedBall* ball) {
    contours.clear();
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, offset);
    if (contours.empty()) return false;
    const auto largest =
        std::max_element(contours.begin(), contours.end(),
                         [](const auto& a, const auto& b) { return a.size() < b.size(); });
    const std::vector<cv::Point>& outline = *largest;
    contour_points.clear();
    for (const cv::Point& p : outline) contour_points.emplace_back(p.x, p.y);
    OutlineFit fit = FitOutline(nullptr, size);
    if (!fit.accepted) {
      // A ball merged with a sliver of a hidden neighbour of its colour (too thin for a split
      // core) drags a fit to all outline points off the ball; the blob's inscribed circle is on
      // the ball, so select the inliers against it instead.
      cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
      double inscribed = 0.0;
      cv::Point deepest;
      cv::minMaxLoc(distance, nullptr, &inscribed, nullptr, &deepest);
      internal::CircleFit seed;
      seed.center = Eigen::Vector2d(offset.x + deepest.x, offset.y + deepest.y);
      seed.radius = inscribed - kInscribedToContourPx;
      seed.ok = seed.radius > 0.0;
      if (seed.ok) fit = FitOutline(&seed, size);
    }
    // An outline too short to hold the fewest inliers a ball of radius r needs cannot pass
    // (8-connected contour points lie 1 to sqrt(2) px apart).
    auto long_enough = [&](double r) {
      return static_cast<double>(contour_points.size()) >=
             options.min_outline_fraction * 2.0 * std::numbers::pi * (r - kContourInsetPx) /
                 std::numbers::sqrt2;
    };
    if (!fit.accepted && (size.expected_px > 0.0 || size.from_board)) {
      // The inscribed circle is smaller than the ball when an occluder cuts deep into it (a ball
      // half behind the arm, merged with a neighbour of its colour); for each radius it may have,
      // the centre the outline's visible arc agrees on is found by voting, and the radius with
      // the most votes seeds the fit.
      internal::CircleFit best_seed;
      int best_votes = 0;
      auto vote = [&](double r) {
        if (!long_enough(r)) return;
        int votes = 0;
        const internal::CircleFit seed = KnownRadiusCentre(r - kContourInsetPx, &votes);
        if (seed.ok && votes > best_votes) {
          best_votes = votes;
          best_seed = seed;
        }
      };
      if (size.expected_px > 0.0) {
        vote(size.expected_px);
      } else {
        for (double r = size.lo_px; r <= size.hi_px; r *= kRadiusStepFactor) vote(r);
      }
      if (best_seed.ok) fit = FitOutline(&best_seed, size);
    }
    if (!fit.accepted) return false;
    const double radius = fit.radius;
    const double outline_fraction = fit.outline_fraction;
    const double rms = fit.rms;
    const double size_score = fit.size_score;
    // Subpixel outline, and a robust circle through it to find rays cut by occluders.
    Eigen::Vector2d rough_center = fit.circle.center;
    double rough_radius = radius;
    internal::CircleFit fine;
    for (int pass = 0; pass < kRefinementPasses; ++pass) {
      internal::RefineOutline(image, rough_center, rough_radius, refinement, &refined);
      refined_points.clear();
      for (const internal::OutlinePoint& p : refined) refined_points.push_back(p.pixel);
      fine = RobustCircle(refined_points);
      if (!fine.ok) break;
      rough_center = fine.center;
      rough_radius = fine.radius;
    }
    Eigen::Vector2d center = fit.circle.center;
    double fitted_radius = radius;
    ball->edge_fraction = 0.0;
    if (fine.ok) {
      ball->edge_fraction =
          static_cast<double>(std::count(use.begin(), use.end(), 1)) / refinement.rays;
    }
    if (fine.ok && (fine.center - fit.circle.center).norm() < options.outline_inlier_px) {
      const int good = static_cast<int>(std::count(use.begin(), use.end(), 1));
      center = fine.center;
      fitted_radius = fine.radius;
      if (!split && good == refinement.rays && outline_fraction >= kCompleteOutline) {
        // The whole silhouette: its area centroid (what a sphere's image centre means here).
        center = internal::PolygonCentroid(refined);
      } else if (good >= kMinEllipseOutline * refinement.rays) {
        ellipse_points.clear();
        for (size_t i = 0; i < refined_points.size(); ++i) {
          if (use[i]) {
            ellipse_points.emplace_back(static_cast<float>(refined_points[i].x()),
                                        static_cast<float>(refined_points[i].y()));
          }
        }
        const cv::RotatedRect e = cv::fitEllipseDirect(ellipse_points);
        const Eigen::Vector2d ec(e.center.x, e.center.y);
        // An ellipse wandering off the circle is a bad fit on a short arc; keep the circle then.
        if ((ec - fine.center).norm() < options.outline_inlier_px) center = ec;
      }
    }
    ball->center_px = center;
    ball->radius_px = fitted_radius;
    ball->outline_fraction = outline_fraction;
    ball->confidence =
        outline_fraction * std::max(0.0, 1.0 - rms / options.max_fit_rms_px) * size_score;
    ball->outline = outline;
    return true;
  }

  void Detect(const cv::Mat& image, const BoardRegion* region, BallDetectionResult* result) {
    Stopwatch watch;
    BallDetectionSummary& summary = result->summary;
    summary.white_samples = WhiteBalance(image, region, &summary.white_source);
    summary.white_gains_bgr = gains;
    std::vector<CoarseBlob> blobs;
    CoarsePass(image, SmallestBallPx(image, region), &blobs);
    summary.coarse_blobs = static_cast<int>(blobs.size());
    const int step = options.coarse_step_px;
    const cv::Rect image_rect(0, 0, image.cols, image.rows);
    for (const CoarseBlob& cb : blobs) {
      const int k = cb.label == kUnknownLabel ? kUnknownColor : cb.label - 1;
      spdlog::debug("coarse blob {}: {} samples, cells x {}..{}, y {}..{}", classes.Name(k),
                    cb.count, cb.min_x, cb.max_x, cb.min_y, cb.max_y);
      const cv::Rect rect =
          cv::Rect(cb.min_x * step - step, cb.min_y * step - step, (cb.max_x - cb.min_x + 3) * step,
                   (cb.max_y - cb.min_y + 3) * step) &
          image_rect;
      crop_mask.create(rect.height, rect.width, CV_8U);
      // A ball of no class has no shade to segment it by: its blob is every coloured pixel (its
      // shaded side or highlight may fall within another class's hue range).
      const bool any_colour = cb.label == kUnknownLabel;
      for (int y = 0; y < rect.height; ++y) {
        const uint8_t* row = image.ptr<uint8_t>(rect.y + y) + 3 * rect.x;
        uint8_t* out = crop_mask.ptr<uint8_t>(y);
        for (int x = 0; x < rect.width; ++x) {
          const uint8_t label = ClassAt(row + 3 * x);
          out[x] = label == cb.label || (any_colour && label != kNoClass) ? kMaskOn : 0;
        }
      }
      const int n = cv::connectedComponentsWithStats(crop_mask, crop_labels, crop_stats,
                                                     crop_centroids, 8, CV_32S);
      // Every full-resolution component under the coarse blob's samples (a dark contact line
      // can separate balls that the coarse pass saw as one blob).
      component_labels.clear();
      for (int cy = cb.min_y; cy <= cb.max_y; ++cy) {
        for (int cx = cb.min_x; cx <= cb.max_x; ++cx) {
          if (coarse_visited[cy * coarse.cols + cx] != cb.id) continue;
          const int label =
              crop_labels.at<int>(cy * step + step / 2 - rect.y, cx * step + step / 2 - rect.x);
          if (label > 0 && label < n &&
              std::find(component_labels.begin(), component_labels.end(), label) ==
                  component_labels.end()) {
            component_labels.push_back(label);
          }
        }
      }
      if (component_labels.empty()) ++summary.rejected_blobs;
      for (const int seed_label : component_labels) {
        const cv::Rect box(crop_stats.at<int>(seed_label, cv::CC_STAT_LEFT),
                           crop_stats.at<int>(seed_label, cv::CC_STAT_TOP),
                           crop_stats.at<int>(seed_label, cv::CC_STAT_WIDTH),
                           crop_stats.at<int>(seed_label, cv::CC_STAT_HEIGHT));
        // The blob alone with a one-pixel background border, holes (highlights) filled.
        blob = cv::Mat::zeros(box.height + 2, box.width + 2, CV_8U);
        for (int y = 0; y < box.height; ++y) {
          const int* lab = crop_labels.ptr<int>(box.y + y) + box.x;
          uint8_t* out = blob.ptr<uint8_t>(y + 1) + 1;
          for (int x = 0; x < box.width; ++x) out[x] = lab[x] == seed_label ? kMaskOn : 0;
        }
        filled = blob.clone();
        constexpr uint8_t kOutside = 128;
        cv::floodFill(filled, cv::Point(0, 0), cv::Scalar(kOutside));
        cv::compare(filled, cv::Scalar(kOutside), filled, cv::CMP_NE);
        const cv::Point offset(rect.x + box.x - 1, rect.y + box.y - 1);
        const cv::Moments m = cv::moments(filled, true);
        if (m.m00 <= 0.0) continue;
        const Eigen::Vector2d rough(offset.x + m.m10 / m.m00, offset.y + m.m01 / m.m00);
        const std::optional<double> fixed_mm = FixedRadius(k);
        const SizeRange size = SizeAt(rough, fixed_mm, region, image);
        const double expected = size.expected_px;
        // Reference radius for splitting: the fixed radius's, else the blob's own inscribed
        // radius.
        double reference = expected;
        bool have_distance = false;
        if (reference <= 0.0) {
          cv::distanceTransform(filled, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
          cv::minMaxLoc(distance, nullptr, &reference);
          have_distance = true;
        }
        const double ball_area = std::numbers::pi * reference * reference;
        std::vector<cv::Mat> parts;
        bool split = false;
        if (m.m00 > options.split_area_ratio * ball_area) {
          if (!have_distance) {
            cv::distanceTransform(filled, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
          }
          // Overlapping silhouettes (one ball partly in front of another) leave a neck as wide as
          // the cores; a second, higher threshold separates those.
          std::vector<Eigen::Vector3d> core_discs;  // x, y, radius
          for (const double fraction :
               {options.split_core_fraction,
                options.split_core_fraction +
                    kOverlapCoreStep * (1.0 - options.split_core_fraction)}) {
            cv::compare(distance, fraction * reference, cores, cv::CMP_GE);
            const int num_cores = cv::connectedComponentsWithStats(cores, core_labels, core_stats,
                                                                   core_centroids, 8, CV_32S);
            // A ball's core is the disc of pixels deeper than the threshold: (1 - fraction) of
            // its radius.
            const double core_radius = (1.0 - fraction) * reference;
            const double min_core_area =
                kMinCoreAreaFraction * std::numbers::pi * core_radius * core_radius;
            core_discs.clear();
            for (int c = 1; c < num_cores; ++c) {
              const double area = core_stats.at<int>(c, cv::CC_STAT_AREA);
              if (area < min_core_area) continue;
              core_discs.emplace_back(core_centroids.at<double>(c, 0),
                                      core_centroids.at<double>(c, 1),
                                      std::sqrt(area / std::numbers::pi));
            }
            if (core_discs.size() >= 2) break;
          }
          if (core_discs.size() >= 2) {
            split = true;
            ++summary.split_blobs;
            // Each pixel goes to the core whose edge is nearest (a power diagram of the cores).
            std::vector<cv::Mat> masks(core_discs.size());
            for (cv::Mat& pm : masks) pm = cv::Mat::zeros(filled.size(), CV_8U);
            for (int y = 0; y < filled.rows; ++y) {
              const uint8_t* f = filled.ptr<uint8_t>(y);
              for (int x = 0; x < filled.cols; ++x) {
                if (!f[x]) continue;
                size_t best = 0;
                double best_d = std::numeric_limits<double>::infinity();
                for (size_t c = 0; c < core_discs.size(); ++c) {
                  const double d =
                      std::hypot(x - core_discs[c].x(), y - core_discs[c].y()) - core_discs[c].z();
                  if (d < best_d) {
                    best_d = d;
                    best = c;
                  }
                }
                masks[best].at<uint8_t>(y, x) = kMaskOn;
              }
            }
            parts = std::move(masks);
          }
        }
        if (!split) parts.push_back(filled);
        // An oversized blob without two split cores (a ball mostly hidden behind the arm, merged
        // with a neighbour of its colour) yields one ball; the rest of the blob beyond that ball
        // is then tried once as a part of its own.
        const bool oversized = !split && m.m00 > options.split_area_ratio * ball_area;
        for (size_t part_index = 0; part_index < parts.size(); ++part_index) {
          const cv::Mat p = parts[part_index];
          const bool remainder = part_index > 0 && !split;
          DetectedBall ball;
          ball.color = k;
          ball.split = split || remainder;
          // An unsplit part is the filled blob, whose moments are known (m00 counts its pixels).
          const cv::Moments pm = ball.split ? cv::moments(p, true) : m;
          if (pm.m00 <= 0.0) continue;
          ball.area_px = pm.m00;
          const Eigen::Vector2d part_rough(offset.x + pm.m10 / pm.m00, offset.y + pm.m01 / pm.m00);
          const SizeRange part_size =
              ball.split ? SizeAt(part_rough, fixed_mm, region, image) : size;
          ball.expected_radius_px = part_size.expected_px;
          if (!MeasureBlob(image, p, offset, part_size, ball.split, &ball)) {
            ++summary.rejected_blobs;
            continue;
          }
          ball.lch = MedianColour(image, p, offset);
          ball.chroma = ball.lch.chroma;
          const ColorMatch match = classes.Match(ball.lch);
          ball.color = match.color;
          ball.shade = match.color == kUnknownColor ? -1 : match.shade;
          ball.color_distance = match.distance;
          if (match.color == kUnknownColor &&
              (ball.lch.chroma < classes.thresholds().unknown_min_chroma ||
               ball.lch.lightness < classes.thresholds().unknown_min_lightness ||
               ball.outline_fraction < options.unknown_min_outline_fraction ||
               ball.edge_fraction < options.unknown_min_edge_fraction)) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}): LCh ({:.1f}, {:.1f}, {:.1f}) is no class "
                "(nearest at {:.2f} sigmas), and too grey, dark or partial (outline {:.2f}) for "
                "an unknown ball",
                ball.center_px.x(), ball.center_px.y(), ball.lch.lightness, ball.lch.chroma,
                ball.lch.hue_deg, match.distance, ball.outline_fraction);
            ++summary.rejected_blobs;
            continue;
          }
          spdlog::debug(
              "ball at ({:.1f}, {:.1f}) r {:.2f} px: LCh ({:.1f}, {:.1f}, {:.1f}) -> {} "
              "({:.2f} sigmas)",
              ball.center_px.x(), ball.center_px.y(), ball.radius_px, ball.lch.lightness,
              ball.lch.chroma, ball.lch.hue_deg, classes.Name(ball.color), match.distance);
          if (fixed_mm) {
            ball.radius_mm = *fixed_mm;
            ball.radius_fixed = true;
          } else if (region != nullptr) {
            ball.radius_mm = region->RadiusMm(ball.center_px, ball.radius_px).value_or(0.0);
          }
          if (region != nullptr) {
            const double r_mm = ball.radius_mm > 0.0 ? ball.radius_mm : kNominalRadiusMm;
            ball.region = region->IsOnBoard(ball.center_px, r_mm, options.board_margin_mm)
                              ? BallRegion::kOnBoard
                              : BallRegion::kOffBoard;
          }
          // A partial outline with a colour far from its shade is too little evidence (the
          // corner of a coloured bin or part in shadow beside the board).
          if (ball.color != kUnknownColor &&
              ball.outline_fraction < options.partial_outline_fraction &&
              ball.color_distance > options.partial_max_color_distance) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}): partial outline {:.2f} and colour {:.2f} "
                "sigmas from its shade",
                ball.center_px.x(), ball.center_px.y(), ball.outline_fraction, ball.color_distance);
            ++summary.rejected_blobs;
            continue;
          }
          // A partial arc of a larger ball, cut by the arm, a bin's wall or the image's edge,
          // fits a smaller circle: partial outlines need a radius well inside the range.
          if (!fixed_mm && ball.radius_mm > 0.0 &&
              ball.outline_fraction < options.partial_outline_fraction &&
              ball.radius_mm < options.partial_min_radius_mm) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}): partial outline {:.2f} of a {:.1f} mm "
                "circle",
                ball.center_px.x(), ball.center_px.y(), ball.outline_fraction, ball.radius_mm);
            ++summary.rejected_blobs;
            continue;
          }
          // Off the board (clutter, shadow) a colour must match its shade closely.
          if (ball.region == BallRegion::kOffBoard && ball.color != kUnknownColor &&
              ball.color_distance > options.off_board_max_color_distance) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}) off the board: colour {:.2f} sigmas from "
                "its shade",
                ball.center_px.x(), ball.center_px.y(), ball.color_distance);
            ++summary.rejected_blobs;
            continue;
          }
          // The image's edge hides part of a ball there: judge the outline seen against the
          // part of the circle inside the image.
          const double in_image = InImageFraction(image, ball.center_px, ball.radius_px);
          const double seen = std::max(ball.outline_fraction, ball.edge_fraction) /
                              std::max(in_image, options.min_outline_fraction);
          // ... and there, where a cut-off arc of anything round-cornered looks like a ball's,
          // the colour must match its shade closely.
          if (ball.region != BallRegion::kOnBoard && in_image < kWholeInImage &&
              ball.color != kUnknownColor &&
              (ball.color_distance > options.border_max_color_distance ||
               ball.edge_fraction < kBorderMinEdgeFraction * in_image)) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}) at the image's edge off the board: "
                "colour {:.2f} sigmas from its shade, edges {:.2f}",
                ball.center_px.x(), ball.center_px.y(), ball.color_distance, ball.edge_fraction);
            ++summary.rejected_blobs;
            continue;
          }
          if (ball.region != BallRegion::kOnBoard &&
              seen < options.off_board_min_outline_fraction &&
              EllipseOutlineFraction(ball.outline, ball.area_px, ball.radius_px) <
                  options.off_board_min_outline_fraction) {
            spdlog::debug(
                "candidate at ({:.1f}, {:.1f}) off the board: outline {:.2f} and edges {:.2f} "
                "below {:.2f}",
                ball.center_px.x(), ball.center_px.y(), ball.outline_fraction, ball.edge_fraction,
                options.off_board_min_outline_fraction);
            ++summary.rejected_blobs;
            continue;
          }
          if (oversized && part_index == 0) {
            cv::Mat rest = p.clone();
            const cv::Point c(static_cast<int>(std::lround(ball.center_px.x())) - offset.x,
                              static_cast<int>(std::lround(ball.center_px.y())) - offset.y);
            cv::circle(rest, c, static_cast<int>(std::ceil(ball.radius_px + kRemainderClearPx)),
                       cv::Scalar(0), cv::FILLED);
            if (cv::countNonZero(rest) >= kMinRemainderFraction * ball_area) {
              parts.push_back(rest);
            }
          }
          result->balls.push_back(std::move(ball));
        }
      }
    }
    RemoveDuplicates(&result->balls);
    std::sort(result->balls.begin(), result->balls.end(),
              [](const DetectedBall& a, const DetectedBall& b) {
                if (a.color != b.color) return a.color < b.color;
                if (a.center_px.y() != b.center_px.y()) return a.center_px.y() < b.center_px.y();
                return a.center_px.x() < b.center_px.x();
              });
    summary.time_s = watch.ElapsedSeconds();
  }

  // The fixed radius of a blob of pixel class k (the class's own, else the options'), or nullopt.
  std::optional<double> FixedRadius(int k) const {
    if (k >= 0 && classes[k].radius_mm) return classes[k].radius_mm;
    return options.fixed_radius_mm;
  }

  // The accepted radii of a blob around `pixel`.
  SizeRange SizeAt(const Eigen::Vector2d& pixel, const std::optional<double>& fixed_mm,
                   const BoardRegion* region, const cv::Mat& image) const {
    SizeRange size;
    if (region != nullptr) {
      if (fixed_mm) {
        if (const std::optional<double> e = region->ExpectedRadiusPx(pixel, *fixed_mm)) {
          size.expected_px = *e;
          return size;
        }
      } else {
        const std::optional<double> lo = region->ExpectedRadiusPx(pixel, options.min_radius_mm);
        const std::optional<double> hi = region->ExpectedRadiusPx(pixel, options.max_radius_mm);
        if (lo && hi && *lo > 0.0 && *hi > *lo) {
          size.lo_px = std::max(*lo, options.min_radius_px);
          size.hi_px = std::min(*hi, options.max_radius_px);
          size.from_board = size.hi_px > size.lo_px;
          if (size.from_board) return size;
        }
      }
    }
    const double diagonal = std::hypot(image.cols, image.rows);
    size.lo_px = std::max(options.min_radius_px, options.min_radius_fraction * diagonal);
    size.hi_px = std::min(options.max_radius_px, options.max_radius_fraction * diagonal);
    return size;
  }

  // Coarse blobs that meet only at full resolution yield the same ball twice; keep the more
  // confident one.
  static void RemoveDuplicates(std::vector<DetectedBall>* balls) {
    std::vector<char> drop(balls->size(), 0);
    for (size_t i = 0; i < balls->size(); ++i) {
      for (size_t j = i + 1; j < balls->size(); ++j) {
        const DetectedBall& a = (*balls)[i];
        const DetectedBall& b = (*balls)[j];
        if (drop[i] || drop[j]) continue;
        if ((a.center_px - b.center_px).norm() <
            kDuplicateFraction * std::min(a.radius_px, b.radius_px)) {
          drop[a.confidence >= b.confidence ? j : i] = 1;
        }
      }
    }
    size_t out = 0;
    for (size_t i = 0; i < balls->size(); ++i) {
      if (!drop[i]) (*balls)[out++] = std::move((*balls)[i]);
    }
    balls->resize(out);
  }
};

BallDetector::BallDetector(ColorClasses classes, const BallDetectorOptions& options)
    : impl_(std::make_unique<Impl>(std::move(classes), options)) {}
BallDetector::~BallDetector() = default;
BallDetector::BallDetector(BallDetector&&) noexcept = default;
BallDetector& BallDetector::operator=(BallDetector&&) noexcept = default;

const ColorClasses& BallDetector::classes() const { return impl_->classes; }
const BallDetectorOptions& BallDetector::options() const { return impl_->options; }

namespace {
void CheckImage(const cv::Mat& image) {
  if (image.empty()) throw Error("ball detection: the image is empty");
  if (image.depth() != CV_8U) {
    throw Error(fmt::format("ball detection: the image must have 8 bits per channel, got depth {}",
                            image.depth()));
  }
  if (image.channels() != 3) {
    throw Error(fmt::format(
        "ball detection: the image has {} channel{}; colour classification needs a BGR image",
        image.channels(), image.channels() == 1 ? " (grayscale)" : "s"));
  }
}
}  // namespace

BallDetectionResult BallDetector::Detect(const cv::Mat& image_bgr, const BoardRegion* region) {
  CheckImage(image_bgr);
  BallDetectionResult result;
  impl_->Detect(image_bgr, region, &result);
  return result;
}

BallDetectionSummary BallDetector::BalanceWhite(const cv::Mat& image_bgr,
                                                const BoardRegion* region) {
  CheckImage(image_bgr);
  BallDetectionSummary summary;
  summary.white_samples = impl_->WhiteBalance(image_bgr, region, &summary.white_source);
  summary.white_gains_bgr = impl_->gains;
  return summary;
}

cv::Mat BallDetector::ClassifyPixels(const cv::Mat& image_bgr) const {
  CheckImage(image_bgr);
  cv::Mat labels(image_bgr.size(), CV_8U);
  for (int y = 0; y < image_bgr.rows; ++y) {
    const uint8_t* row = image_bgr.ptr<uint8_t>(y);
    uint8_t* out = labels.ptr<uint8_t>(y);
    for (int x = 0; x < image_bgr.cols; ++x) out[x] = impl_->ClassAt(row + 3 * x);
  }
  return labels;
}

cv::Mat DrawBallOverlay(const cv::Mat& image_bgr, const BallDetectionResult& result,
                        const ColorClasses& classes) {
  // Marker and label sizes [px], label font scale.
  constexpr int kCrossPx = 5;
  constexpr double kFontScale = 0.45;
  const cv::Scalar kOffBoardColour(160, 160, 160);
  cv::Mat canvas = image_bgr.clone();
  for (const DetectedBall& b : result.balls) {
    const std::array<uint8_t, 3> rgb = classes.DisplayRgb(b.color);
    const cv::Scalar colour(rgb[2], rgb[1], rgb[0]);
    std::vector<std::vector<cv::Point>> outline{b.outline};
    // A dark under-stroke keeps the outline visible on a ball of its own display colour.
    cv::polylines(canvas, outline, true, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::polylines(canvas, outline, true, colour, 1, cv::LINE_AA);
    const cv::Point p(static_cast<int>(std::lround(b.center_px.x())),
                      static_cast<int>(std::lround(b.center_px.y())));
    cv::drawMarker(canvas, p, cv::Scalar(255, 255, 255), cv::MARKER_CROSS, 2 * kCrossPx, 1,
                   cv::LINE_AA);
    const std::string label = fmt::format("{} {:.2f}{}", classes.Name(b.color), b.confidence,
                                          b.region == BallRegion::kOffBoard ? " off" : "");
    const cv::Point at(p.x + static_cast<int>(b.radius_px) + 2, p.y);
    cv::putText(canvas, label, at, cv::FONT_HERSHEY_SIMPLEX, kFontScale, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(canvas, label, at, cv::FONT_HERSHEY_SIMPLEX, kFontScale,
                b.region == BallRegion::kOffBoard ? kOffBoardColour : colour, 1, cv::LINE_AA);
  }
  return canvas;
}

}  // namespace pickplace::vision
