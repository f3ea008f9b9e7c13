// Reaching a moving ball: a trajectory that starts from the arm's current position and velocity
// (not from rest), arrives above where the ball will be when it gets there, with the ball's
// velocity, and keeps following it a little longer, within the joint velocity and acceleration
// limits.
//
//   const InterceptPlan plan = PlanIntercept(model, now, ball, options);
//   if (plan.ok()) stream.Replace(plan.trajectory);   // certified by the driver before sending
//
// Each joint runs a cubic Hermite from (q0, qd0) to (q1, qd1), all joints over one duration, the
// shortest for which every joint's exact velocity and acceleration peaks stay within the scaled
// limits; q1 comes from the analytic IK of the predicted ball (nearest branch) and qd1 from the
// inverse velocity kinematics of the ball's velocity there. The target moves with the arrival
// time, so the earliest arrival that fits is searched directly. Then a segment at constant
// joint velocity qd1 follows the ball until the next retarget.
#pragma once

#include <Eigen/Core>
#include <string>

#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::tasks {

struct InterceptOptions {
  // The tool point hovers this far above the ball's centre [mm].
  double hover_height_mm = 30.0;
  // Fraction of the robot file's velocity and acceleration limits a retarget may use, (0, 1].
  double limit_scale = 0.9;
  // After arriving, the trajectory keeps moving with the ball for this long [s] (it is replaced
  // at the next frame, so this only matters when frames are missed).
  double follow_s = 0.3;
  // Durations searched for the fastest cubic: from min_duration_s up to max_duration_s [s].
  double min_duration_s = 0.02;
  double max_duration_s = 5.0;

  bool IsValid(std::string* why) const;
};

// The ball as the filter predicts it: position and velocity at time t_s, on the board plane, and
// the rate its heading turns at (a ball rolling round a curve keeps its speed and turns).
struct BallState {
  double t_s = 0.0;                                         // [s]
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();         // centre [mm]
  Eigen::Vector3d velocity_base = Eigen::Vector3d::Zero();  // [mm/s], z = 0 on the board
  double turn_rate_rad_s = 0.0;  // counter-clockwise about the base's z [rad/s]

  // Where the ball is at `t` [s] under constant speed and turn rate [mm].
  Eigen::Vector3d PositionAt(double t) const;
  // Its velocity at `t` [mm/s].
  Eigen::Vector3d VelocityAt(double t) const;
};

// The arm's commanded state at the time the new trajectory starts.
struct ArmMotionState {
  double t_s = 0.0;                                      // [s]
  motion::JointVector q = motion::JointVector::Zero();   // [rad]
  motion::JointVector qd = motion::JointVector::Zero();  // [rad/s]
};

enum class InterceptTermination {
  kSuccess,
  kUnreachable,  // no IK solution within the limits above the predicted ball
  kNoTiming,     // no duration up to max_duration_s keeps the limits (or the follow leaves them)
};
const char* ToString(InterceptTermination termination);

struct InterceptPlan {
  InterceptTermination termination = InterceptTermination::kSuccess;
  std::string message;
  motion::JointTrajectory trajectory;  // starts at the arm's state; reach, then follow
  double reach_s = 0.0;                // duration of the reaching part [s]
  Eigen::Vector3d tool_target_base = Eigen::Vector3d::Zero();  // where it arrives [mm]
  bool ok() const { return termination == InterceptTermination::kSuccess; }
};

InterceptPlan PlanIntercept(const motion::RobotModel& model, const ArmMotionState& arm,
                            const BallState& ball, const InterceptOptions& options = {});

// The per-joint cubic Hermite from (q0, v0) to (q1, v1) over `duration_s`, as one segment.
motion::TrajectorySegment HermiteSegment(const motion::JointVector& q0,
                                         const motion::JointVector& v0,
                                         const motion::JointVector& q1,
                                         const motion::JointVector& v1, double duration_s);
// The shortest duration in [min_s, max_s] for which HermiteSegment stays within |qd| <= vmax and
// |qdd| <= amax on every joint (searched to 0.1 ms); false when none does.
bool FastestHermiteDuration(const motion::JointVector& q0, const motion::JointVector& v0,
                            const motion::JointVector& q1, const motion::JointVector& v1,
                            const motion::JointVector& vmax, const motion::JointVector& amax,
                            double min_s, double max_s, double* duration_s);

}  // namespace pickplace::tasks
