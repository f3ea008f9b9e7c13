// Time-scaled joint trajectories through waypoints: cubic segments with continuous velocity (as
// the seed's authors chose, start and end velocities under control), one C2 cubic spline
// (continuous acceleration), or quintic segments; no joint exceeds its velocity or acceleration
// limit (RobotModel, scaled by the options), and no joint leaves its position limits.
//
//   TrajectoryOptions options;                         // kCubic, full limits, rest to rest
//   const TrajectorySummary r = MakeTrajectory(model, path.path, options);
//   r.trajectory.duration();                           // [s]
//
// Velocities at interior waypoints: kCubic and kQuintic use PCHIP's (Fritsch & Carlson 1980,
// Fritsch & Butland 1984): zero where the joint turns back, a weighted harmonic mean of the two
// slopes otherwise, so each joint moves monotonically between waypoints and never overshoots
// them; kQuintic also puts zero acceleration at every waypoint. kCubicSpline solves for the
// velocities that make the acceleration continuous (clamped at the ends). A waypoint marked as a
// stop gets zero velocity (and acceleration); a segment between two stops moves all joints with
// one rest-to-rest profile, i.e. exactly along the straight joint-space segment.
//
// Timing: each segment starts at its rest-to-rest minimum duration, segments over a limit are
// stretched until none is (velocities follow from the durations), and as a last resort all
// durations are scaled together (which scales velocity by 1/s and acceleration by 1/s^2).
#pragma once

#include <string>
#include <vector>

#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::motion {

enum class TrajectoryProfile {
  kCubic,        // cubic segments, continuous velocity (PCHIP velocities)
  kCubicSpline,  // C2 cubic spline: continuous velocity and acceleration
  kQuintic,      // quintic segments, continuous velocity and acceleration (zero at waypoints)
};
const char* ToString(TrajectoryProfile profile);  // "cubic", "spline", "quintic"

struct TrajectoryOptions {
  TrajectoryProfile profile = TrajectoryProfile::kCubic;
  double velocity_scale = 1.0;      // fraction of each joint's velocity limit used, (0, 1]
  double acceleration_scale = 1.0;  // fraction of each joint's acceleration limit used, (0, 1]
  JointVector start_velocity = JointVector::Zero();  // [rad/s], within the scaled limits
  JointVector end_velocity = JointVector::Zero();    // [rad/s], within the scaled limits
  // Rounds of stretching over-limit segments before all durations are scaled together.
  int max_timing_iterations = 24;

  bool IsValid(std::string* why) const;
};

enum class TrajectoryTermination {
  kSuccess,
  kLeavesJointLimits,  // a boundary velocity carries a joint past its position limit
  kTimingFailed,       // nonzero boundary velocities that no segment duration can honour
};
const char* ToString(TrajectoryTermination termination);

struct TrajectorySummary {
  TrajectoryTermination termination = TrajectoryTermination::kSuccess;
  std::string message;
  JointTrajectory trajectory;
  // Per waypoint (after dropping repeated ones): whether it was made a stop (given, or added
  // because a segment left the joint limits).
  std::vector<bool> stops;
  std::vector<JointVector> waypoints;  // the waypoints used (repeats dropped)
  int timing_iterations = 0;

  bool ok() const { return termination == TrajectoryTermination::kSuccess; }
};

// Through `waypoints` (at least one; consecutive repeats are dropped). `stops`, if non-empty,
// has one flag per waypoint. Throws pickplace::Error on invalid options, waypoints outside the
// joint limits, or boundary velocities over the limits.
TrajectorySummary MakeTrajectory(const RobotModel& model, const std::vector<JointVector>& waypoints,
                                 const TrajectoryOptions& options,
                                 const std::vector<bool>& stops = {});

// The C2 cubic spline through `knots` at uniform spacing with zero end velocities (the curve
// NloptPlanner optimises), scaled uniformly in time to the limits: the joint-space curve is
// exactly the one given. Uses the options' scales; ignores interpolation and boundary velocities.
TrajectorySummary MakeUniformSplineTrajectory(const RobotModel& model,
                                              const std::vector<JointVector>& knots,
                                              const TrajectoryOptions& options);

// The uniform spline's geometry alone: knot k at parameter k (durations 1), for evaluation and
// collision checks in the spline's own parameter.
JointTrajectory UniformSplineCurve(const std::vector<JointVector>& knots);

}  // namespace pickplace::motion
