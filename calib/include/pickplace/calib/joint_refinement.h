// The joint refinement: a bundle-adjustment-style problem over the fixed camera's intrinsics,
// base_T_camera, optionally base_T_board, and a radial correction (radial_correction.h), so that
// pixels become base-frame millimetres everywhere on the board.
//
//   JointRefinementData data;
//   data.board_views = views;                    // corners of the board at the cell's place
//   data.balls = balls;                          // balls at known positions (grid, gripper)
//   data.intrinsics_covariance = calibration.param_covariance;  // prior from the calibration
//   JointRefinementSummary summary;
//   std::optional<WorkCell> refined = RefineJointly(cell, data, {}, &summary);
//
// Observations: board corners (pixel of a known board point) and balls (detected silhouette
// centroid of a ball whose centre is known, in the board frame for balls placed on corner
// intersections, in the base frame for a ball held by the gripper, from the kinematics). Every
// observation is projected through the model and the correction; a ball's prediction adds the
// silhouette offset of its current estimate (centroid - centre projection, localization.h),
// re-evaluated between solves. Residuals are whitened by their pixel sigma, with a robust loss.
// Priors: the intrinsics stay near the calibration (its covariance, when given), the correction's
// coefficients near zero and its second differences near zero, so it only absorbs what the lens
// model cannot express. Parameter uncertainty comes from ceres::Covariance.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/calib/calibration.h"
#include "pickplace/camera/radial_correction.h"
#include "pickplace/cell/work_cell.h"

namespace pickplace::calib {

enum class PointFrame { kBase, kBoard };

// A ball at a known position and where a detector saw it.
struct BallObservation {
  std::string label;                                      // for reports ("grid r2c5", "pose 17")
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();        // silhouette centroid [px]
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // known centre, in `frame` [mm]
  PointFrame frame = PointFrame::kBase;
  double radius_mm = 10.0;
};

struct JointRefinementData {
  std::vector<CalibrationView> board_views;  // the fixed camera's images of the board
  std::vector<BallObservation> balls;
  // Covariance of the initial intrinsics (CalibrationSummary::param_covariance, the model's
  // parameter order); parameters with zero variance are held fixed. Unset: no prior.
  std::optional<Eigen::MatrixXd> intrinsics_covariance;
};

struct JointRefinementOptions {
  bool refine_intrinsics = true;
  // Parameters held fixed by name when refining intrinsics without a prior (names a model does not
  // have are ignored): Scaramuzza's stretch, as in the calibration.
  std::vector<std::string> fixed_parameters = {"c", "d", "e"};
  // Needs balls in the base frame (the gripper), else base_T_board and base_T_camera trade off.
  bool refine_base_T_board = false;
  bool estimate_radial_correction = true;
  int radial_coefficients = 10;  // spline coefficients (>= 4)
  // Spline range [px]: the correction is zero beyond it. 0: just beyond the farthest observation
  // (a corner or a ball), so it never extrapolates into radii without data.
  double radial_max_radius_px = 0.0;
  // Regularisation: coefficients ~ N(0, zero_sigma^2) and their second differences ~
  // N(0, smoothness_sigma^2) [px].
  double radial_zero_sigma_px = 2.0;
  double radial_smoothness_sigma_px = 0.5;
  // Pixel noise of the observations [px]: weights, and the scale of the covariance.
  double corner_sigma_px = 0.3;
  double ball_sigma_px = 0.3;
  // Robust loss on the whitened residuals, scale in sigmas.
  RobustLoss robust_loss = RobustLoss::kHuber;
  double robust_loss_scale = 3.0;
  // Solves, each after re-evaluating the balls' silhouette offsets (2 settle them to ~1e-3 px).
  int silhouette_updates = 2;
  int silhouette_points = 64;  // outline points of a predicted silhouette
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  bool compute_covariance = true;

  bool IsValid(std::string* why) const;
};

enum class JointRefinementTermination {
  kConverged,
  kNoConvergence,       // iteration limit; the result is still the best found
  kTooFewObservations,  // no corners, or nothing that fixes the camera pose
  kDegenerate,          // the observations do not determine the parameters (singular covariance)
  kSolverFailed,
};
std::string_view JointRefinementTerminationName(JointRefinementTermination t);

// One Ceres solve. The solves minimise different costs (each re-evaluates the silhouette
// offsets, the last drops the robust loss), so costs compare only within a solve.
struct JointRefinementSolve {
  bool robust = false;  // with the robust loss (else the squared loss, for the covariance)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
};

struct JointRefinementSummary {
  JointRefinementTermination termination = JointRefinementTermination::kTooFewObservations;
  std::string message;
  int corners = 0;
  int balls = 0;
  double initial_corner_rms_px = 0.0;
  double initial_ball_rms_px = 0.0;  // with the silhouette offset of the initial parameters
  double corner_rms_px = 0.0;
  double ball_rms_px = 0.0;
  std::vector<JointRefinementSolve> solve_costs;  // in order
  int solves = 0;
  int iterations = 0;
  double time_s = 0.0;
  // Uncertainty (zero when not computed or not refined).
  std::vector<std::string> param_names;
  Eigen::VectorXd param_sigmas;  // of the intrinsics, in the model's order
  // Of base_T_camera in RegistrationSummary::covariance's convention (rad, mm; base axes).
  Eigen::Matrix<double, 6, 6> base_T_camera_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::VectorXd radial_sigmas_px;  // of the correction's coefficients

  bool ok() const {
    return termination == JointRefinementTermination::kConverged ||
           termination == JointRefinementTermination::kNoConvergence;
  }
  std::string BriefReport() const;
};

// Refines `initial` (its camera, base_T_camera, base_T_board and radial correction are the
// starting point; the rest is copied) and returns the refined cell, or nullopt with the reason in
// *summary. Throws pickplace::Error for invalid options or data (a corner id outside the board,
// a non-finite pixel or position, a prior of the wrong size), naming the observation.
std::optional<cell::WorkCell> RefineJointly(const cell::WorkCell& initial,
                                            const JointRefinementData& data,
                                            const JointRefinementOptions& options,
                                            JointRefinementSummary* summary);

}  // namespace pickplace::calib
