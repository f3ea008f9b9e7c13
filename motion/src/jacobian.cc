#include "pickplace/motion/jacobian.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace pickplace::motion {

Jacobian GeometricJacobian(const RobotModel& model, const JointVector& q) {
  const ArmGeometry& g = model.geometry();
  const double th1 = q[0] + g.theta_offset[0];
  const double th2 = q[1] + g.theta_offset[1];
  const double th23 = th2 + q[2] + g.theta_offset[2];
  const double c1 = std::cos(th1);
  const double s1 = std::sin(th1);
  const double c23 = std::cos(th23);
  const double s23 = std::sin(th23);
  const double u = g.a2 * std::cos(th2) + g.a3 * c23;
  const double v = g.a2 * std::sin(th2) + g.a3 * s23;
  const double radial = u + g.a1;
  const double lateral = g.sigma * g.w;
  const double x1 = c1 * radial + s1 * lateral;
  const double y1 = s1 * radial - c1 * lateral;
  const double du3 = -g.a3 * s23;
  const double dv3 = g.a3 * c23;

  Eigen::Matrix<double, 3, kNumJoints> linear_1;
  linear_1 << -y1, -c1 * v, c1 * du3,  //
      x1, -s1 * v, s1 * du3,           //
      0.0, g.sigma * u, g.sigma * dv3;
  Eigen::Matrix<double, 3, kNumJoints> angular_1;
  const double pitch_x = g.sigma * s1;
  const double pitch_y = -g.sigma * c1;
  angular_1 << 0.0, pitch_x, pitch_x,  //
      0.0, pitch_y, pitch_y,           //
      1.0, 0.0, 0.0;

  Jacobian jacobian;
  jacobian.topRows<3>().noalias() = g.base_R_1 * linear_1;
  jacobian.bottomRows<3>().noalias() = g.base_R_1 * angular_1;
  return jacobian;
}

Conditioning LinearConditioning(const Jacobian& jacobian) {
  const Eigen::Matrix3d jv = jacobian.topRows<3>();
  // The iterative solver: the closed-form one (computeDirect) loses ~1e-5 relative accuracy
  // on these matrices.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(jv.transpose() * jv,
                                                             Eigen::EigenvaluesOnly);
  // Eigenvalues ascending. The smallest singular value comes from |det| / (s_max s_mid): the
  // eigenvalues of Jv^T Jv lose absolute accuracy near zero, the determinant does not.
  const double s_max = std::sqrt(std::max(0.0, eigen.eigenvalues()[2]));
  const double s_mid = std::sqrt(std::max(0.0, eigen.eigenvalues()[1]));
  Conditioning c;
  c.manipulability = std::abs(jv.determinant());
  c.max_singular_value = s_max;
  c.min_singular_value = s_mid > 0.0 ? std::min(s_mid, c.manipulability / (s_max * s_mid)) : 0.0;
  return c;
}

bool IvkOptions::IsValid(std::string* why) const {
  if (!(singular_value_threshold > 0.0) || !std::isfinite(singular_value_threshold)) {
    if (why != nullptr) *why = "singular_value_threshold must be finite and > 0";
    return false;
  }
  if (!(max_damping > 0.0) || !std::isfinite(max_damping)) {
    if (why != nullptr) *why = "max_damping must be finite and > 0";
    return false;
  }
  return true;
}

IvkResult InverseVelocity(const Jacobian& jacobian, const Eigen::Vector3d& tool_velocity,
                          const IvkOptions& options) {
  assert(options.IsValid(nullptr));
  const Eigen::Matrix3d jv = jacobian.topRows<3>();
  IvkResult result;
  result.min_singular_value = LinearConditioning(jacobian).min_singular_value;
  const double ratio = result.min_singular_value / options.singular_value_threshold;
  const double damping2 =
      ratio < 1.0 ? (1.0 - ratio * ratio) * options.max_damping * options.max_damping : 0.0;
  result.damping = std::sqrt(damping2);
  // Undamped, Jv is well conditioned (s_min >= threshold); damped, Jv^T Jv + lambda^2 I has
  // eigenvalues >= lambda^2. Either way the normal equations are safe to invert in closed form.
  const Eigen::Matrix3d normal = jv.transpose() * jv + damping2 * Eigen::Matrix3d::Identity();
  result.q_dot.noalias() = normal.inverse() * (jv.transpose() * tool_velocity);
  result.tool_velocity.noalias() = jv * result.q_dot;
  return result;
}

IvkResult InverseVelocity(const RobotModel& model, const JointVector& q,
                          const Eigen::Vector3d& tool_velocity, const IvkOptions& options) {
  return InverseVelocity(GeometricJacobian(model, q), tool_velocity, options);
}

}  // namespace pickplace::motion
