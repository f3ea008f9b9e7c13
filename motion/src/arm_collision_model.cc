#include "pickplace/motion/arm_collision_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// The joints that move each body: the column with J1, the upper arm with J1 and J2, the rest
// with all three.
constexpr std::array<int, kNumArmBodies> kDrivingJoints = {1, 2, 3, 3, 3};
// Pitch axes count as perpendicular to J1 and parallel to each other within this (unit vectors).
constexpr double kAxisTolerance = 1e-9;

// Length of DH row r's translation (from frame T(r) to T(r+1)) [mm].
double RowLength(const RobotModel& model, int row) {
  return std::hypot(model.dh(row).a, model.dh(row).d);
}

// The previous frame's origin in frame T(row+1) coordinates: constant, Rx(-alpha) (-a, 0, -d).
Vector3d PreviousOriginInFrame(const RobotModel& model, int row) {
  const DhRow& r = model.dh(row);
  const double c = std::cos(r.alpha);
  const double s = std::sin(r.alpha);
  // Rx(-alpha) applied to (-a, 0, -d).
  return Vector3d(-r.a, -s * r.d, -c * r.d);
}

}  // namespace

const char* ToString(ArmBody body) {
  switch (body) {
    case ArmBody::kColumn:
      return "column";
    case ArmBody::kUpperArm:
      return "upper arm";
    case ArmBody::kForearm:
      return "forearm";
    case ArmBody::kGripper:
      return "gripper";
    case ArmBody::kHeld:
      return "held ball";
  }
  return "?";
}

Shape PosedArm::Body(ArmBody body) const {
  switch (body) {
    case ArmBody::kColumn:
      return column;
    case ArmBody::kUpperArm:
      return upper_arm;
    case ArmBody::kForearm:
      return forearm;
    case ArmBody::kGripper:
      return gripper;
    case ArmBody::kHeld:
      return held;
  }
  return held;
}

Sphere PosedArm::Bound(ArmBody body) const {
  const auto capsule_bound = [](const Capsule& c) {
    return Sphere{0.5 * (c.a + c.b), 0.5 * (c.b - c.a).norm() + c.radius};
  };
  switch (body) {
    case ArmBody::kColumn:
      return capsule_bound(column);
    case ArmBody::kUpperArm:
      return capsule_bound(upper_arm);
    case ArmBody::kForearm:
      return capsule_bound(forearm);
    case ArmBody::kGripper:
      return Sphere{gripper.frame_T_box.translation(), gripper.half_size.norm()};
    case ArmBody::kHeld:
      return held;
  }
  return held;
}

Eigen::Matrix3d PosedArm::PointJacobian(ArmBody body, const Vector3d& p_base) const {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int j = 0; j < kDrivingJoints[static_cast<int>(body)]; ++j) {
    const Isometry3<double>& joint_frame = frames[j + 1];  // joint j turns about T(j+1)'s z
    J.col(j) = joint_frame.linear().col(2).cross(p_base - joint_frame.translation());
  }
  return J;
}

ArmCollisionModel::ArmCollisionModel(const RobotModel& model) : model_(model) {
  const ArmCollisionSpec& c = model_.collision();
  const double l1 = RowLength(model_, 1);
  const double l2 = RowLength(model_, 2);
  const double l3 = RowLength(model_, 3);
  // Bodies rigid in T4 (forearm, gripper, held ball): their farthest point from the elbow origin
  // o3, which sits at a constant place in T4.
  const Vector3d o3 = PreviousOriginInFrame(model_, 3);
  const double forearm_reach = (Vector3d(c.forearm_end, 0, 0) - o3).norm() + c.forearm_radius;
  double gripper_reach = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vector3d sign((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0,
                        (corner & 4) ? 1.0 : -1.0);
    const Vector3d p = c.gripper_center + 0.5 * sign.cwiseProduct(c.gripper_size);
    gripper_reach = std::max(gripper_reach, (p - o3).norm());
  }
  // |p - o_j| <= (chain of row lengths from o_j to the body's reference origin) + reach.
  const auto chain = [&](double reach_from_elbow) {
    return JointVector(l1 + l2 + reach_from_elbow, l2 + reach_from_elbow, reach_from_elbow);
  };
  // The column (T0 .. T2) turns with J1 about T1's z axis. Its points lie at most the farther
  // end's axis distance plus the radius from the axis; on the axis (a1 = 0 and T0 below T1, as on
  // the RBE3001) the capsule is symmetric about it and does not move at all.
  const LinkFrames<double> home = ForwardKinematics<double>(model_, JointVector::Zero());
  const Vector3d p0_in_1 = home[1].inverse().translation();
  const double axis_distance = std::max(p0_in_1.head<2>().norm(), std::abs(model_.dh(1).a));
  sweep_rate_[static_cast<int>(ArmBody::kColumn)] =
      JointVector(axis_distance > 0.0 ? axis_distance + c.column_radius : 0.0, 0.0, 0.0);
  const double upper_reach = l2 + c.upper_arm_radius;
  sweep_rate_[static_cast<int>(ArmBody::kUpperArm)] =
      JointVector(l1 + upper_reach, upper_reach, 0.0);
  sweep_rate_[static_cast<int>(ArmBody::kForearm)] = chain(forearm_reach);
  sweep_rate_[static_cast<int>(ArmBody::kGripper)] = chain(gripper_reach);
  // The held ball's centre is the tool point, l3 from the elbow; its surface is `radius` more.
  sweep_rate_[static_cast<int>(ArmBody::kHeld)] = chain(l3);
  held_rate_per_radius_ = JointVector::Ones();

  // The arm plane at home (a point's distance from it does not change with q: J1 turns the plane
  // with the arm, and J2 and J3 turn points about its normal).
  const Vector3d z1 = home[1].linear().col(2);  // J1 turns about T1's z, J2 about T2's, J3 T3's
  const Vector3d normal = home[2].linear().col(2);
  const bool planar = std::abs(z1.dot(normal)) < kAxisTolerance &&
                      normal.cross(home[3].linear().col(2)).norm() < kAxisTolerance;
  const PosedArm posed = Pose(JointVector::Zero());
  const Vector3d o1 = home[1].translation();
  const auto offset = [&](const Vector3d& p) { return std::abs(normal.dot(p - o1)); };
  const auto capsule_offset = [&](const Capsule& capsule) {
    return std::max(offset(capsule.a), offset(capsule.b)) + capsule.radius;
  };
  const Box& box = posed.gripper;
  const Vector3d box_axes_along_normal = (box.frame_T_box.linear().transpose() * normal).cwiseAbs();
  // The column's base end is fixed in the base frame, so its distance from the plane changes with
  // J1 unless it is on the axis; J1 alone moves it, so it needs none (infinite: the plain sum).
  plane_offset_ = {std::numeric_limits<double>::infinity(), capsule_offset(posed.upper_arm),
                   capsule_offset(posed.forearm),
                   offset(box.frame_T_box.translation()) + box_axes_along_normal.dot(box.half_size),
                   offset(posed.held.center)};
  if (!planar) plane_offset_.fill(std::numeric_limits<double>::infinity());
}

PosedArm ArmCollisionModel::Pose(const JointVector& q, double held_radius) const {
  const ArmCollisionSpec& c = model_.collision();
  PosedArm arm;
  arm.frames = ForwardKinematics(model_, q);
  const LinkFrames<double>& f = arm.frames;
  arm.column = Capsule{f[0].translation(), f[2].translation(), c.column_radius};
  arm.upper_arm = Capsule{f[2].translation(), f[3].translation(), c.upper_arm_radius};
  arm.forearm = Capsule{f[3].translation(), f[kToolFrame] * Vector3d(c.forearm_end, 0.0, 0.0),
                        c.forearm_radius};
  arm.gripper.frame_T_box = f[kToolFrame] * Eigen::Translation3d(c.gripper_center);
  arm.gripper.half_size = 0.5 * c.gripper_size;
  arm.held = Sphere{f[kToolFrame].translation(), std::max(held_radius, 0.0)};
  arm.holding = held_radius > 0.0;
  return arm;
}

double ArmCollisionModel::PlaneOffset(ArmBody body, double held_radius) const {
  const double offset = plane_offset_[static_cast<int>(body)];
  return body == ArmBody::kHeld ? offset + std::max(held_radius, 0.0) : offset;
}

int ArmCollisionModel::SharedJoints(ArmBody body, ArmBody other) const {
  const auto rigid_after = [&](ArmBody b) {
    // The column is rigid in no frame unless J1 does not move it (then it lies on the axis).
    if (b == ArmBody::kColumn) return SweepRate(ArmBody::kColumn)[0] == 0.0 ? 1 : 0;
    return kDrivingJoints[static_cast<int>(b)];
  };
  return std::min(rigid_after(body), rigid_after(other));
}

JointVector ArmCollisionModel::SweepRate(ArmBody body, double held_radius) const {
  JointVector rate = sweep_rate_[static_cast<int>(body)];
  if (body == ArmBody::kHeld) rate += held_radius * held_rate_per_radius_;
  return rate;
}

}  // namespace pickplace::motion
