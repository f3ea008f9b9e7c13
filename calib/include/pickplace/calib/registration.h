// Camera-to-base registration: where the fixed overhead camera is in the robot's base frame, from
// images of the board lying at its known place in the cell.
//
//   RegistrationSummary summary;
//   std::optional<Eigen::Isometry3d> base_T_camera =
//       RegisterCamera(camera, cell.board, cell.base_T_board, views, {}, &summary);
//   std::cout << summary.BriefReport();
//
// Steps: (1) a board pose per image by PnP for any camera model (pixels -> rays through the
// model, then OpenCV's planar IPPE solver on the normalised image plane), the median-error image
// seeding the next step; (2) one camera_T_board for all images (the camera and the board are
// fixed; the images differ in noise and in what the arm hides) refined by Levenberg-Marquardt
// with a robust loss over every corner, then outliers rejected and the squared loss; (3)
// base_T_camera = base_T_board * inverse(camera_T_board) with its covariance (corner noise
// propagated through the solver's covariance; the intrinsics and base_T_board are taken as
// exact, so the joint refinement (joint_refinement.h) is where their uncertainty enters).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/calib/calibration.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/camera/camera.h"
#include "pickplace/cell/board.h"

namespace pickplace::calib {

struct RegistrationOptions {
  // Robust loss of the first solve and its scale [px]; the final solve uses the squared loss.
  RobustLoss robust_loss = RobustLoss::kHuber;
  double robust_loss_scale_px = 1.0;
  // Corners whose error exceeds k sigma (robust sigma of the per-coordinate residual; never below
  // a quarter pixel) are dropped before the final solve; k > 1.
  bool reject_outliers = true;
  double outlier_k_sigma = 4.0;
  // Fewer corners over all images: kTooFewCorners (a pose needs 4; more make it stable).
  int min_corners = 8;
  // Standard deviation of a corner coordinate used for the covariance [px]; 0: estimated from
  // the residuals (cost-based, dof-corrected).
  double corner_sigma_px = 0.0;
  int max_iterations = 50;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  bool compute_covariance = true;

  bool IsValid(std::string* why) const;
};

enum class RegistrationTermination {
  kConverged,
  kNoConvergence,  // iteration limit; the result is still the best found
  kTooFewCorners,  // fewer than min_corners usable corners in all images
  kPnPFailed,      // no image gave an initial pose
  kSolverFailed,   // Ceres failed or the covariance is rank-deficient
};
std::string_view RegistrationTerminationName(RegistrationTermination t);

struct RegistrationImage {
  std::string name;
  int corners = 0;
  int corners_used = 0;
  double rms_px = 0.0;  // of its used corners after the final solve
};

struct RegistrationSummary {
  RegistrationTermination termination = RegistrationTermination::kPnPFailed;
  std::string message;
  Eigen::Isometry3d camera_T_board = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();
  // Covariance of base_T_camera's error e = [log(R_est R_true^T) (rad, base axes); t_est - t_true
  // (mm, base frame)], 6x6; zero when not computed.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Vector3d rotation_sigma_deg = Eigen::Vector3d::Zero();  // sqrt of the diagonal [deg]
  Eigen::Vector3d translation_sigma_mm = Eigen::Vector3d::Zero();
  double corner_sigma_px = 0.0;  // used for the covariance (given or estimated)
  double initial_rms_px = 0.0;   // after PnP
  double rms_px = 0.0;           // over the used corners
  int corners_used = 0;
  int corners_rejected = 0;
  std::vector<DroppedCorner> dropped_corners;  // with their reasons (image: index into images)
  int iterations = 0;
  double time_s = 0.0;
  std::vector<RegistrationImage> images;

  bool ok() const {
    return termination == RegistrationTermination::kConverged ||
           termination == RegistrationTermination::kNoConvergence;
  }
  std::string BriefReport() const;
};

// Board pose in one image by PnP for any camera model; nullopt with *why when fewer than 4
// corners have rays in front of the camera or the solver fails. The labels must be absolute.
std::optional<Eigen::Isometry3d> EstimateBoardPose(const camera::Camera& camera,
                                                   const cell::Board& board,
                                                   const std::vector<CornerObservation>& corners,
                                                   std::string* why);

// base_T_camera from images of the board at base_T_board taken by the fixed camera. Returns
// nullopt with the reason in *summary when it fails. Throws pickplace::Error for invalid options,
// a corner id outside the board or a non-finite pixel (naming the image).
std::optional<Eigen::Isometry3d> RegisterCamera(const camera::Camera& camera,
                                                const cell::Board& board,
                                                const Eigen::Isometry3d& base_T_board,
                                                const std::vector<CalibrationView>& views,
                                                const RegistrationOptions& options,
                                                RegistrationSummary* summary);

// The rotation vector and translation taking pose b to pose a in the convention of
// RegistrationSummary::covariance: [log(R_a R_b^T); t_a - t_b].
Eigen::Matrix<double, 6, 1> PoseDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace pickplace::calib
