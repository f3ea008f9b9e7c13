// The reprojection residual of one board corner with analytic Jacobians: the camera models give
// d pixel / d point and d pixel / d intrinsics, the pose and warp derivatives are written out.
//
// Parameter blocks: intrinsics (Model::kNumParams); the pose camera_T_board (7): rotation as an
// Eigen quaternion (x, y, z, w) then translation [mm], on ProductManifold<EigenQuaternionManifold,
// EuclideanManifold<3>> (one block per image, so that Schur elimination removes poses); and,
// when the board warp is estimated, the warp (2) [mm].
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>

namespace pickplace::calib::internal {

// Shape of the board warp at a board point: z = warp . WarpBasis(p) (mrcal's calobject_warp, a
// parabola along each board axis, zero at the outer corners and largest in the middle).
struct WarpShape {
  Eigen::Vector2d centre_mm;       // centre of the inner-corner grid
  Eigen::Vector2d half_extent_mm;  // half its width and height
  Eigen::Vector2d Basis(const Eigen::Vector2d& p_mm) const {
    const Eigen::Vector2d uv = (p_mm - centre_mm).cwiseQuotient(half_extent_mm);
    return {1.0 - uv.x() * uv.x(), 1.0 - uv.y() * uv.y()};
  }
};

// d (R p) / d q for a unit quaternion q = (x, y, z, w), from R p = p + 2 w (v x p) + 2 v x (v x p)
// (exact on the unit sphere, which is all the manifold's tangent directions see).
inline Eigen::Matrix<double, 3, 4> RotatedPointQuaternionJacobian(const Eigen::Quaterniond& q,
                                                                  const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = q.vec();
  const double w = q.w();
  Eigen::Matrix3d p_cross;
  p_cross << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  Eigen::Matrix<double, 3, 4> J;
  J.leftCols<3>() =
      -2.0 * w * p_cross +
      2.0 * (v * p.transpose() + v.dot(p) * Eigen::Matrix3d::Identity() - 2.0 * p * v.transpose());
  J.col(3) = 2.0 * v.cross(p);
  return J;
}

// Analytic rather than automatic derivatives: the models' own Jacobians (camera_models.h) cost a
// fraction of a Jet evaluation, and the calibration solves spend most of their time here.
template <typename Model>
class CornerResidual final : public ceres::CostFunction {
 public:
  static constexpr int kN = Model::kNumParams;

  // The residual of the corner at `board_mm` seen at `observed`; with `warp`, the board warp is a
  // third block.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed,
                                     const Eigen::Vector2d& board_mm,
                                     const WarpShape* warp = nullptr) {
    return new CornerResidual(observed, board_mm, warp);
  }

  CornerResidual(const Eigen::Vector2d& observed, const Eigen::Vector2d& board_mm,
                 const WarpShape* warp)
      : observed_(observed), board_(board_mm.x(), board_mm.y(), 0.0) {
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(kN);
    mutable_parameter_block_sizes()->push_back(7);
    if (warp != nullptr) {
      mutable_parameter_block_sizes()->push_back(2);
      warp_basis_ = warp->Basis(board_mm);
      with_warp_ = true;
    }
  }

  // The corner in the camera frame for the given blocks.
  Eigen::Vector3d PointInCamera(double const* const* parameters) const {
    const Eigen::Map<const Eigen::Quaterniond> q(parameters[1]);
    const Eigen::Map<const Eigen::Vector3d> t(parameters[1] + 4);
    return q * BoardPoint(parameters) + t;
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Model model{Eigen::Map<const typename Model::Params>(parameters[0])};
    const Eigen::Map<const Eigen::Quaterniond> q(parameters[1]);
    const Eigen::Vector3d p_board = BoardPoint(parameters);
    const Eigen::Vector3d p_camera =
        q * p_board + Eigen::Map<const Eigen::Vector3d>(parameters[1] + 4);
    Eigen::Vector2d uv = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    Eigen::Matrix<double, 2, 3> J_p;
    Eigen::Matrix<double, 2, kN> J_params;
    const bool want_jacobians = jacobians != nullptr;
    // An invalid projection still writes uv: the solver sees where the point went.
    model.Project(p_camera, &uv, want_jacobians ? &J_p : nullptr,
                  want_jacobians ? &J_params : nullptr);
    if (!uv.allFinite()) return false;
    residuals[0] = uv.x() - observed_.x();
    residuals[1] = uv.y() - observed_.y();
    if (!want_jacobians) return true;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kN, Eigen::RowMajor>> J(jacobians[0]);
      J = J_params;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[1]);
      J.leftCols<4>() = J_p * RotatedPointQuaternionJacobian(Eigen::Quaterniond(q), p_board);
      J.rightCols<3>() = J_p;
    }
    if (with_warp_ && jacobians[2] != nullptr) {
      const Eigen::Vector2d dz = J_p * (q * Eigen::Vector3d::UnitZ());
      Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> J(jacobians[2]);
      J = dz * warp_basis_.transpose();
    }
    return uv.allFinite() && (!want_jacobians || J_params.allFinite());
  }

 private:
  Eigen::Vector3d BoardPoint(double const* const* parameters) const {
    Eigen::Vector3d p = board_;
    if (with_warp_) p.z() = parameters[2][0] * warp_basis_.x() + parameters[2][1] * warp_basis_.y();
    return p;
  }

  Eigen::Vector2d observed_;
  Eigen::Vector3d board_;
  Eigen::Vector2d warp_basis_ = Eigen::Vector2d::Zero();
  bool with_warp_ = false;
};

}  // namespace pickplace::calib::internal
