// Checkerboard corner detection that copes with partly hidden boards.
//
//   CheckerboardDetector detector(Board::Parse("7x10@25mm"));
//   CornerDetection d = detector.Detect(cv::imread("Image81.png"));
//   if (d.ok()) for (const CornerObservation& c : d.corners) use(board.CornerPoint(c.id), c.pixel);
//
// kSaddleGrid (default) finds x-junction candidates (saddle points of the smoothed image, checked
// by the sign pattern on a ring around them), grows a grid from the strongest consistent seed by
// predicting each next corner with a local homography of its detected neighbours (bridging short
// gaps left by occluders), checks every corner against its neighbours and every square's colour,
// and keeps the largest consistent grid. The grid is then placed on the board: the checker colours
// and the board's white border (seen or not beyond each side of the grid) select the placements
// that fit; a unique placement gives absolute labels (board corner indices), otherwise the labels
// are one valid placement and `labels_absolute` is false (enough for intrinsics, which need only a
// rigid planar grid). kOpenCvSB uses cv::findChessboardCornersSB on the full board instead. Either
// way the corners are then refined to subpixel (corner_refinement.h).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/calib/corner_refinement.h"
#include "pickplace/cell/board.h"

namespace pickplace::calib {

enum class CornerFinderMethod {
  kSaddleGrid,  // own x-junction detector with grid growing: partial and occluded boards
  kOpenCvSB,    // cv::findChessboardCornersSB: the full board only
};

std::string_view CornerFinderMethodName(CornerFinderMethod method);
// "saddle-grid", "opencv-sb"; throws pickplace::Error listing the valid names.
CornerFinderMethod ParseCornerFinderMethod(std::string_view name);

enum class ImageResponse { kAuto, kSrgb, kLinear };
std::string_view ImageResponseName(ImageResponse response);
// "auto", "srgb", "linear"; throws pickplace::Error listing the valid names.
ImageResponse ParseImageResponse(std::string_view name);

struct CheckerboardDetectorOptions {
  CornerFinderMethod finder = CornerFinderMethod::kSaddleGrid;
  // Gaussian smoothing for the candidate search and colour sampling [px]. The refinement works
  // on the raw pixels.
  double blur_sigma_px = 1.5;
  // Minimum difference between the bright and the dark sectors around a corner [grey levels,
  // 0-255].
  double min_contrast = 20.0;
  // Radius of the circle sampled around a candidate to check that it is an x-junction [px]; must
  // stay inside the four squares around the corner (below the smallest square size).
  double ring_radius_px = 4.0;
  // The two edges through an x-junction cross the ring at opposite points; allowed error [deg].
  double max_ring_asymmetry_deg = 25.0;
  // Candidates whose two edges meet at less than this angle are rejected [deg] (grazing views).
  double min_edge_angle_deg = 20.0;
  // Grid growing: a corner is accepted within this fraction of the local square size from its
  // predicted position, ...
  double search_fraction = 0.3;
  // ... when its edges point along the local grid lines within this angle [deg].
  double direction_tolerance_deg = 20.0;
  // Number of missing corners in a row or column that growing may bridge (an arm, a cable).
  int max_gap = 2;
  // A corner further than this fraction of the square size from the position its neighbours
  // predict is removed after growing.
  double max_consistency_error = 0.12;
  // Fewer corners than this in the largest grid: kTooFewCorners.
  int min_corners = 12;
  // A second, separate grid at least this fraction of the largest one makes the image ambiguous
  // (two boards, or a board split by an occluder in a way that cannot be resolved).
  double ambiguous_grid_fraction = 0.5;
  // How many seeds to grow grids from (strongest candidates first).
  int max_seeds = 12;
  // How the stored values relate to light. Blur and pixel integration happen in linear light,
  // where a corner's edges are symmetric; most cameras store sRGB-encoded values, in which a
  // half-covered pixel reads brighter than mid-grey and the white squares look dilated, so the
  // refinement undoes the curve first. kAuto fits the saddle model to a few corners both ways
  // and keeps the response that fits better (webcams that sharpen after encoding can prefer the
  // stored values).
  ImageResponse response = ImageResponse::kAuto;
  CornerRefinementOptions refinement;

  bool IsValid(std::string* why) const;
};

enum class DetectionStatus {
  kOk,
  kNoCandidates,     // no x-junctions at all (no board, or far too blurred / dark)
  kNoGrid,           // candidates, but no grid of at least 2x2 squares
  kTooFewCorners,    // the largest grid has fewer than min_corners corners
  kAmbiguous,        // two separate grids of similar size
  kDoesNotFitBoard,  // the grid is larger than the board or no placement matches its colours
};

std::string_view DetectionStatusName(DetectionStatus status);

// One detected inner corner.
struct CornerObservation {
  int id = 0;  // board corner index (Board::CornerIndex(col, row)); see labels_absolute
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // refined position, 0-based [px]
};

struct CornerDetection {
  DetectionStatus status = DetectionStatus::kNoCandidates;
  std::string reason;                      // why nothing usable was found (empty when ok)
  std::vector<CornerObservation> corners;  // sorted by id
  // True when the visible grid fixes its place on the board (colours, border): ids are the true
  // board indices. False: the ids are one placement consistent with what is visible.
  bool labels_absolute = false;
  int num_placements = 0;           // placements on the board consistent with colours and borders
  int grid_cols = 0;                // extent of the detected grid along board x [corners]
  int grid_rows = 0;                // extent along board y [corners]
  int num_candidates = 0;           // x-junction candidates found in the image
  int num_refinement_rejected = 0;  // grid corners dropped by the subpixel refinement
  ImageResponse response_used = ImageResponse::kSrgb;  // the response refined in (kSrgb, kLinear)
  double detect_time_s = 0.0;
  bool ok() const { return status == DetectionStatus::kOk; }
};

class CheckerboardDetector {
 public:
  // Throws pickplace::Error when the board or the options are invalid.
  explicit CheckerboardDetector(const cell::Board& board,
                                const CheckerboardDetectorOptions& options = {});

  // Any 8-bit image: grey, BGR or BGRA. Thread-safe (const, no shared state).
  CornerDetection Detect(const cv::Mat& image) const;

  const cell::Board& board() const { return board_; }
  const CheckerboardDetectorOptions& options() const { return options_; }

 private:
  cell::Board board_;
  CheckerboardDetectorOptions options_;
};

// Detection over many images on several threads.
struct BatchDetection {
  std::vector<CornerDetection> detections;  // per image (kNoCandidates when it did not load)
  std::vector<std::string> load_errors;     // per image: why it did not load (empty when it did)
  double wall_time_s = 0.0;
};
// Loads image `index`; nullopt with *why when it cannot.
using ImageLoader = std::function<std::optional<cv::Mat>(int index, std::string* why)>;
// Called after each image (from the worker threads, one call at a time).
using DetectionProgress = std::function<void(int index, const CornerDetection& detection)>;
// Loads and detects images 0..num_images-1 on `threads` threads (decoding included).
BatchDetection DetectImages(const CheckerboardDetector& detector, int num_images,
                            const ImageLoader& load, int threads,
                            const DetectionProgress& progress = {});

}  // namespace pickplace::calib
