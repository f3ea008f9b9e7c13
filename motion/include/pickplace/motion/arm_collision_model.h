// The arm as collision volumes: capsules around the column and the two links, a box for the
// gripper housing, and optionally the held ball as a sphere at the tool point, posed at joint
// angles q from the robot file's `collision` section (ArmCollisionSpec).
//
//   const ArmCollisionModel arm(model);
//   const PosedArm posed = arm.Pose(q, /*held_radius=*/10.0);
//   posed.Body(ArmBody::kGripper);               // a Shape in the base frame
//
// SweepRate() bounds how far any point of a body can move per radian of each joint (the radius
// of its circle about that joint's axis, over all configurations), so that a motion whose joints
// change by dq moves no point of the body by more than SweepRate . |dq| [mm]. Conservative
// continuous collision checking rests on that bound (Schwarzer, Saha & Latombe 2005).
// PlaneOffset() tightens it for the RBE3001's yaw-pitch-pitch chain: the pitch joints move every
// point within the arm's vertical plane, while the yaw moves it across that plane except for the
// small part due to its distance from the plane, so the two add up almost at right angles.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>

#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/shape_distance.h"

namespace pickplace::motion {

enum class ArmBody { kColumn, kUpperArm, kForearm, kGripper, kHeld };
inline constexpr int kNumArmBodies = 5;
const char* ToString(ArmBody body);  // "column", "upper arm", "forearm", "gripper", "held ball"

struct PosedArm {
  LinkFrames<double> frames;  // base_T_T0 .. base_T_T4 at q
  Capsule column;             // T0 .. T2
  Capsule upper_arm;          // T2 .. T3
  Capsule forearm;            // T3 .. forearm end
  Box gripper;                // the housing
  Sphere held;                // the held ball (radius 0 when nothing is held)
  bool holding = false;

  Shape Body(ArmBody body) const;
  // The body's bounding sphere, cheaper than BoundingSphere(Body(body)).
  Sphere Bound(ArmBody body) const;
  // Jacobian of a point rigidly attached to `body` (currently at p_base) with respect to q:
  // column j = z_j x (p - o_j) for the joints that move the body [mm/rad].
  Eigen::Matrix3d PointJacobian(ArmBody body, const Eigen::Vector3d& p_base) const;
};

class ArmCollisionModel {
 public:
  explicit ArmCollisionModel(const RobotModel& model);

  // The bodies at q [rad]; `held_radius` [mm] > 0 adds a held ball at the tool point.
  PosedArm Pose(const JointVector& q, double held_radius = 0.0) const;

  // Upper bound on how fast any point of `body` moves per radian of joint j [mm/rad]; the held
  // ball's is for a ball of radius `held_radius` [mm].
  JointVector SweepRate(ArmBody body, double held_radius = 0.0) const;

  // Upper bound on the distance of any point of `body` from the arm plane, the plane through the
  // J1 axis normal to the pitch axes [mm]; the same at every configuration. Infinite for the
  // column (J1 alone moves it), and for every body when the pitch axes are not parallel to each
  // other and perpendicular to J1 (no such plane exists).
  // A point at most lever_j from joint j's axis and `offset` from the plane, at joint speeds w,
  // has speed
  //   |v|^2 <= (|w1| lever1)^2 + 2 |w1| offset P + P^2,   P = |w2| lever2 + |w3| lever3,
  // against (|w1| lever1 + P)^2 by the triangle inequality: J2 and J3 move it within its plane
  // parallel to the arm plane, and J1 moves it across, plus along by |w1| times its offset.
  double PlaneOffset(ArmBody body, double held_radius = 0.0) const;

  // How many of the leading joints (J1 .. Jk) move `body` and `other` as one rigid pair, so that
  // their distance depends only on the later joints: both bodies are rigid in the frame after
  // joint k, or (the column) symmetric about J1's axis, which then turns the other body about
  // it without changing their distance. The upper arm and what J3 carries share J1 and J2; the
  // column on the J1 axis (as on the RBE3001) shares J1 with every other body; off the axis it
  // shares none. A pair's distance changes over a motion by at most the two bodies' sweeps over
  // the later joints' travel (the motion check's arm-arm bound).
  int SharedJoints(ArmBody body, ArmBody other) const;

  // How far a point can move over a straight joint-space motion whose joints travel `travel`
  // [rad] (absolute), when `lever` bounds its distances from the three joint axes along the
  // motion [mm] (SweepRate, or tighter configuration-dependent bounds) and `plane_offset` its
  // distance from the arm plane (PlaneOffset) [mm]: the smaller of the triangle inequality's sum
  // and the bound above.
  // Inline: the motion check calls it for every body and piece.
  static double SweepLength(const JointVector& lever, const JointVector& travel,
                            double plane_offset) {
    const double yaw = lever[0] * travel[0];
    const double pitch = lever[1] * travel[1] + lever[2] * travel[2];
    if (!std::isfinite(plane_offset)) return yaw + pitch;
    return std::min(yaw + pitch,
                    std::sqrt(yaw * yaw + pitch * pitch + 2.0 * plane_offset * travel[0] * pitch));
  }

  const RobotModel& robot() const { return model_; }
  const ArmCollisionSpec& spec() const { return model_.collision(); }

 private:
  RobotModel model_;
  std::array<JointVector, kNumArmBodies> sweep_rate_;
  std::array<double, kNumArmBodies> plane_offset_{};        // [mm], the held ball's for radius 0
  JointVector held_rate_per_radius_ = JointVector::Zero();  // d(rate)/d(radius) of the held ball
};

}  // namespace pickplace::motion
