// Straight lines of the tool point (the vertical approach to a ball or a bin and the retreat) as
// joint trajectories, from rest to rest.
//
//   const LineSummary down = StraightLine(model, q_above, p_ball, LineOptions());
//   if (down.ok()) program.Append(down.trajectory);   // the tool stays within 0.05 mm of the line
//
// The tool moves along p(t) = p_start + s(t) (p_end - p_start) with s the cubic rest-to-rest
// profile 3 tau^2 - 2 tau^3. Knots at equal steps of tau get their joint angles from the
// analytic IK (on q_start's base and elbow branch) and their joint velocities from inverse
// velocity kinematics (qd = J^-1 pdot); cubic Hermite segments join them. The knots are doubled
// until the forward kinematics of the joint trajectory, sampled densely, stays within the
// tolerance of the line. The whole construction scales with the duration (the joint path is
// fixed), so the duration is the one that puts the busiest joint exactly at its velocity or
// acceleration limit.
#pragma once

#include <Eigen/Core>
#include <string>

#include "pickplace/motion/jacobian.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::motion {

struct LineOptions {
  // Largest distance of the tool point from the line [mm] at the check samples.
  double tolerance_mm = 0.05;
  int initial_intervals = 4;        // knot intervals to start with
  int max_intervals = 512;          // give up beyond this many
  int samples_per_interval = 16;    // forward-kinematics checks per knot interval
  double velocity_scale = 1.0;      // fraction of the joint velocity limits, (0, 1]
  double acceleration_scale = 1.0;  // fraction of the joint acceleration limits, (0, 1]
  // Consecutive knots further apart than this in some joint mean the IK branch flipped [rad].
  double max_knot_step_rad = 0.5;
  IvkOptions ivk;

  bool IsValid(std::string* why) const;
};

enum class LineTermination {
  kSuccess,
  kUnreachable,      // part of the line is out of reach
  kOutsideLimits,    // part of the line needs joint angles outside the limits on this branch
  kBranchChange,     // the line crosses a singularity: the joints would jump
  kToleranceNotMet,  // max_intervals knot intervals still leave the line by more than allowed
};
const char* ToString(LineTermination termination);

struct LineSummary {
  LineTermination termination = LineTermination::kSuccess;
  std::string message;
  JointTrajectory trajectory;
  JointVector q_end = JointVector::Zero();  // [rad] where the trajectory ends
  double max_deviation_mm = 0.0;            // largest distance from the line at the checks [mm]
  int intervals = 0;                        // knot intervals used

  bool ok() const { return termination == LineTermination::kSuccess; }
};

// The tool point from FK(q_start) to p_end [mm, base frame] in a straight line. A zero-length
// line gives an empty trajectory. Throws pickplace::Error on invalid options or a q_start outside
// the joint limits.
LineSummary StraightLine(const RobotModel& model, const JointVector& q_start,
                         const Eigen::Vector3d& p_end, const LineOptions& options = LineOptions());

}  // namespace pickplace::motion
