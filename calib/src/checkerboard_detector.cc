#include "pickplace/calib/checkerboard_detector.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "internal/grid_growing.h"
#include "internal/grid_labelling.h"
#include "internal/homography.h"
#include "internal/option_checks.h"
#include "internal/saddle_candidates.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::calib {
namespace {

struct FinderName {
  CornerFinderMethod method;
  const char* name;
};
constexpr FinderName kFinderNames[] = {
    {CornerFinderMethod::kSaddleGrid, "saddle-grid"},
    {CornerFinderMethod::kOpenCvSB, "opencv-sb"},
};

// kAuto decides the response on this many corners spread over the grid.
constexpr int kResponseProbeCorners = 8;

// Local homographies for the refinement seeds use neighbours within this grid distance, or the
// next one if those are degenerate (corners at the end of a thin arm of the grid).
constexpr int kSeedNeighbourhood = 2;
constexpr int kSeedNeighbourhoodFallback = 3;

// 8-bit sRGB code -> linear intensity on the same 0-255 scale (IEC 61966-2-1).
const std::array<float, 256>& SrgbToLinearTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double v = i / 255.0;
      const double lin = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
      t[i] = static_cast<float>(255.0 * lin);
    }
    return t;
  }();
  return table;
}

struct Workspace {
  cv::Mat gray8;
  cv::Mat gray;
  cv::Mat linear;
  cv::Mat smoothed;
  internal::SaddleWorkspace saddle;
};

void ToGray8(const cv::Mat& image, cv::Mat* gray) {
  if (image.empty()) throw Error("checkerboard detector: empty image");
  if (image.depth() != CV_8U) {
    throw Error(
        fmt::format("checkerboard detector: expected an 8-bit image, got depth {}", image.depth()));
  }
  switch (image.channels()) {
    case 1:
      image.copyTo(*gray);
      break;
    case 3:
      cv::cvtColor(image, *gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(image, *gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw Error(fmt::format("checkerboard detector: unsupported number of channels {}",
                              image.channels()));
  }
}

CornerDetection Fail(CornerDetection d, DetectionStatus status, std::string reason) {
  d.status = status;
  d.reason = std::move(reason);
  d.corners.clear();
  return d;
}

std::optional<Eigen::Matrix3d> LocalHomography(const internal::CornerGrid& grid, int i, int j) {
  for (int r : {kSeedNeighbourhood, kSeedNeighbourhoodFallback}) {
    if (auto H = grid.FitHomography(grid.Neighbourhood(i, j, r, true))) return H;
  }
  return std::nullopt;
}

}  // namespace

std::string_view CornerFinderMethodName(CornerFinderMethod method) {
  for (const FinderName& f : kFinderNames) {
    if (f.method == method) return f.name;
  }
  return "unknown";
}

CornerFinderMethod ParseCornerFinderMethod(std::string_view name) {
  std::string valid;
  for (const FinderName& f : kFinderNames) {
    if (name == f.name) return f.method;
    valid += valid.empty() ? f.name : fmt::format(", {}", f.name);
  }
  throw Error(fmt::format("unknown corner finder '{}': expected one of {}", name, valid));
}

std::string_view ImageResponseName(ImageResponse response) {
  switch (response) {
    case ImageResponse::kAuto:
      return "auto";
    case ImageResponse::kSrgb:
      return "srgb";
    case ImageResponse::kLinear:
      return "linear";
  }
  return "unknown";
}

ImageResponse ParseImageResponse(std::string_view name) {
  for (ImageResponse r : {ImageResponse::kAuto, ImageResponse::kSrgb, ImageResponse::kLinear}) {
    if (name == ImageResponseName(r)) return r;
  }
  throw Error(fmt::format("unknown image response '{}': expected one of auto, srgb, linear", name));
}

std::string_view DetectionStatusName(DetectionStatus status) {
  switch (status) {
    case DetectionStatus::kOk:
      return "ok";
    case DetectionStatus::kNoCandidates:
      return "no_candidates";
    case DetectionStatus::kNoGrid:
      return "no_grid";
    case DetectionStatus::kTooFewCorners:
      return "too_few_corners";
    case DetectionStatus::kAmbiguous:
      return "ambiguous";
    case DetectionStatus::kDoesNotFitBoard:
      return "does_not_fit_board";
  }
  return "unknown";
}

bool CheckerboardDetectorOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  std::string sub;
  return check.Require(blur_sigma_px > 0.3 && blur_sigma_px < 10.0, "blur_sigma_px", blur_sigma_px,
                       "in (0.3, 10)") &&
         check.Require(min_contrast > 0.0 && min_contrast < 255.0, "min_contrast", min_contrast,
                       "in (0, 255)") &&
         check.Require(ring_radius_px >= 2.0 && ring_radius_px <= 20.0, "ring_radius_px",
                       ring_radius_px, "in [2, 20]") &&
         check.Require(max_ring_asymmetry_deg > 0.0 && max_ring_asymmetry_deg < 90.0,
                       "max_ring_asymmetry_deg", max_ring_asymmetry_deg, "in (0, 90)") &&
         check.Require(min_edge_angle_deg >= 0.0 && min_edge_angle_deg < 90.0, "min_edge_angle_deg",
                       min_edge_angle_deg, "in [0, 90)") &&
         check.Require(search_fraction > 0.0 && search_fraction < 0.5, "search_fraction",
                       search_fraction, "in (0, 0.5)") &&
         check.Require(direction_tolerance_deg > 0.0 && direction_tolerance_deg < 45.0,
                       "direction_tolerance_deg", direction_tolerance_deg, "in (0, 45)") &&
         check.Require(max_gap >= 0 && max_gap <= 4, "max_gap", max_gap, "in [0, 4]") &&
         check.Positive("max_consistency_error", max_consistency_error) &&
         check.AtLeast("min_corners", min_corners, 4) &&
         check.Require(ambiguous_grid_fraction > 0.0 && ambiguous_grid_fraction <= 1.0,
                       "ambiguous_grid_fraction", ambiguous_grid_fraction, "in (0, 1]") &&
         check.AtLeast("max_seeds", max_seeds, 1) &&
         (refinement.IsValid(&sub) || check.Fail("refinement: " + sub));
}

CheckerboardDetector::CheckerboardDetector(const cell::Board& board,
                                           const CheckerboardDetectorOptions& options)
    : board_(board), options_(options) {
  board_.Validate("checkerboard detector");
  std::string why;
  if (!options_.IsValid(&why)) throw Error("checkerboard detector options: " + why);
}

CornerDetection CheckerboardDetector::Detect(const cv::Mat& image) const {
  const Stopwatch watch;
  CornerDetection d;
  // Per-thread buffers, reused while the image size stays the same.
  thread_local Workspace ws;
  ToGray8(image, &ws.gray8);
  ws.gray8.convertTo(ws.gray, CV_32F);
  cv::GaussianBlur(ws.gray, ws.smoothed, cv::Size(0, 0), options_.blur_sigma_px);
  const cv::Mat& gray8 = ws.gray8;
  const cv::Mat& smoothed = ws.smoothed;
  bool have_linear = false;
  auto linearized = [&]() -> const cv::Mat& {
    if (have_linear) return ws.linear;
    have_linear = true;
    const std::array<float, 256>& lut = SrgbToLinearTable();
    ws.linear.create(gray8.size(), CV_32F);
    for (int y = 0; y < gray8.rows; ++y) {
      const uchar* in = gray8.ptr<uchar>(y);
      float* out = ws.linear.ptr<float>(y);
      for (int x = 0; x < gray8.cols; ++x) out[x] = lut[in[x]];
    }
    return ws.linear;
  };
  auto finish = [&](CornerDetection r) {
    r.detect_time_s = watch.ElapsedSeconds();
    return r;
  };

  internal::GrownGrid grid;
  if (options_.finder == CornerFinderMethod::kSaddleGrid) {
    const std::vector<internal::SaddleCandidate> candidates =
        internal::FindSaddleCandidates(smoothed, options_, &ws.saddle);
    d.num_candidates = static_cast<int>(candidates.size());
    if (candidates.empty()) {
      return finish(Fail(d, DetectionStatus::kNoCandidates, "no x-junctions found"));
    }
    std::vector<internal::GrownGrid> grids =
        internal::GrowGrids(candidates, smoothed, board_, options_);
    if (grids.empty()) {
      return finish(
          Fail(d, DetectionStatus::kNoGrid,
               fmt::format("{} x-junctions but no grid of 2x2 squares", candidates.size())));
    }
    if (grids.size() > 1 && grids[1].grid.size() >= options_.min_corners &&
        grids[1].grid.size() >= options_.ambiguous_grid_fraction * grids[0].grid.size()) {
      // Two large grids where the larger one spans the board: the printed board is bigger
      // than the one given.
      Eigen::Vector2i mn, mx;
      grids[0].grid.BoundingBox(&mn, &mx);
      const int w = mx.x() - mn.x() + 1, h = mx.y() - mn.y() + 1;
      const int board_long = std::max(board_.InnerCols(), board_.InnerRows());
      const int board_short = std::min(board_.InnerCols(), board_.InnerRows());
      if (std::max(w, h) == board_long || std::min(w, h) == board_short) {
        return finish(
            Fail(d, DetectionStatus::kDoesNotFitBoard,
                 fmt::format("the checkerboard seen is larger than the board {}: grids of "
                             "{} and {} corners, the first as large as the board (is "
                             "the board size right?)",
                             board_.ToString(), grids[0].grid.size(), grids[1].grid.size())));
      }
      return finish(Fail(d, DetectionStatus::kAmbiguous,
                         fmt::format("two separate grids of {} and {} corners",
                                     grids[0].grid.size(), grids[1].grid.size())));
    }
    grid = std::move(grids[0]);
  } else {
    const cv::Size pattern(board_.InnerCols(), board_.InnerRows());
    std::vector<cv::Point2f> found;
    if (!cv::findChessboardCornersSB(gray8, pattern, found,
                                     cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
      return finish(Fail(d, DetectionStatus::kNoGrid,
                         fmt::format("findChessboardCornersSB found no {}x{} grid", pattern.width,
                                     pattern.height)));
    }
    std::vector<Eigen::Vector2d> pixels;
    for (const cv::Point2f& p : found) pixels.emplace_back(p.x, p.y);
    auto g = internal::GridFromOrderedCorners(pixels, pattern.width, pattern.height, smoothed);
    if (!g) return finish(Fail(d, DetectionStatus::kNoGrid, "square colours undecided"));
    grid = std::move(*g);
  }

  Eigen::Vector2i mn, mx;
  grid.grid.BoundingBox(&mn, &mx);
  const internal::GridLabelling labels = internal::LabelGrid(grid, smoothed, board_);
  if (!labels.fits_board_size) {
    return finish(Fail(d, DetectionStatus::kDoesNotFitBoard,
                       fmt::format("a grid of {}x{} corners is larger than the board's {}x{} inner "
                                   "corners (is the board size right?)",
                                   mx.x() - mn.x() + 1, mx.y() - mn.y() + 1, board_.InnerCols(),
                                   board_.InnerRows())));
  }
  if (labels.placements.empty()) {
    return finish(Fail(d, DetectionStatus::kDoesNotFitBoard,
                       fmt::format("no placement of the {}x{}-corner grid on the board matches its "
                                   "square colours and borders (is the board size right?)",
                                   mx.x() - mn.x() + 1, mx.y() - mn.y() + 1)));
  }
  if (grid.grid.size() < options_.min_corners) {
    return finish(Fail(d, DetectionStatus::kTooFewCorners,
                       fmt::format("largest grid has {} corners, fewer than {}", grid.grid.size(),
                                   options_.min_corners)));
  }
  const internal::GridPlacement& placement = labels.placements.front();
  d.labels_absolute = labels.placements.size() == 1;
  d.num_placements = static_cast<int>(labels.placements.size());
  const Eigen::Vector2i a = placement.Apply(mn), b = placement.Apply(mx);
  d.grid_cols = std::abs(b.x() - a.x()) + 1;
  d.grid_rows = std::abs(b.y() - a.y()) + 1;

  // Refinement seeds from the grid: local homography, edge directions, square size.
  std::vector<std::pair<Eigen::Vector2i, CornerSeed>> seeds;
  for (const Eigen::Vector2i& q : grid.grid.Positions()) {
    const std::optional<Eigen::Matrix3d> H = LocalHomography(grid.grid, q.x(), q.y());
    if (!H) {
      ++d.num_refinement_rejected;
      continue;
    }
    const Eigen::Vector2d qd = q.cast<double>();
    const Eigen::Matrix2d J = internal::HomographyJacobian(*H, qd);
    CornerSeed seed;
    seed.pixel = grid.grid.Pixel(q.x(), q.y());
    seed.edge_a = J.col(0).normalized();
    seed.edge_b = J.col(1).normalized();
    seed.square_px = std::min(J.col(0).norm(), J.col(1).norm());
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift.block<2, 1>(0, 2) = qd;
    seed.pattern_to_image = *H * shift;
    seeds.emplace_back(q, seed);
  }
  // The response: as configured, or whichever the saddle model fits better on a few corners.
  d.response_used = options_.response;
  if (options_.response == ImageResponse::kAuto) {
    CornerRefinementOptions probe = options_.refinement;
    probe.method = CornerRefinementMethod::kSaddleModel;
    const cv::Mat& linear = linearized();
    std::vector<double> fit_stored, fit_linear;
    const size_t step = std::max<size_t>(1, seeds.size() / kResponseProbeCorners);
    for (size_t k = 0; k < seeds.size(); k += step) {
      const RefinedCorner a = RefineCorner(ws.gray, seeds[k].second, probe);
      const RefinedCorner b = RefineCorner(linear, seeds[k].second, probe);
      if (!a.ok() || !b.ok()) continue;
      fit_stored.push_back(a.residual_rms / a.contrast);
      fit_linear.push_back(b.residual_rms / b.contrast);
    }
    double stored = 0.0, lin = 0.0;
    for (size_t k = 0; k < fit_stored.size(); ++k) {
      stored += fit_stored[k];
      lin += fit_linear[k];
    }
    d.response_used = lin < stored ? ImageResponse::kSrgb : ImageResponse::kLinear;
  }
  const cv::Mat& refine_input = d.response_used == ImageResponse::kSrgb ? linearized() : ws.gray;
  for (const auto& [q, seed] : seeds) {
    const RefinedCorner refined = RefineCorner(refine_input, seed, options_.refinement);
    if (!refined.ok()) {
      ++d.num_refinement_rejected;
      continue;
    }
    const Eigen::Vector2i cr = placement.Apply(q);
    d.corners.push_back({board_.CornerIndex(cr.x(), cr.y()), refined.pixel});
  }
  if (static_cast<int>(d.corners.size()) < options_.min_corners) {
    return finish(
        Fail(d, DetectionStatus::kTooFewCorners,
             fmt::format("{} of {} grid corners survived subpixel refinement, fewer than {}",
                         d.corners.size(), grid.grid.size(), options_.min_corners)));
  }
  std::sort(d.corners.begin(), d.corners.end(),
            [](const CornerObservation& x, const CornerObservation& y) { return x.id < y.id; });
  d.status = DetectionStatus::kOk;
  return finish(d);
}

BatchDetection DetectImages(const CheckerboardDetector& detector, int num_images,
                            const ImageLoader& load, int threads,
                            const DetectionProgress& progress) {
  if (threads < 1) throw Error(fmt::format("detect images: threads must be >= 1, got {}", threads));
  const Stopwatch watch;
  BatchDetection out;
  out.detections.resize(num_images);
  out.load_errors.resize(num_images);
  std::atomic<int> next{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  auto work = [&]() {
    for (int i = next++; i < num_images; i = next++) {
      try {
        std::string why;
        const std::optional<cv::Mat> image = load(i, &why);
        if (!image) {
          out.load_errors[i] = why.empty() ? "cannot be read" : why;
          out.detections[i] = Fail(CornerDetection(), DetectionStatus::kNoCandidates,
                                   "not loaded: " + out.load_errors[i]);
        } else {
          out.detections[i] = detector.Detect(*image);
        }
        if (progress) {
          const std::lock_guard<std::mutex> lock(progress_mutex);
          progress(i, out.detections[i]);
        }
      } catch (...) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        if (!error) error = std::current_exception();
        next = num_images;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, num_images); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  out.wall_time_s = watch.ElapsedSeconds();
  return out;
}

}  // namespace pickplace::calib
