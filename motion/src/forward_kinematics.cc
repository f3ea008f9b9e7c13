#include "pickplace/motion/forward_kinematics.h"

#include "internal/arm_trig.h"
#include "internal/multiversion.h"

namespace pickplace::motion {

PICKPLACE_MULTIVERSIONED
Eigen::Vector3d ToolPosition(const RobotModel& model, const JointVector& q) {
  const ArmGeometry& g = model.geometry();
  const internal::ArmTrig t = internal::ComputeArmTrig(g, q);
  return ToolPositionFromCosSin<double>(g, t.c1, t.s1, t.c2, t.s2, t.c23, t.s23);
}

LinkFrames<double> ForwardKinematics(const RobotModel& model, const JointVector& q) {
  const ArmGeometry& g = model.geometry();
  internal::Double2 sin12, cos12, sin3, cos3;
  internal::FastSinCos(internal::Double2{q[0] + g.theta_offset[0], q[1] + g.theta_offset[1]},
                       &sin12, &cos12);
  const double th3 = q[2] + g.theta_offset[2];
  internal::FastSinCos(internal::Double2{th3, th3}, &sin3, &cos3);
  return ForwardKinematicsFromCosSin<double>(model, {cos12[0], cos12[1], cos3[0]},
                                             {sin12[0], sin12[1], sin3[0]});
}

}  // namespace pickplace::motion
