// Ball detection and colour classification in the raw (distorted) camera image.
//
//   BallDetector detector(LoadColorClasses(""));
//   const BoardRegion region = BoardRegion::FromWorkCell(cell);    // optional
//   const BallDetectionResult r = detector.Detect(image, &region);
//   for (const DetectedBall& b : r.balls) use(classes[b.color].name, b.center_px, b.on_board);
//
// Pipeline: white balance from the board's white squares (gains that make the paper a fixed
// neutral grey, so warmer or dimmer light does not move colours between classes); a lookup table
// from quantised RGB to colour class, built once from the colour file (HSV thresholds without a
// per-pixel HSV conversion); a coarse pass on every coarse_step-th pixel finds candidate blobs per
// class (touching balls of different colours separate here); full-resolution classification only
// inside those blobs' boxes; connected components with holes filled (highlights); blobs larger
// than one ball are split at the distance transform's cores (touching balls of one colour); then
// a robust circle fit to each blob's outline rejects outline points cut by occluders or split
// lines (when it fails the filters, it is retried from the blob's inscribed circle: a ball merged
// with a sliver of a mostly hidden neighbour of its colour; then, with a board region, from the
// centre a circle Hough vote with the expected radius finds: a ball cut deep by the arm); a blob
// too large for one ball that gave one ball without splitting is tried again without that ball's
// disc (its mostly hidden neighbour); then a subpixel outline (where the
// colour along 64 rays crosses halfway, in linear light, between the ball and its surroundings)
// gives the centre: the area centroid of that outline when it is complete, else the centre of an
// ellipse fitted to its inliers. Filters on area (against the expected radius at that image
// position when a board region is given), outline completeness, circularity and the median
// chroma (per colour class, ColorClass::min_chroma) decide what is a ball; the confidence
// combines the first three.
//
// Not thread-safe: Detect reuses internal buffers (one detector per thread).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::vision {

struct BallDetectorOptions {
  // Bits kept per RGB channel in the class lookup table (table size 2^(3 bits)); 6 keeps the
  // HSV thresholds within 2 grey levels and the table (256 KiB) in the L2 cache.
  int lut_bits = 6;
  // The coarse pass samples one pixel in coarse_step x coarse_step [px]; must stay well below the
  // smallest ball diameter in the image.
  int coarse_step_px = 4;
  // Balance white from the board's white squares (needs a board region).
  bool white_balance = true;
  // The white squares are mapped to this grey level (0-255); colour thresholds assume it.
  double white_level = 200.0;
  // A white-square sample whose HSV saturation exceeds this is covered (ball, arm) and ignored.
  double white_max_saturation = 0.25;
  // Half size of the patch averaged at each white-square centre [px].
  int white_patch_radius_px = 2;
  // Fewest usable white-square samples for a white balance; fewer leave the image as it is.
  int min_white_samples = 3;
  // Gains are clamped to [1 / max_gain, max_gain] (a very dark image would amplify noise).
  double max_gain = 4.0;
  // Ball radius range in the image when no board region gives the expected radius [px].
  double min_radius_px = 6.0;
  double max_radius_px = 60.0;
  // With a board region: accepted radius of the circle fitted to the blob's outline relative to
  // the expected one. The fit follows the visible arc, so partly hidden balls keep their radius
  // (found balls over 200 twin scenes: 0.87-1.09); the arcs of mostly hidden balls, slivers and
  // balls cut by the image border or a bin's wall fit smaller circles (0.55-0.75).
  double min_radius_ratio = 0.8;
  double max_radius_ratio = 1.2;
  // A blob whose area exceeds this many expected ball areas is split (touching same colour).
  double split_area_ratio = 1.35;
  // Distance-transform cores for splitting: pixels at least this fraction of the expected radius
  // from the blob's edge.
  double split_core_fraction = 0.55;
  // Outline points further inside the fitted circle than this are cut by an occluder or a split
  // line and left out of the fit [px].
  double outline_inlier_px = 1.5;
  // Fewest outline inliers, as a fraction of the circle's circumference, for a ball.
  double min_outline_fraction = 0.4;
  // RMS distance of the outline inliers from the fitted circle above which the blob is not round
  // enough for a ball [px].
  double max_fit_rms_px = 2.0;
  // Fewest median chroma (max - min of the white-balanced RGB, as a fraction of white_level) of
  // a ball's pixels, for colour classes whose file gives no min_chroma (the built-in colors.yaml
  // sets one per class, from measurements listed there). On the real calibration images (no
  // balls) the board's black squares read as dark blue after white balance, and wood and cables
  // as dark red or orange, with hue, saturation and value inside the ball classes and round
  // square-edge outlines; their chroma is at most 0.347. Twin balls: at least 0.354. Judged on
  // the blob, not per pixel, so shaded ball edges keep their outline.
  double min_chroma = 0.35;
  // Ball centres within this distance of the board's squares (board plane) count as on the board
  // [mm]; absorbs the corner homography's neglect of distortion and ball height.
  double board_margin_mm = 15.0;

  bool IsValid(std::string* why) const;
};

enum class BallRegion { kOnBoard, kOffBoard, kUnknown };
std::string_view BallRegionName(BallRegion region);  // "on_board", "off_board", "unknown"

struct DetectedBall {
  int color = 0;                                        // index into the ColorClasses
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();  // silhouette centre, 0-based [px]
  double radius_px = 0.0;   // radius of the circle fitted to the outline [px]
  double confidence = 0.0;  // [0, 1]: outline completeness x roundness x size
  BallRegion region = BallRegion::kUnknown;
  double area_px = 0.0;             // pixels of the blob (holes filled)
  double expected_radius_px = 0.0;  // from the board region at this position; 0 when unknown
  double outline_fraction = 0.0;    // share of the fitted circle's outline seen (1: complete)
  double chroma = 0.0;  // median white-balanced chroma of its pixels (min_chroma's measure)
  bool split = false;   // separated from a blob of touching balls of one colour
  std::vector<cv::Point> outline;  // the blob's outline in image pixels (for overlays)
};

struct BallDetectionSummary {
  std::array<double, 3> white_gains_bgr{1.0, 1.0, 1.0};  // applied channel gains
  int white_samples = 0;                                 // white squares used for them
  int coarse_blobs = 0;                                  // candidate blobs of the coarse pass
  int rejected_blobs = 0;                                // candidates that were not balls
  int split_blobs = 0;                                   // blobs split into several balls
  double time_s = 0.0;
  std::string BriefReport() const;
};

struct BallDetectionResult {
  std::vector<DetectedBall> balls;  // sorted by colour, then by row
  BallDetectionSummary summary;
};

class BallDetector {
 public:
  // Throws pickplace::Error for invalid options.
  explicit BallDetector(ColorClasses classes, const BallDetectorOptions& options = {});
  ~BallDetector();
  BallDetector(BallDetector&&) noexcept;
  BallDetector& operator=(BallDetector&&) noexcept;

  // An 8-bit BGR image. `region` (optional) gives on/off board, expected sizes and the white
  // balance. Throws pickplace::Error for an empty, grey or non-8-bit image.
  BallDetectionResult Detect(const cv::Mat& image_bgr, const BoardRegion* region = nullptr);
  // The class of every pixel under the last Detect's white balance: CV_8U, 0 = none, k + 1 =
  // class k (a full-resolution pass, for masks and diagnostics).
  cv::Mat ClassifyPixels(const cv::Mat& image_bgr) const;

  const ColorClasses& classes() const;
  const BallDetectorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The image with each ball's outline, centre marker and label (colour name and confidence) in its
// class's display colour; off-board balls get a grey label ending in "off".
cv::Mat DrawBallOverlay(const cv::Mat& image_bgr, const BallDetectionResult& result,
                        const ColorClasses& classes);

}  // namespace pickplace::vision
