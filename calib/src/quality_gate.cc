#include "pickplace/calib/quality_gate.h"

#include <fmt/format.h>

#include <cmath>

namespace pickplace::calib {
namespace {

bool Fail(std::string* why, std::string message) {
  if (why != nullptr) *why = std::move(message);
  return false;
}

// The camera's distance from the board's centre and its height over the table [mm].
std::optional<std::string> CheckPlacement(const cell::WorkCell& cell,
                                          const RegistrationGate& gate) {
  const cell::Board& board = cell.board;
  const Eigen::Vector3d centre_board(0.5 * (board.InnerCols() - 1) * board.square_mm,
                                     0.5 * (board.InnerRows() - 1) * board.square_mm, 0.0);
  const Eigen::Vector3d centre_base = cell.base_T_board * centre_board;
  const Eigen::Vector3d camera_base = cell.base_T_camera.translation();
  const double distance_mm = (camera_base - centre_base).norm();
  if (!(distance_mm <= gate.max_camera_distance_mm)) {
    return fmt::format(
        "the camera is {:.0f} mm from the board's centre, farther than the {:.0f} mm a camera "
        "of the cell can be (max_camera_distance_mm)",
        distance_mm, gate.max_camera_distance_mm);
  }
  if (!(camera_base.z() > cell.table_z_mm)) {
    return fmt::format("the camera is at z = {:.0f} mm, below the table top at {:.0f} mm",
                       camera_base.z(), cell.table_z_mm);
  }
  return std::nullopt;
}

}  // namespace

bool CalibrationGate::IsValid(std::string* why) const {
  if (!(max_rms_px > 0.0 && std::isfinite(max_rms_px))) {
    return Fail(why, fmt::format("max_rms_px must be a finite number > 0, got {}", max_rms_px));
  }
  return true;
}

bool RegistrationGate::IsValid(std::string* why) const {
  if (!(max_rms_px > 0.0 && std::isfinite(max_rms_px))) {
    return Fail(why, fmt::format("max_rms_px must be a finite number > 0, got {}", max_rms_px));
  }
  if (!(max_camera_distance_mm > 0.0 && std::isfinite(max_camera_distance_mm))) {
    return Fail(why, fmt::format("max_camera_distance_mm must be a finite number > 0, got {}",
                                 max_camera_distance_mm));
  }
  return true;
}

bool RefinementGate::IsValid(std::string* why) const {
  if (!(max_ball_rms_px > 0.0 && std::isfinite(max_ball_rms_px))) {
    return Fail(
        why, fmt::format("max_ball_rms_px must be a finite number > 0, got {}", max_ball_rms_px));
  }
  return registration.IsValid(why);
}

std::optional<std::string> CheckCalibration(const CalibrationSummary& summary,
                                            const camera::Camera& camera,
                                            const CalibrationGate& gate) {
  if (!(summary.rms_px <= gate.max_rms_px)) {
    return fmt::format(
        "RMS reprojection error {:.3f} px is above the {:.3g} px a usable calibration has "
        "(max_rms_px): the images do not fit one lens and one board",
        summary.rms_px, gate.max_rms_px);
  }
  std::string why;
  if (!camera::CoversImage(camera, &why)) {
    return fmt::format("the calibrated camera does not cover its image: {}", why);
  }
  return std::nullopt;
}

std::optional<std::string> CheckRegistration(const RegistrationSummary& summary,
                                             const cell::WorkCell& registered,
                                             const RegistrationGate& gate) {
  if (!(summary.rms_px <= gate.max_rms_px)) {
    return fmt::format(
        "RMS reprojection error {:.3f} px of the board's corners is above the {:.3g} px a "
        "usable registration has (max_rms_px): the board moved between the images, or the "
        "camera file is not this camera's",
        summary.rms_px, gate.max_rms_px);
  }
  return CheckPlacement(registered, gate);
}

std::optional<std::string> CheckRefinement(const JointRefinementSummary& summary,
                                           const cell::WorkCell& refined,
                                           const RefinementGate& gate) {
  if (!(summary.ball_rms_px <= gate.max_ball_rms_px)) {
    return fmt::format(
        "RMS error {:.3f} px of the balls' centroids is above the {:.3g} px a usable refinement "
        "has (max_ball_rms_px)",
        summary.ball_rms_px, gate.max_ball_rms_px);
  }
  if (!(summary.corner_rms_px <= gate.registration.max_rms_px)) {
    return fmt::format(
        "RMS reprojection error {:.3f} px of the board's corners is above the {:.3g} px a "
        "usable refinement has (max_rms_px)",
        summary.corner_rms_px, gate.registration.max_rms_px);
  }
  std::string why;
  if (!camera::CoversImage(refined.camera, &why)) {
    return fmt::format("the refined camera does not cover its image: {}", why);
  }
  return CheckPlacement(refined, gate.registration);
}

}  // namespace pickplace::calib
