// The real ball detector as the twin data's BallFinder (registration_twin_data.h): rendered
// images, vision::BallDetector's centroids. Link pickplace::vision to use it.
#pragma once

#include <memory>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/testing/registration_twin_data.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::testing {

// A held ball is nearer the camera than a ball on the board, so it looks up to this many times
// larger than the board region's expected radius at its image position (the lab arm lifts a
// ball to ~200 mm above the board, most of the way to the camera at ~260 mm); as in `pickplace
// register`.
constexpr double kHeldBallMaxRadiusRatio = 4.0;

// The built-in colour classes; the board region (expected ball sizes, white balance) from `cell`.
// Images with a held ball keep the region (its white balance) but accept balls up to
// kHeldBallMaxRadiusRatio of the expected size. Not thread-safe (the detectors reuse buffers).
inline BallFinder DetectorBallFinder(const cell::WorkCell& cell,
                                     const vision::BallDetectorOptions& options = {}) {
  vision::BallDetectorOptions held_options = options;
  held_options.max_radius_ratio = kHeldBallMaxRadiusRatio;
  held_options.max_radius_mm *= kHeldBallMaxRadiusRatio;
  auto on_board = std::make_shared<vision::BallDetector>(vision::LoadColorClasses(""), options);
  auto held = std::make_shared<vision::BallDetector>(vision::LoadColorClasses(""), held_options);
  auto region = std::make_shared<vision::BoardRegion>(vision::BoardRegion::FromWorkCell(cell));
  return [on_board, held, region](const cv::Mat& image, bool is_held) {
    vision::BallDetector& detector = is_held ? *held : *on_board;
    const vision::BallDetectionResult r = detector.Detect(image, region.get());
    std::vector<FoundBall> found;
    for (const vision::DetectedBall& b : r.balls)
      found.push_back({detector.classes().Name(b.color), b.center_px, b.radius_px});
    return found;
  };
}

}  // namespace pickplace::testing
