#include "pickplace/calib/localization.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "internal/option_checks.h"
#include "pickplace/core/error.h"

namespace pickplace::calib {
namespace {

// Fewer outline points cannot describe an ellipse-like silhouette.
constexpr int kMinSilhouettePoints = 8;
// A ray closer than this to parallel to the plane of ball centres has no useful intersection
// (|cos| of the angle between the ray and the plane normal).
constexpr double kMinRayPlaneCosine = 1e-6;

}  // namespace

bool LocalizationOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.AtLeast("silhouette_iterations", silhouette_iterations, 1) &&
         check.AtLeast("silhouette_points", silhouette_points, kMinSilhouettePoints);
}

std::string_view LocalizationStatusName(LocalizationStatus status) {
  switch (status) {
    case LocalizationStatus::kOk:
      return "ok";
    case LocalizationStatus::kNoRay:
      return "no ray";
    case LocalizationStatus::kMissesPlane:
      return "misses plane";
  }
  return "unknown";
}

bool CorrectedCamera::Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const {
  Eigen::Vector2d model_px = Eigen::Vector2d::Zero();
  if (!camera_.Project(p_camera, &model_px)) return false;
  *pixel = correction_.Apply(model_px);
  return true;
}

bool CorrectedCamera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  return camera_.Unproject(correction_.Remove(pixel), ray);
}

bool CorrectedCamera::SilhouetteCentroid(const Eigen::Vector3d& centre_camera, double radius_mm,
                                         int points, Eigen::Vector2d* centroid_px) const {
  // The silhouette is the image of the circle where the cone of rays from the camera centre
  // touches the sphere: centre c (1 - R^2 / d^2), radius R sqrt(d^2 - R^2) / d, normal to c.
  const double d2 = centre_camera.squaredNorm();
  const double r2 = radius_mm * radius_mm;
  if (!(d2 > r2)) return false;
  const Eigen::Vector3d axis = centre_camera.normalized();
  const Eigen::Vector3d rim_centre = centre_camera * (1.0 - r2 / d2);
  const double rim_radius = radius_mm * std::sqrt(d2 - r2) / std::sqrt(d2);
  const Eigen::Vector3d e1 = axis.unitOrthogonal();
  const Eigen::Vector3d e2 = axis.cross(e1);
  Eigen::Vector2d first = Eigen::Vector2d::Zero();
  Eigen::Vector2d previous = Eigen::Vector2d::Zero();
  double area2 = 0.0;  // twice the signed area
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int i = 0; i <= points; ++i) {
    const double t = 2.0 * std::numbers::pi * (i % points) / points;
    const Eigen::Vector3d p = rim_centre + rim_radius * (std::cos(t) * e1 + std::sin(t) * e2);
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    if (i < points && !Project(p, &uv)) return false;
    if (i == points) uv = first;
    if (i == 0) {
      first = uv;
    } else {
      // Shoelace: polygon area and first moments.
      const double cross = previous.x() * uv.y() - uv.x() * previous.y();
      area2 += cross;
      moment += cross * (previous + uv);
    }
    previous = uv;
  }
  if (area2 == 0.0) return false;
  *centroid_px = moment / (3.0 * area2);
  return true;
}

BallLocalizer::BallLocalizer(CorrectedCamera camera, const Eigen::Isometry3d& base_T_camera,
                             const Eigen::Isometry3d& base_T_board,
                             const LocalizationOptions& options)
    : camera_(std::move(camera)),
      base_T_camera_(base_T_camera),
      camera_T_base_(base_T_camera.inverse()),
      base_T_board_(base_T_board),
      options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("localization options: " + why);
  if (!options_.radial_correction)
    camera_ = CorrectedCamera(camera_.camera(), camera::RadialCorrection());
}

BallLocalizer::BallLocalizer(const cell::WorkCell& cell, const LocalizationOptions& options)
    : BallLocalizer(CorrectedCamera(cell.camera, cell.radial_correction), cell.base_T_camera,
                    cell.base_T_board, options) {}

LocalizationStatus BallLocalizer::Intersect(const Eigen::Vector2d& pixel, double radius_mm,
                                            Eigen::Vector3d* p_base) const {
  Eigen::Vector3d ray_camera;
  if (!camera_.Unproject(pixel, &ray_camera)) return LocalizationStatus::kNoRay;
  // Board z points into the board, so ball centres sit at board z = -radius.
  const Eigen::Isometry3d board_T_camera = base_T_board_.inverse() * base_T_camera_;
  const Eigen::Vector3d origin = board_T_camera.translation();
  const Eigen::Vector3d direction = board_T_camera.linear() * ray_camera;
  const double plane_z = options_.height_compensation ? -radius_mm : 0.0;
  if (std::abs(direction.z()) < kMinRayPlaneCosine) return LocalizationStatus::kMissesPlane;
  const double t = (plane_z - origin.z()) / direction.z();
  if (!(t > 0.0)) return LocalizationStatus::kMissesPlane;
  *p_base = base_T_board_ * (origin + t * direction);
  return LocalizationStatus::kOk;
}

bool BallLocalizer::PredictCentroid(const Eigen::Vector3d& p_base, double radius_mm,
                                    Eigen::Vector2d* centroid_px) const {
  return camera_.SilhouetteCentroid(camera_T_base_ * p_base, radius_mm, options_.silhouette_points,
                                    centroid_px);
}

BallLocation BallLocalizer::Locate(const Eigen::Vector2d& centroid_px, double radius_mm) const {
  if (!centroid_px.allFinite())
    throw Error(fmt::format("locate: the centroid must be finite, got [{}, {}]", centroid_px.x(),
                            centroid_px.y()));
  if (!(radius_mm > 0.0) || !std::isfinite(radius_mm))
    throw Error(
        fmt::format("locate: the ball radius must be a finite number > 0, got {}", radius_mm));
  BallLocation out;
  out.centre_px = centroid_px;
  out.status = Intersect(centroid_px, radius_mm, &out.p_base);
  const int iterations = options_.silhouette_correction ? options_.silhouette_iterations : 0;
  for (int it = 0; it < iterations && out.ok(); ++it) {
    // centre pixel = centroid - (predicted centroid - predicted centre) at the current estimate.
    Eigen::Vector2d predicted_centroid = Eigen::Vector2d::Zero();
    Eigen::Vector2d predicted_centre = Eigen::Vector2d::Zero();
    if (!PredictCentroid(out.p_base, radius_mm, &predicted_centroid) ||
        !camera_.Project(camera_T_base_ * out.p_base, &predicted_centre)) {
      out.status = LocalizationStatus::kNoRay;
      break;
    }
    out.silhouette_offset_px = predicted_centroid - predicted_centre;
    out.centre_px = centroid_px - out.silhouette_offset_px;
    out.status = Intersect(out.centre_px, radius_mm, &out.p_base);
  }
  if (!out.ok()) {
    out.reason = fmt::format("pixel [{:.2f}, {:.2f}]: {}", centroid_px.x(), centroid_px.y(),
                             out.status == LocalizationStatus::kNoRay
                                 ? "outside the camera model's field of view"
                                 : "its ray does not reach the plane of ball centres");
  }
  return out;
}

}  // namespace pickplace::calib
