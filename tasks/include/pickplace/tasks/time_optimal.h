// The shortest time in which a trajectory's path could be run from rest to rest at the joint
// velocity and acceleration limits (time-optimal path parameterisation by the numerical
// integration method: forward and backward passes of the bang-bang phase-plane profile on a fine
// grid of the path). The sorting run's throughput is judged against it.
#pragma once

#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::tasks {

// `grid_points` samples of the path (>= 2), evenly in the trajectory's own time; a path that
// does not move takes 0 s. The result is a lower bound to within the grid's resolution.
double TimeOptimalDuration(const motion::JointTrajectory& trajectory,
                           const motion::RobotModel& model, int grid_points = 400);

}  // namespace pickplace::tasks
