// From a planned path to a trajectory the arm can run: timed to the limits (trajectory
// generation), then checked continuously against the world, the final word on validity.
//
//   const MotionSummary m = PlanMotion(*planner, *checker, request, TrajectoryOptions(),
//                                     Deadline(0.05));
//   if (m.ok()) Run(m.trajectory); else spdlog::warn("{}", m.message);
//
// A timed trajectory through a linear path deviates from the straight segments between the
// waypoints (that is what makes it smooth). Where that deviation collides, the waypoints at the
// ends of the offending segment become stops, so the segment is run exactly along the checked
// straight line, and the check is repeated: the result is always as smooth as the world allows.
#pragma once

#include <string>

#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/trajectory.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::motion {

enum class MotionTermination {
  kSuccess,
  kPlanningFailed,    // the planner found no path (plan.termination says why)
  kTimingFailed,      // trajectory generation failed (message says why)
  kFinalCheckFailed,  // the timed trajectory collides even with every waypoint a stop
};
const char* ToString(MotionTermination termination);

struct MotionSummary {
  MotionTermination termination = MotionTermination::kSuccess;
  std::string message;
  PlanSummary plan;
  JointTrajectory trajectory;
  int stops_added = 0;         // waypoints made stops so the trajectory stays collision free
  double timing_time_s = 0.0;  // trajectory generation and the final checks

  bool ok() const { return termination == MotionTermination::kSuccess; }
};

// Whether a trajectory stays collision free for its whole duration (continuous check with the
// exact speed bounds of its polynomials) and within the joint limits. `last_valid` (may be null)
// receives the end of the certified prefix [s].
bool IsTrajectoryValid(const CollisionChecker& checker, const JointTrajectory& trajectory,
                       double* last_valid = nullptr);

// For failure messages: the first configuration after `from_s` [s] along the trajectory that is
// not valid (sampled a tenth of a degree apart), described with its time, e.g. "gripper vs
// obstacle 'shelf': clearance -1.20 mm (distance 1.80 mm) at t = 0.840 s"; when the samples
// miss it (a graze between them), the closest one.
std::string DescribeFirstCollision(const CollisionChecker& checker,
                                   const JointTrajectory& trajectory, double from_s);

// Times an already planned path (see the header comment) and checks it.
MotionSummary TimePath(const CollisionChecker& checker, const PlanSummary& plan,
                       const TrajectoryOptions& options);

// Plans with `planner` (already Setup() on `checker`), then TimePath().
MotionSummary PlanMotion(Planner& planner, const CollisionChecker& checker,
                         const PlanningRequest& request, const TrajectoryOptions& options,
                         const Deadline& deadline);

}  // namespace pickplace::motion
