// Quality gates: whether a solver's result is fit to use, beyond the solver's own termination
// (a least-squares fit "converges" on any data, also on images that cannot fit the model). Each
// gate compares the fit with what the measurements allow and the cell's geometry with what a
// camera in the cell can be, and names the first figure out of bounds.
//
//   if (std::optional<std::string> why = CheckCalibration(summary, camera, gate)) ... exit 3
#pragma once

#include <optional>
#include <string>

#include "pickplace/calib/calibration.h"
#include "pickplace/calib/joint_refinement.h"
#include "pickplace/calib/registration.h"
#include "pickplace/camera/camera.h"
#include "pickplace/cell/work_cell.h"

namespace pickplace::calib {

struct CalibrationGate {
  // Largest RMS reprojection error of a usable calibration [px]: corner detection is good to
  // a few tenths of a pixel (the real lab images calibrate to 0.2 px RMS), so an RMS of a pixel
  // means images that do not fit one lens.
  double max_rms_px = 1.0;
  bool IsValid(std::string* why) const;
};

// Why the calibrated camera is not usable (RMS above the gate, a projection that does not cover
// its image: camera::CoversImage), or nullopt.
std::optional<std::string> CheckCalibration(const CalibrationSummary& summary,
                                            const camera::Camera& camera,
                                            const CalibrationGate& gate);

struct RegistrationGate {
  // Largest RMS reprojection error of the board's corners [px]: the board does not move between
  // the registration images, so they agree to the corners' precision; tens of pixels mean a
  // moving board (a calibration set) or a camera file of another lens.
  double max_rms_px = 2.0;
  // Farthest the camera may be from the board's centre [mm]: a work cell's camera sees the board
  // from within a few metres (the lab's from about 0.3 m).
  double max_camera_distance_mm = 3000.0;
  bool IsValid(std::string* why) const;
};

// Why the registered cell is not usable (corner RMS above the gate, a camera farther than the
// bound from the board, a camera below the table), or nullopt.
std::optional<std::string> CheckRegistration(const RegistrationSummary& summary,
                                             const cell::WorkCell& registered,
                                             const RegistrationGate& gate);

struct RefinementGate {
  // Largest RMS pixel error of the known balls' centroids after the refinement [px]: detected
  // centroids are good to about a pixel.
  double max_ball_rms_px = 3.0;
  // The registration's bounds hold for the refined cell too (corners, camera placement).
  RegistrationGate registration;
  bool IsValid(std::string* why) const;
};

// Why the refined cell is not usable (ball or corner RMS above the gate, a camera that no longer
// covers its image, a camera placement out of bounds), or nullopt.
std::optional<std::string> CheckRefinement(const JointRefinementSummary& summary,
                                           const cell::WorkCell& refined,
                                           const RefinementGate& gate);

}  // namespace pickplace::calib
