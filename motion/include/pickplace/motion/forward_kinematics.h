// Forward kinematics of the arm, written once on the scalar type T so the same code serves plain
// doubles, Ceres Jets (autodiff through the arm) and the renderer.
//
//   const LinkFrames<double> frames = ForwardKinematics(model, q);   // base_T_i, i = 0..4
//   const Eigen::Vector3d p_base = ToolPosition(model, q);          // = frames[4].translation()
//
// ForwardKinematics chains the DH rows (every frame, for drawing, planning and collision models).
// ToolPosition is the closed form of the tool origin (ArmGeometry), several times cheaper: use it
// where only the position matters (IK checks, calibration residuals, control loops).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "pickplace/motion/robot_model.h"

namespace pickplace::motion {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Isometry3 = Eigen::Transform<T, 3, Eigen::Isometry>;

inline constexpr int kNumFrames = kNumDhRows + 1;  // T0 (base) .. T4 (tool)
inline constexpr int kToolFrame = kNumFrames - 1;

// frames[i] = base_T_i: maps frame-i coordinates into the base frame; frames[0] is the identity.
template <typename T>
using LinkFrames = std::array<Isometry3<T>, kNumFrames>;

// One standard DH transform Rz(theta) * Tz(d) * Tx(a) * Rx(alpha), from cos / sin of the angles.
template <typename T>
Isometry3<T> DhTransformFromCosSin(const T& cos_theta, const T& sin_theta, const T& d, const T& a,
                                   const T& cos_alpha, const T& sin_alpha) {
  Isometry3<T> t = Isometry3<T>::Identity();
  t.linear() << cos_theta, -sin_theta * cos_alpha, sin_theta * sin_alpha,  //
      sin_theta, cos_theta * cos_alpha, -cos_theta * sin_alpha,            //
      T(0), sin_alpha, cos_alpha;
  t.translation() << a * cos_theta, a * sin_theta, d;
  return t;
}

// One standard DH transform Rz(theta) * Tz(d) * Tx(a) * Rx(alpha) [rad, mm]; every parameter may
// be a Jet (e.g. to calibrate DH rows).
template <typename T>
Isometry3<T> DhTransform(const T& theta, const T& d, const T& a, const T& alpha) {
  using std::cos;
  using std::sin;
  return DhTransformFromCosSin<T>(cos(theta), sin(theta), d, a, cos(alpha), sin(alpha));
}

// Every frame base_T_i (i = 0..4) at joint angles q [rad], with the structural alphas exact
// (ArmGeometry).
template <typename T>
LinkFrames<T> ForwardKinematics(const RobotModel& model, const Vector3<T>& q) {
  using std::cos;
  using std::sin;
  const ArmGeometry& g = model.geometry();
  LinkFrames<T> frames;
  frames[0] = Isometry3<T>::Identity();
  frames[1] = Isometry3<T>::Identity();
  frames[1].linear() = g.base_R_1.cast<T>();
  frames[1].translation() = g.base_t_1.cast<T>();
  for (int row = 1; row <= kNumJoints; ++row) {
    const DhRow& dh = model.dh(row);
    const T theta = q[row - 1] + T(g.theta_offset[row - 1]);
    frames[row + 1] =
        frames[row] * DhTransformFromCosSin<T>(cos(theta), sin(theta), T(dh.d), T(dh.a),
                                               T(g.cos_alpha[row]), T(g.sin_alpha[row]));
  }
  return frames;
}

// The tool origin (frame T4) in the base frame at joint angles q [rad], in closed form
// (ArmGeometry); any scalar (doubles, Ceres Jets).
template <typename T>
Vector3<T> ToolPosition(const RobotModel& model, const Vector3<T>& q) {
  using std::cos;
  using std::sin;
  const ArmGeometry& g = model.geometry();
  const T th1 = q[0] + T(g.theta_offset[0]);
  const T th2 = q[1] + T(g.theta_offset[1]);
  const T th23 = th2 + q[2] + T(g.theta_offset[2]);
  // Position in the plane of the two pitch joints, from the shoulder.
  const T u = T(g.a2) * cos(th2) + T(g.a3) * cos(th23);
  const T v = T(g.a2) * sin(th2) + T(g.a3) * sin(th23);
  const T radial = u + T(g.a1);
  const T lateral = T(g.sigma * g.w);
  const Vector3<T> p_1(cos(th1) * radial + sin(th1) * lateral,
                       sin(th1) * radial - cos(th1) * lateral, T(g.sigma) * v + T(g.d1));
  return g.base_R_1.cast<T>() * p_1 + g.base_t_1.cast<T>();
}

}  // namespace pickplace::motion
