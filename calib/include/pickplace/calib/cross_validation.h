// Comparing two calibrations of one camera, and cross-validation: calibrate twice on disjoint
// halves of the images and see whether the two models agree within their combined uncertainty.
//
// The difference between two models is measured as mrcal does it: a grid of pixels is
// unprojected through model A, rotated by the rotation that best aligns the two camera frames
// (each calibration fixes its frame only up to what the boards allow), and projected through
// model B; the distance to the starting pixel is the difference at that pixel. For a central
// camera this does not depend on the distance of the points.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string_view>
#include <vector>

#include "pickplace/calib/calibration.h"
#include "pickplace/camera/camera.h"

namespace pickplace::calib {

struct ProjectionDifference {
  int cols = 0, rows = 0;               // evaluation grid (cell centres)
  std::vector<Eigen::Vector2d> pixels;  // row-major
  std::vector<double> difference_px;    // NaN where either model has no valid ray
  std::vector<char> in_region;          // cells the comparison focuses on (e.g. the boards)
  Eigen::Matrix3d b_R_a = Eigen::Matrix3d::Identity();  // the fitted rotation
  double rms_px = 0.0, max_px = 0.0;                    // over the whole image
  double rms_region_px = 0.0, max_region_px = 0.0;      // over the region
};

// Differences of `b` against `a` on a cols x rows grid. `region` (cols * rows flags, optional)
// selects the cells the rotation is fitted on and the region figures are taken over; without it
// the whole image is used. With fit_rotation false the frames are taken as identical. Throws
// pickplace::Error when the image sizes differ or the grid is smaller than 2x2.
ProjectionDifference CompareCameras(const camera::Camera& a, const camera::Camera& b, int cols,
                                    int rows, const std::vector<char>* region = nullptr,
                                    bool fit_rotation = true);

enum class CrossValidationSplit { kOddEven };
std::string_view CrossValidationSplitName(CrossValidationSplit split);
// "odd-even"; throws pickplace::Error listing the valid names.
CrossValidationSplit ParseCrossValidationSplit(std::string_view name);

struct CrossValidationResult {
  CalibrationSummary first;   // images 0, 2, 4, ... (the "odd" ones counting from 1)
  CalibrationSummary second;  // images 1, 3, 5, ...
  std::optional<camera::Camera> first_camera, second_camera;
  std::optional<ProjectionDifference> difference;  // when both calibrations succeeded
  // Per grid pixel: the standard deviation of the difference in its worst direction, from the sum
  // of the halves' projection covariances with the rotation taken out over the compared region
  // [px] (NaN where either model has no ray).
  std::vector<double> combined_sigma_px;
  double max_ratio_region = 0.0;  // max over the region of difference / combined sigma
  double median_ratio_region = 0.0;
  // The halves agree: difference <= 2 combined sigma everywhere in the board region.
  bool consistent = false;
};

// Calibrates each half with `options` (uncertainty on) and compares them over the union of their
// board regions.
CrossValidationResult CrossValidate(const cell::Board& board, int width_px, int height_px,
                                    const std::vector<CalibrationView>& views,
                                    const CalibrationOptions& options,
                                    CrossValidationSplit split = CrossValidationSplit::kOddEven);

}  // namespace pickplace::calib
