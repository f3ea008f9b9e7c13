// Ball detection and colour classification in the raw (distorted) camera image.
//
//   BallDetector detector(LoadColorClasses(""));
//   const BoardRegion region = BoardRegion::FromWorkCell(cell);    // optional
//   const BallDetectionResult r = detector.Detect(image, &region);
//   for (const DetectedBall& b : r.balls) use(classes.Name(b.color), b.center_px, b.region);
//
// Pipeline: white balance from the board's white squares (gains that make the paper a fixed
// neutral grey, so warmer or dimmer light does not move colours), or, without a board or with
// too few clean squares, from the image's brightest near-neutral pixels; a lookup table from
// quantised RGB to a pixel class (the colour classes' shade with the nearest CIELAB hue, or
// `unknown` for another strong colour), built once; a coarse pass on every coarse_step-th pixel
// finds candidate blobs per pixel class (touching balls of different colours separate here);
// full-resolution classification only inside those blobs' boxes; connected components with holes
// filled (highlights); blobs larger than one ball are split at the distance transform's cores
// (touching balls of one colour); then a robust circle fit to each blob's outline rejects outline
// points cut by occluders or split lines (when it fails the filters, it is retried from the
// blob's inscribed circle, then, with a board region, from the centre a circle Hough vote over
// the accepted radii finds: a ball cut deep by the arm); a blob too large for one ball that gave
// one ball without splitting is tried again without that ball's disc; then a subpixel outline
// gives the centre. The ball's size is measured, not assumed: its radius in mm from the fitted
// radius and the board's scale at that place must lie in [min_radius_mm, max_radius_mm] (without
// a board: a pixel range from the image size); a class or caller may fix the radius instead.
// The ball's colour is its pixels' per-channel median, matched to the classes' shades
// (ColorClasses::Match): a colour far from every shade is reported as kUnknownColor.
//
// Not thread-safe: Detect reuses internal buffers (one detector per thread).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::vision {

struct BallDetectorOptions {
  // Bits kept per RGB channel in the class lookup table (table size 2^(3 bits)); 6 keeps
  // colours within 2 grey levels and the table (256 KiB) in the L2 cache.
  int lut_bits = 6;
  // The coarse pass samples one pixel in coarse_step x coarse_step [px]; must stay well below the
  // smallest ball diameter in the image.
  int coarse_step_px = 4;
  // Balance white from the board's white squares (needs a board region).
  bool white_balance = true;
  // The white reference is mapped to this grey level (0-255); colours are judged relative to it.
  double white_level = 200.0;
  // A white-square sample whose HSV saturation exceeds this is covered (ball, arm) and ignored.
  double white_max_saturation = 0.25;
  // Half size of the patch averaged at each white-square centre [px].
  int white_patch_radius_px = 2;
  // Fewest usable white-square samples for a white balance; fewer leave the image as it is.
  int min_white_samples = 3;
  // Gains are clamped to [1 / max_gain, max_gain] (a very dark image would amplify noise).
  double max_gain = 4.0;
  // Without usable white squares, balance white from the brightest near-neutral pixels of the
  // image (saturation <= white_max_saturation, no channel at or above fallback_clip_level, at
  // the fallback_percentile of brightness or above).
  bool white_balance_fallback = true;
  double fallback_percentile = 0.95;
  int fallback_clip_level = 250;
  // Accepted ball radius with a board region (estimated from the fitted radius in the image and
  // the board's scale at the ball's place) [mm]. Labs use 10, 11.5 and 12.5 mm balls.
  double min_radius_mm = 8.0;
  double max_radius_mm = 16.0;
  // Without a board region: accepted radius as a fraction of the image's diagonal (the lab's
  // balls measure 0.011-0.041 of it, from a 1080p overview to an 800x600 close view) [-] ...
  double min_radius_fraction = 0.006;
  double max_radius_fraction = 0.06;
  // ... and absolute bounds for any image [px].
  double min_radius_px = 4.0;
  double max_radius_px = 250.0;
  // A fixed ball radius for every class without its own radius_mm (ColorClass::radius_mm) [mm];
  // nullopt: measured.
  std::optional<double> fixed_radius_mm;
  // With a fixed radius and a board region: accepted fitted radius relative to the expected one.
  // The fit follows the visible arc, so partly hidden balls keep their radius (found balls over
  // 200 twin scenes: 0.87-1.09); the arcs of mostly hidden balls, slivers and balls cut by the
  // image border or a bin's wall fit smaller circles (0.55-0.75).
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
  // ... for a ball of unknown colour: with no class to vouch for it, only a nearly complete
  // round outline makes it a ball (partial outlines of dark squares and the arm's parts measured
  // 0.40-0.67 on the lab's frames).
  double unknown_min_outline_fraction = 0.7;
  // ... and this share of the subpixel outline's rays on sharp edges (DetectedBall::
  // edge_fraction): lighter patches of wood have none.
  double unknown_min_edge_fraction = 0.5;
  // ... for a ball off the board (or with the region unknown), of the circle's outline, of the
  // subpixel edges or of an ellipse fitted to the outline (near the image's edge the lens
  // squashes balls into ellipses): there the background is clutter (wood, cables, labels, the
  // arm) whose fragments fit partial circles, while the balls set aside there lie in the open.
  // Partly hidden balls on the board (behind the gripper) keep min_outline_fraction.
  double off_board_min_outline_fraction = 0.7;
  // A ball whose outline is seen over less than partial_outline_fraction must have a colour
  // within partial_max_color_distance of its shade (ColorClasses::Match's sigmas): a partial arc
  // is weak evidence of a ball, and the corners of coloured bins and parts beside the board lie
  // in shadow, far from the shades. Partly hidden twin balls measure at most 1.7 sigmas.
  double partial_outline_fraction = 0.65;
  double partial_max_color_distance = 2.0;
  // ... and, with a measured size, a radius of at least this: an arc of a ball cut by the arm, a
  // bin's wall or the image's edge fits a smaller circle (twin balls of 10 mm measure at least
  // 9.1 mm; slivers of hidden ones 8.1-8.7 mm) [mm].
  double partial_min_radius_mm = 9.0;
  // A ball off the board must have a colour within this of its shade [sigmas]: there the
  // clutter's colours (shaded bin walls, labels) are close to the balls'.
  double off_board_max_color_distance = 2.0;
  // ... and within this when the image's edge cuts it (its outline is judged on the part in the
  // image, where cut-off corners of clutter look like arcs) [sigmas].
  double border_max_color_distance = 1.2;
  // RMS distance of the outline inliers from the fitted circle above which the blob is not round
  // enough for a ball [px].
  double max_fit_rms_px = 2.0;
  // Ball centres within this distance of the board's squares (board plane) count as on the board
  // [mm]; absorbs the corner homography's neglect of distortion and ball height.
  double board_margin_mm = 15.0;

  bool IsValid(std::string* why) const;
};

enum class BallRegion { kOnBoard, kOffBoard, kUnknown };
std::string_view BallRegionName(BallRegion region);  // "on_board", "off_board", "unknown"

struct DetectedBall {
  int color = 0;  // index into the ColorClasses, or kUnknownColor
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();  // silhouette centre, 0-based [px]
  double radius_px = 0.0;  // radius of the circle fitted to the outline [px]
  // Ball radius: measured from radius_px and the board's scale, or the fixed one; 0 without a
  // board region [mm].
  double radius_mm = 0.0;
  bool radius_fixed = false;  // radius_mm is the class's or caller's fixed radius
  double confidence = 0.0;    // [0, 1]: outline completeness x roundness x size
  BallRegion region = BallRegion::kUnknown;
  double area_px = 0.0;  // pixels of the blob (holes filled)
  // For a fixed radius: the image radius the board region expects at this position; else 0.
  double expected_radius_px = 0.0;
  double outline_fraction = 0.0;  // share of the fitted circle's outline seen (1: complete)
  // Share of the subpixel outline's rays that found a sharp edge on the fitted circle.
  double edge_fraction = 0.0;
  Lch lch;                         // of its pixels' white-balanced per-channel median colour
  double chroma = 0.0;             // lch.chroma [CIELAB C]
  int shade = -1;                  // nearest shade of the class (-1 for unknown)
  double color_distance = 0.0;     // to the nearest shade [sigmas] (ColorClasses::Match)
  bool split = false;              // separated from a blob of touching balls of one colour
  std::vector<cv::Point> outline;  // the blob's outline in image pixels (for overlays)
};

enum class WhiteSource { kNone, kBoard, kBrightNeutral };
std::string_view WhiteSourceName(WhiteSource source);  // "none", "board", "bright_neutral"

struct BallDetectionSummary {
  std::array<double, 3> white_gains_bgr{1.0, 1.0, 1.0};  // applied channel gains
  WhiteSource white_source = WhiteSource::kNone;         // where the white reference came from
  int white_samples = 0;                                 // white squares / pixels used for them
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
  // Only the white balance Detect would apply (white_gains_bgr, white_source, white_samples).
  BallDetectionSummary BalanceWhite(const cv::Mat& image_bgr, const BoardRegion* region = nullptr);
  // The class of every pixel under the last Detect's white balance: CV_8U, 0 = none, k + 1 =
  // class k, 255 = a strong colour of no class (a full-resolution pass, for masks and diagnostics).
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
