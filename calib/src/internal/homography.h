// Plane-to-plane homographies fitted by the normalised DLT, for local grid prediction in the
// corner detector and for the calibration's initial board poses. Not cv::findHomography: it
// refines every fit by Levenberg-Marquardt on the reprojection error, about ten times the cost of
// the DLT, and the detector's few hundred local fits per image find the same corners without it
// (benchmarks/README.md, corner detection); nor does it report an undetermined fit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <span>

namespace pickplace::calib::internal {

// Fits H (3x3, H(2,2) scaled to 1 where possible) with dst ~ H * src from at least 4 point pairs,
// by Hartley-normalised DLT. Returns nullopt when the points are degenerate (fewer than 4, or all
// source points nearly collinear).
std::optional<Eigen::Matrix3d> FitHomography(std::span<const Eigen::Vector2d> src,
                                             std::span<const Eigen::Vector2d> dst);

// The least-squares affine map as a 3x3 matrix; nullopt for fewer than 3 points or collinear ones.
std::optional<Eigen::Matrix3d> FitAffine(std::span<const Eigen::Vector2d> src,
                                         std::span<const Eigen::Vector2d> dst);

// A local grid-to-image map: the homography when at least five points determine it (four fit
// exactly and cannot be checked), else the affine map.
std::optional<Eigen::Matrix3d> FitLocalMap(std::span<const Eigen::Vector2d> src,
                                           std::span<const Eigen::Vector2d> dst);

// H applied to a 2D point (with the perspective division).
inline Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.hnormalized();
}

// d ApplyHomography(H, p) / dp.
inline Eigen::Matrix2d HomographyJacobian(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  const double w_inv = 1.0 / q.z();
  Eigen::Matrix2d J;
  for (int c = 0; c < 2; ++c) {
    J(0, c) = (H(0, c) - q.x() * w_inv * H(2, c)) * w_inv;
    J(1, c) = (H(1, c) - q.y() * w_inv * H(2, c)) * w_inv;
  }
  return J;
}

}  // namespace pickplace::calib::internal
