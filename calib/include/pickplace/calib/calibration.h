// Intrinsic calibration: a camera model of any type plus one board pose per image, fitted to
// detected checkerboard corners by a Ceres bundle adjustment.
//
//   CalibrationOptions options;
//   options.model = CameraModelType::kKannalaBrandt4;
//   CalibrationSummary summary;
//   std::optional<Camera> camera = Calibrate(board, 800, 600, views, options, &summary);
//   std::cout << summary.BriefReport();
//
// Pipeline: (1) an initialisation that needs no guess for any model: for candidate distortion
// centres, Tsai's radial alignment constraint gives each board's rotation and in-plane
// translation linearly, Scaramuzza's linear step then gives a radial polynomial and the depths,
// and the best centre (by reprojection error) seeds a linear radial fit of the requested model;
// (2) Levenberg-Marquardt with a robust loss over intrinsics, poses (rotations on the quaternion
// manifold) and optionally the board warp, with analytic Jacobians from the camera models and a
// Schur-complement linear solver (DENSE_SCHUR: the reduced camera system is tiny); (3) outlier
// rejection: corners beyond k sigma and images whose mean error exceeds a threshold are dropped
// with their reason and the problem re-solved, finally with the plain squared loss; (4) the
// parameter covariance (ceres::Covariance) scaled by the residual variance and the projection
// uncertainty it implies over the image.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/camera/camera.h"
#include "pickplace/camera/camera_model_type.h"
#include "pickplace/cell/board.h"

namespace pickplace::calib {

// The corners seen in one image.
struct CalibrationView {
  std::string name;                        // file name or label, for reports
  std::vector<CornerObservation> corners;  // board corner ids and pixels
};

enum class RobustLoss { kNone, kHuber, kCauchy };
std::string_view RobustLossName(RobustLoss loss);

struct CalibrationOptions {
  camera::CameraModelType model = camera::CameraModelType::kKannalaBrandt4;
  // Parameters held at their initial values, by name ("cx", "k4", "c", ...). Unset: the model's
  // defaults (Scaramuzza fixes the stretch c, d, e at identity, as MATLAB does unless asked to
  // estimate the alignment; the others fix nothing).
  std::optional<std::vector<std::string>> fixed_parameters;
  // Hold the principal point (cx, cy) at the image centre.
  bool fix_principal_point = false;
  // Estimate the two-parameter board warp (mrcal's calobject_warp): the board surface is
  // z = warp_x (1 - u^2) + warp_y (1 - v^2) [mm] with u, v in [-1, 1] across the inner corners.
  bool estimate_board_warp = false;

  // Robust loss of the first solves and its scale [px]; the final solve uses the squared loss.
  RobustLoss robust_loss = RobustLoss::kHuber;
  double robust_loss_scale_px = 1.0;
  // Outlier rejection: corners whose error exceeds k sigma (sigma: robust estimate of the
  // per-coordinate residual; never below a quarter pixel; k > 1), and images whose mean corner
  // error exceeds the threshold [px].
  bool reject_outliers = true;
  double outlier_k_sigma = 4.0;
  double max_image_mean_error_px = 1.0;
  int max_rejection_rounds = 4;

  // Images with fewer corners are not used.
  int min_corners_per_image = 8;
  // Fewer usable images than this: the calibration fails.
  int min_images = 3;
  // Every board seen within this angle of parallel to the image plane makes the focal length
  // unobservable [deg]: the calibration fails instead of returning a guess.
  double min_board_tilt_deg = 3.0;
  // A relative standard deviation of the focal length above this also fails (degenerate data).
  double max_focal_relative_sigma = 0.05;

  // Levenberg-Marquardt limits for each solve.
  int max_iterations = 100;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  int num_threads = 1;

  // Covariance and projection uncertainty.
  bool compute_uncertainty = true;
  int uncertainty_grid_cols = 16;  // grid over the image where the uncertainty is evaluated
  int uncertainty_grid_rows = 12;

  bool IsValid(std::string* why) const;
};

enum class CalibrationTermination {
  kConverged,      // the solver converged
  kNoConvergence,  // the solver stopped at its iteration limit; the result is still the best
  kTooFewImages,   // fewer than min_images usable images (none detected, too few corners, ...)
  kDegenerate,     // the data do not determine the model (boards parallel to the image, ...)
  kInitFailed,     // no initial estimate could be found
  kSolverFailed,   // Ceres failed (non-finite values)
};
std::string_view CalibrationTerminationName(CalibrationTermination t);

struct CalibrationImageResult {
  std::string name;
  int corners = 0;             // corners given
  int corners_used = 0;        // corners left after outlier rejection
  double mean_error_px = 0.0;  // mean corner error norm (over the used corners when used)
  double max_error_px = 0.0;
  bool used = false;
  std::string reason;  // why the image is not used (empty when used)
  Eigen::Isometry3d camera_T_board = Eigen::Isometry3d::Identity();  // when used
  double tilt_deg = 0.0;  // angle between the board and the image plane
};

struct DroppedCorner {
  int image = 0;  // index into CalibrationSummary::images
  int id = 0;     // board corner id
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double error_px = 0.0;  // its error when it was dropped
  std::string reason;
};

// How far a pixel's projection may be off given the parameter covariance, up to the camera
// rotation that any comparison of two calibrations fits away (fitted over the board region). For
// a central camera it holds for rays at any distance.
struct ProjectionUncertainty {
  int cols = 0, rows = 0;               // evaluation grid
  std::vector<Eigen::Vector2d> pixels;  // grid pixels, row-major
  std::vector<double> sigma_px;         // per grid pixel: sqrt of the largest eigenvalue of the 2x2
                                        // projection covariance (NaN where the model has no ray)
  // Per grid pixel: the 2x2 projection covariance itself [px^2] (NaN where the model has no ray);
  // sqrt(trace) is the expected RMS of the projection error's norm there.
  std::vector<Eigen::Matrix2d> covariance_px2;
  std::vector<char> in_board_region;  // the grid cell holds observed corners
  double max_sigma_px = 0.0;          // over the whole image
  double median_sigma_px = 0.0;
  double max_sigma_board_region_px = 0.0;  // over the cells with observed corners
};

struct CalibrationSummary {
  CalibrationTermination termination = CalibrationTermination::kInitFailed;
  std::string message;
  camera::CameraModelType model = camera::CameraModelType::kKannalaBrandt4;
  std::vector<std::string> param_names;
  Eigen::VectorXd params;            // the result
  Eigen::VectorXd param_sigmas;      // standard deviations (0 for fixed parameters)
  Eigen::MatrixXd param_covariance;  // of the intrinsics [units of the parameters^2]
  Eigen::Vector2d board_warp_mm = Eigen::Vector2d::Zero();
  Eigen::Vector2d board_warp_sigma_mm = Eigen::Vector2d::Zero();
  bool board_warp_estimated = false;

  double rms_px = 0.0;             // sqrt(mean squared corner error norm) over the used corners
  double mean_error_px = 0.0;      // mean corner error norm (MATLAB's mean reprojection error)
  double residual_sigma_px = 0.0;  // per-coordinate noise estimate (cost-based, dof-corrected)
  int images_used = 0;
  int images_rejected = 0;
  int corners_used = 0;
  int corners_rejected = 0;
  std::vector<CalibrationImageResult> images;
  std::vector<DroppedCorner> dropped_corners;
  std::optional<ProjectionUncertainty> uncertainty;

  double initial_rms_px = 0.0;  // after the initialisation
  int solves = 0;               // Ceres solves (rejection rounds + final)
  int iterations = 0;           // total LM iterations
  double init_time_s = 0.0;
  double solve_time_s = 0.0;  // initialisation, solves and rejection
  double uncertainty_time_s = 0.0;

  bool ok() const {
    return termination == CalibrationTermination::kConverged ||
           termination == CalibrationTermination::kNoConvergence;
  }
  std::string BriefReport() const;
};

// The projection uncertainty over a cols x rows grid of cell centres implied by a covariance of
// `camera`'s parameters (num_params square, zero rows and columns for fixed parameters), up to the
// camera rotation best fitted over `rotation_region` (cols * rows flags, stored as
// in_board_region). Calibrate() uses it with the cells its corners cover; a comparison fitting its
// rotation over another region recomputes it with that region. Throws pickplace::Error when the
// sizes do not match.
ProjectionUncertainty ComputeProjectionUncertainty(const camera::Camera& camera,
                                                   const Eigen::MatrixXd& param_covariance,
                                                   int cols, int rows,
                                                   const std::vector<char>& rotation_region);
// sqrt of the largest eigenvalue of a 2x2 covariance: the standard deviation in its worst
// direction.
double LargestSigma(const Eigen::Matrix2d& covariance);

// Calibrates from the views (images) of `board`. Returns the camera when the calibration
// succeeded (summary->ok()), nullopt with the reason in *summary otherwise. Throws
// pickplace::Error for invalid options or views (a corner id outside the board, a non-finite
// pixel, a non-positive image size).
std::optional<camera::Camera> Calibrate(const cell::Board& board, int width_px, int height_px,
                                        const std::vector<CalibrationView>& views,
                                        const CalibrationOptions& options,
                                        CalibrationSummary* summary);

}  // namespace pickplace::calib
