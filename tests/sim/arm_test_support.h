// Shared by the simulated arm's tests: the lab arm and cell, degrees, trajectories through
// waypoints, and the driver run in-process against a simulated arm.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/units.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/trajectory_generation.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/simulated_arm.h"

namespace pickplace::sim::testing {

inline const motion::RobotModel& Robot() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

inline const cell::WorkCell& Cell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}

inline const motion::CollisionChecker& CellChecker() {
  static const motion::CollisionChecker checker(Robot(), motion::MakeCollisionWorld(Cell()));
  return checker;
}

inline JointVector Deg(double a, double b, double c) {
  return JointVector(DegToRad(a), DegToRad(b), DegToRad(c));
}

inline double ToDeg(double rad) { return RadToDeg(rad); }

// A cubic trajectory at the full limits through `waypoints`.
inline motion::JointTrajectory Through(const std::vector<JointVector>& waypoints) {
  const motion::TrajectorySummary r =
      motion::MakeTrajectory(Robot(), waypoints, motion::TrajectoryOptions());
  EXPECT_TRUE(r.ok()) << r.message;
  return r.trajectory;
}

// A simulated arm in the lab cell with an in-process link and a driver on it.
struct InProcessRig {
  explicit InProcessRig(SimulatedArmOptions arm_options = {}, std::vector<Ball> balls = {},
                        driver::DriverOptions driver_options = {}, InProcessOptions link = {})
      : arm(Robot(), Cell(), std::move(balls), std::move(arm_options)),
        transport(&arm, link),
        driver(transport, Robot(), driver_options) {}

  SimulatedArm arm;
  InProcessTransport transport;
  driver::ArmDriver driver;
};

}  // namespace pickplace::sim::testing
