// Ball localization: a ball's image centroid -> its centre in the robot's base frame.
//
//   const BallLocalizer localizer(cell);           // camera, poses and correction from cell.yaml
//   BallLocation at = localizer.Locate(centroid_px, cell.BallRadius("red"));
//   if (at.ok()) use(at.p_base);
//
// Steps: remove the radial correction (radial_correction.h), unproject through the camera model,
// intersect the ray with the plane of ball centres (the board plane raised by the radius toward
// the camera: the seed's height compensation) and map to the base frame. A detector measures the
// centroid of the ball's silhouette, which under a wide lens is not the projection of its centre
// (the silhouette of an off-axis sphere is stretched outward): with silhouette correction on, the
// centre is found by a fixed-point iteration that predicts the silhouette centroid of the current
// estimate through the same camera and moves the pixel by the predicted offset.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>

#include "pickplace/camera/camera.h"
#include "pickplace/camera/radial_correction.h"
#include "pickplace/cell/work_cell.h"

namespace pickplace::calib {

struct LocalizationOptions {
  // Intersect with the plane of ball centres (board + radius); off: the board plane itself (what
  // the seed did first; kept for the comparison table).
  bool height_compensation = true;
  // Correct the silhouette-centroid vs centre-projection offset.
  bool silhouette_correction = true;
  // Apply the cell's radial correction (when it has one).
  bool radial_correction = true;
  // Fixed-point iterations of the silhouette correction; the offset changes by well under 1% of
  // itself between neighbouring estimates, so three reach 1e-4 px.
  int silhouette_iterations = 3;
  // Points on the silhouette outline; the polygon centroid's error is ~(2 pi / n)^2 of the
  // apparent radius (64: ~0.01 px for a 30 px ball).
  int silhouette_points = 64;

  bool IsValid(std::string* why) const;
};

enum class LocalizationStatus {
  kOk,
  kNoRay,        // the pixel is outside the camera model's field of view
  kMissesPlane,  // the ray is parallel to or points away from the plane of ball centres
};
std::string_view LocalizationStatusName(LocalizationStatus status);

struct BallLocation {
  LocalizationStatus status = LocalizationStatus::kNoRay;
  std::string reason;                                   // empty when ok
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();     // ball centre [mm]
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // the centre's projection used [px]
  Eigen::Vector2d silhouette_offset_px = Eigen::Vector2d::Zero();  // centroid - centre [px]
  bool ok() const { return status == LocalizationStatus::kOk; }
};

// The camera plus its radial correction: camera-frame points <-> observed pixels.
class CorrectedCamera {
 public:
  CorrectedCamera(camera::Camera camera, camera::RadialCorrection correction)
      : camera_(std::move(camera)), correction_(std::move(correction)) {}

  const camera::Camera& camera() const { return camera_; }
  const camera::RadialCorrection& correction() const { return correction_; }
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;
  // Area centroid of the silhouette of a sphere (centre in the camera frame, radius [mm]) with
  // `points` outline points; false when the camera is inside the sphere or an outline point has
  // no projection.
  bool SilhouetteCentroid(const Eigen::Vector3d& centre_camera, double radius_mm, int points,
                          Eigen::Vector2d* centroid_px) const;

 private:
  camera::Camera camera_;
  camera::RadialCorrection correction_;
};

class BallLocalizer {
 public:
  // Throws pickplace::Error for invalid options.
  BallLocalizer(CorrectedCamera camera, const Eigen::Isometry3d& base_T_camera,
                const Eigen::Isometry3d& base_T_board, const LocalizationOptions& options = {});
  // From a work cell (its camera, poses and radial correction).
  explicit BallLocalizer(const cell::WorkCell& cell, const LocalizationOptions& options = {});

  // The centre of a ball of `radius_mm` resting on the board whose silhouette centroid is at
  // `centroid_px`. Throws pickplace::Error for a non-finite pixel or radius.
  BallLocation Locate(const Eigen::Vector2d& centroid_px, double radius_mm) const;
  // The silhouette centroid a ball centred at p_base would show (what a detector measures);
  // false when it cannot be seen.
  bool PredictCentroid(const Eigen::Vector3d& p_base, double radius_mm,
                       Eigen::Vector2d* centroid_px) const;

  const LocalizationOptions& options() const { return options_; }
  const CorrectedCamera& camera() const { return camera_; }

 private:
  // Ray through an (observed) pixel hits the plane of ball centres at *p_base.
  LocalizationStatus Intersect(const Eigen::Vector2d& pixel, double radius_mm,
                               Eigen::Vector3d* p_base) const;

  CorrectedCamera camera_;
  Eigen::Isometry3d base_T_camera_;
  Eigen::Isometry3d camera_T_base_;
  Eigen::Isometry3d base_T_board_;
  LocalizationOptions options_;
};

}  // namespace pickplace::calib
