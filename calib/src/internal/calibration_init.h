// Initial intrinsics and board poses for the calibration, from nothing but the corners.
//
// For a candidate distortion centre, Tsai's radial alignment constraint (the image point seen from
// the centre points the same way as the camera-frame point seen from the optical axis, whatever
// the radial distortion) gives each board's first two rotation columns and in-plane translation
// by a linear null-space fit; orthonormality completes the rotation up to a sign, resolved by a
// per-board fit of Scaramuzza's linear step. That step, over all boards, then gives the radial
// polynomial f(rho) = a0 + a2 rho^2 + a3 rho^3 + a4 rho^4 and every board's depth (Scaramuzza,
// Martinelli and Siegwart, IROS 2006). The centre is searched coarse to fine by the reprojection
// error of the resulting Scaramuzza camera, and the requested model is fitted to the incidence
// angles and radii it implies.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/camera/camera_model_type.h"

namespace pickplace::calib::internal {

struct InitView {
  std::vector<Eigen::Vector2d> board_mm;  // board-plane points (z = 0) [mm]
  std::vector<Eigen::Vector2d> pixels;    // their observations [px]
};

struct RadialInit {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // distortion centre [px]
  std::array<double, 4> poly{};                      // a0, a2, a3, a4 of Scaramuzza's f(rho)
  // Per view; nullopt where the view gave no consistent pose.
  std::vector<std::optional<Eigen::Isometry3d>> camera_T_board;
  double rms_px = 0.0;  // reprojection RMS of this initial Scaramuzza camera
};

// Searches the centre within the image (or uses `fixed_centre`). nullopt with *why when fewer
// than `min_views` views give a pose or no polynomial with f(0) > 0 fits.
std::optional<RadialInit> InitializeRadial(const std::vector<InitView>& views, int width_px,
                                           int height_px,
                                           const std::optional<Eigen::Vector2d>& fixed_centre,
                                           int min_views, std::string* why);

// Parameters of `type` fitted (linearly) to the radial profile of the initial camera, one set
// per number of radial coefficients (high-order fits can fold over where the corners are sparse;
// the caller keeps the set that reprojects best). Empty when every fit is degenerate.
std::vector<Eigen::VectorXd> InitialModelParams(camera::CameraModelType type,
                                                const RadialInit& init,
                                                const std::vector<InitView>& views);

}  // namespace pickplace::calib::internal
