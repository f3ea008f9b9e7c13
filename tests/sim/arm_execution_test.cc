// The driver against the simulated arm, in-process on the simulated clock: trajectories followed
// within the goal, faults (stall, collision with an obstacle the planner did not know, lost
// packets, silence) caught and stopped in time as the arm's own record shows, and nothing outside
// the limits ever reaching the arm. Time is the simulation's, so the checks are deterministic.
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.h"
#include "arm_test_support.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::sim {
namespace {

using driver::ExecutionStatus;
using driver::FaultKind;
using testing::Deg;
using testing::InProcessRig;
using testing::Through;
using testing::ToDeg;

// The goals of the driver's tests [deg, s].
constexpr double kRmsGoalDeg = 0.5;
constexpr double kDetectionGoalS = 0.1;

// Over the board and back out, every joint moving (2.5 s at the limits).
motion::JointTrajectory Sweep() {
  return Through({Deg(0, 0, 0), Deg(-50, 40, -30), Deg(-20, 60, 20), Deg(30, 20, -10)});
}

// The first hold (a duration-0 setpoint) the arm received at or after t_s, or -1.
double HoldTime(const ArmRecord& record, double t_s) {
  for (const SetpointEvent& e : record.setpoints) {
    if (e.t_s >= t_s && e.duration_s == 0.0) return e.t_s;
  }
  return -1.0;
}

TEST(ArmExecutionTest, FollowsATrajectoryWithinHalfADegreeRms) {
  for (const double rate : {200.0, 500.0}) {
    SCOPED_TRACE(rate);
    driver::DriverOptions options;
    options.control_rate_hz = rate;
    InProcessRig rig({}, {}, options);
    const motion::JointTrajectory trajectory = Sweep();
    const driver::ExecutionSummary s = rig.driver.Execute(trajectory, testing::CellChecker());
    ASSERT_TRUE(s.ok()) << s.BriefReport();
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(ToDeg(s.rms_error[j]), kRmsGoalDeg) << "joint " << j;
      // The servo lags at speed: the error is real, not zero.
      EXPECT_GT(ToDeg(s.max_error[j]), 0.05) << "joint " << j;
    }
    // Settled at the goal, within the time the monitor allows.
    EXPECT_LT((rig.arm.position() - trajectory.End()).cwiseAbs().maxCoeff(),
              rig.driver.options().monitor.goal_tolerance_rad.maxCoeff());
    EXPECT_GE(s.elapsed_s, trajectory.duration());
    EXPECT_LT(s.elapsed_s, trajectory.duration() + 0.5);
    EXPECT_EQ(rig.arm.record().LimitViolations(), 0);
    EXPECT_EQ(rig.arm.record().Collisions(), 0);
    EXPECT_NEAR(s.cycles, s.elapsed_s * rate, 2);
  }
}

// The same path at half the speed (every segment stretched twice in time): twice the control
// cycles, and not one allocation more.
TEST(ArmExecutionTest, TheControlLoopDoesNotAllocate) {
  const motion::JointTrajectory fast = Sweep();
  std::vector<motion::TrajectorySegment> stretched = fast.segments();
  constexpr double kStretch = 2.0;
  for (motion::TrajectorySegment& seg : stretched) {
    seg.t0 *= kStretch;
    seg.duration *= kStretch;
    for (auto& c : seg.c) {
      for (int i = 0; i <= motion::kMaxPolynomialDegree; ++i) c[i] /= std::pow(kStretch, i);
    }
  }
  const motion::JointTrajectory slow(stretched);
  long allocations[2] = {0, 0};
  int cycles[2] = {0, 0};
  const motion::CollisionChecker& checker = testing::CellChecker();
  {
    InProcessRig warm_up;  // first-use initialisation anywhere below is not the loop's
    ASSERT_TRUE(warm_up.driver.Execute(fast, checker).ok());
  }
  for (int run = 0; run < 2; ++run) {
    InProcessRig rig;
    const long before = pickplace::testing::AllocationCount();
    const driver::ExecutionSummary s = rig.driver.Execute(run == 0 ? fast : slow, checker);
    allocations[run] = pickplace::testing::AllocationCount() - before;
    cycles[run] = s.cycles;
    ASSERT_TRUE(s.ok()) << s.BriefReport();
  }
  EXPECT_GT(cycles[1], 1.8 * cycles[0]);
  EXPECT_EQ(allocations[1], allocations[0]);
  // The counter does count.
  const long before = pickplace::testing::AllocationCount();
  const std::vector<double> one(cycles[0]);
  EXPECT_EQ(pickplace::testing::AllocationCount() - before, one.empty() ? 0 : 1);
}

TEST(ArmExecutionTest, AStalledJointIsCaughtWithin100Ms) {
  SimulatedArmOptions arm;
  arm.stall_joint = 1;  // J2
  arm.stall_after_s = 1.0;
  InProcessRig rig(arm);
  const driver::ExecutionSummary s = rig.driver.Execute(Sweep(), testing::CellChecker());
  ASSERT_EQ(s.status, ExecutionStatus::kFaulted) << s.BriefReport();
  EXPECT_TRUE(s.fault.kind == FaultKind::kStall || s.fault.kind == FaultKind::kPathTolerance)
      << s.message;
  EXPECT_EQ(s.fault.joint, 1) << s.message;
  EXPECT_TRUE(s.held);
  const ArmRecord& record = rig.arm.record();
  ASSERT_GT(record.stall_start_s, 0.0);
  const double hold = HoldTime(record, record.stall_start_s);
  ASSERT_GT(hold, 0.0);
  EXPECT_LT(hold - record.stall_start_s, kDetectionGoalS) << s.message;
  // After the hold the other joints stop where they were measured.
  const JointVector q_hold = rig.arm.position();
  rig.arm.AdvanceTo(rig.arm.time_s() + 0.5);
  EXPECT_LT((rig.arm.position() - q_hold).cwiseAbs().maxCoeff(), DegToRad(1.0));
  EXPECT_EQ(record.LimitViolations(), 0);
}

TEST(ArmExecutionTest, AnUnknownObstacleStopsTheArmWithin100Ms) {
  // A ball-sized body the planner does not know, where the tool passes at several points of the
  // sweep.
  const motion::JointTrajectory trajectory = Sweep();
  for (const double fraction : {0.2, 0.5, 0.8}) {
    SCOPED_TRACE(fraction);
    SimulatedArmOptions arm;
    const Eigen::Vector3d p = motion::ToolPosition(
        testing::Robot(), trajectory.Position(fraction * trajectory.duration()));
    arm.obstacles.push_back({p, 15.0});
    InProcessRig rig(arm);
    const driver::ExecutionSummary s = rig.driver.Execute(trajectory, testing::CellChecker());
    ASSERT_EQ(s.status, ExecutionStatus::kFaulted) << s.BriefReport();
    EXPECT_TRUE(s.fault.kind == FaultKind::kStall || s.fault.kind == FaultKind::kPathTolerance)
        << s.message;
    EXPECT_TRUE(s.held);
    const ArmRecord& record = rig.arm.record();
    ASSERT_GE(record.Collisions(), 1);
    const ContactEvent& hit = record.contacts.front();
    EXPECT_EQ(hit.object, "injected obstacle 0");
    EXPECT_TRUE(hit.blocking);
    const double hold = HoldTime(record, hit.start_s);
    ASSERT_GT(hold, 0.0);
    EXPECT_LT(hold - hit.start_s, kDetectionGoalS) << s.message;
    // Held: the arm comes to rest at the hold, or against the body short of it (it overran the
    // measured position while stopping and cannot slide back through the body); it is never
    // pushed into the body.
    rig.arm.AdvanceTo(rig.arm.time_s() + 0.5);
    EXPECT_LT(rig.arm.velocity().cwiseAbs().maxCoeff(), DegToRad(0.1));
    EXPECT_LT((rig.arm.position() - s.hold_position).cwiseAbs().maxCoeff(), DegToRad(1.5));
    for (const ContactEvent& c : record.contacts) EXPECT_GT(c.min_distance_mm, -0.5) << c.object;
    EXPECT_EQ(record.LimitViolations(), 0);
  }
}

TEST(ArmExecutionTest, LostPacketsCompleteOrFaultCleanly) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  int completed = 0;
  constexpr int kRuns = 6;
  for (int run = 0; run < kRuns; ++run) {
    InProcessOptions link;
    link.drop_probability = 0.05;
    link.seed = seed + run;
    InProcessRig rig({}, {}, {}, link);
    const driver::ExecutionSummary s = rig.driver.Execute(Sweep(), testing::CellChecker());
    EXPECT_GT(rig.transport.dropped(), 0);
    if (s.ok()) {
      ++completed;
      for (int j = 0; j < 3; ++j) EXPECT_LT(ToDeg(s.rms_error[j]), kRmsGoalDeg);
      EXPECT_GT(s.replies_missed, 0);
    } else {
      EXPECT_EQ(s.status, ExecutionStatus::kFaulted);
      EXPECT_NE(s.fault.kind, FaultKind::kNone);
      EXPECT_FALSE(s.message.empty());
    }
    EXPECT_EQ(rig.arm.record().LimitViolations(), 0);
    EXPECT_EQ(rig.arm.record().Collisions(), 0);
  }
  // 5 % is a nuisance, not a failure: most runs finish.
  EXPECT_GE(completed, kRuns - 1);
}

TEST(ArmExecutionTest, SilenceIsAWatchdogFaultWithNothingSent) {
  InProcessOptions link;
  link.drop_probability = 1.0;
  InProcessRig rig({}, {}, {}, link);
  const driver::ExecutionSummary s = rig.driver.Execute(Sweep(), testing::CellChecker());
  EXPECT_EQ(s.status, ExecutionStatus::kFaulted);
  EXPECT_EQ(s.fault.kind, FaultKind::kWatchdog) << s.message;
  EXPECT_TRUE(rig.arm.record().setpoints.empty());
  EXPECT_NEAR(rig.arm.time_s(), rig.driver.options().monitor.watchdog_s, 0.02);
}

TEST(ArmExecutionTest, RefusalsNeverReachTheArm) {
  InProcessRig rig;
  // Out of the limits, through the board, and not from where the arm is.
  const motion::JointTrajectory through_board = Through({Deg(0, 0, 0), Deg(0, 100, 60)});
  const motion::JointTrajectory elsewhere = Through({Deg(20, 0, 0), Deg(30, 10, 0)});
  EXPECT_EQ(rig.driver.Execute(through_board, testing::CellChecker()).refusal,
            driver::Refusal::kNotCertified);
  EXPECT_EQ(rig.driver.Execute(elsewhere, testing::CellChecker()).refusal,
            driver::Refusal::kStartMismatch);
  EXPECT_EQ(rig.driver.MoveTo(Deg(0, 0, 80), testing::CellChecker()).refusal,
            driver::Refusal::kOutsideLimits);
  EXPECT_TRUE(rig.arm.record().setpoints.empty());
  EXPECT_GT(rig.arm.record().packets, 0);  // the driver did read the arm's state
}

TEST(ArmExecutionTest, MovesGoWhereTheyAreSent) {
  InProcessRig rig;
  const JointVector target = Deg(-40, 30, -20);
  const driver::ExecutionSummary move = rig.driver.MoveTo(target, testing::CellChecker());
  ASSERT_TRUE(move.ok()) << move.BriefReport();
  EXPECT_LT((rig.arm.position() - target).cwiseAbs().maxCoeff(), DegToRad(0.5));
  ASSERT_EQ(rig.arm.record().setpoints.size(), 1u);
  EXPECT_EQ(rig.arm.record().setpoints[0].mode, driver::SetpointMode::kSinusoidal);
  for (int j = 0; j < 3; ++j) EXPECT_LT(ToDeg(move.rms_error[j]), kRmsGoalDeg);
  const driver::ExecutionSummary home = rig.driver.Home(testing::CellChecker());
  ASSERT_TRUE(home.ok()) << home.BriefReport();
  EXPECT_LT(rig.arm.position().cwiseAbs().maxCoeff(), DegToRad(0.5));
  driver::ArmState state;
  ASSERT_TRUE(rig.driver.ReadVelocities(&state).ok());
  EXPECT_LT(state.velocity.cwiseAbs().maxCoeff(), DegToRad(5.0));  // at rest, up to noise
}

// Runs a primitive's steps: moves certified under `grasps` (one per step: the grasp state the
// step was planned in), gripper steps as gripper commands held for the step's time.
void RunProgram(driver::ArmDriver& driver, const motion::CollisionChecker& checker,
                const motion::MotionProgram& program,
                const std::vector<motion::GraspState>& grasps) {
  ASSERT_EQ(program.steps.size(), grasps.size());
  for (size_t i = 0; i < program.steps.size(); ++i) {
    const motion::MotionStep& step = program.steps[i];
    SCOPED_TRACE(step.label);
    driver::ExecutionSummary s;
    if (step.kind == motion::StepKind::kMove) {
      motion::CollisionChecker in_step(checker);
      in_step.set_grasp(grasps[i]);
      s = driver.Execute(step.trajectory, in_step);
    } else {
      s = driver.SetGripper(step.gripper_command, step.trajectory.duration());
    }
    ASSERT_TRUE(s.ok()) << s.BriefReport();
  }
}

TEST(ArmExecutionTest, PicksABallAndDropsItInItsBin) {
  constexpr double kRadius = 10.0;
  const cell::WorkCell& cell = testing::Cell();
  const Eigen::Vector3d p_ball = cell.BallOnBoard(100.0, 75.0, kRadius);
  motion::CollisionWorld world = motion::MakeCollisionWorld(cell);
  const int ball = world.AddBall("ball 0 (red)", p_ball, kRadius);
  auto checker = std::make_shared<motion::CollisionChecker>(testing::Robot(), world);
  motion::PickPlacePlanner primitives(checker, motion::MakePlanner(motion::PlannerKind::kBoth));

  SimulatedArmOptions arm;
  arm.initial_q = primitives.options().camera_clear_q;
  InProcessRig rig(arm, {Ball{"red", kRadius, p_ball, false}});

  const motion::CollisionChecker before_pick(*checker);
  const motion::PrimitiveSummary pick = primitives.Pick(arm.initial_q, ball, kRadius);
  ASSERT_TRUE(pick.ok()) << pick.message;
  const motion::GraspState free, exempt{ball, 0.0}, carrying{ball, kRadius};
  RunProgram(rig.driver, before_pick, pick.program, {free, free, exempt, exempt, exempt});
  ASSERT_EQ(rig.arm.held_ball(), 0);
  EXPECT_TRUE(rig.arm.balls()[0].in_gripper);

  const Eigen::Vector3d drop = cell::BinDropPoint(cell, *cell.FindBin("red"), kRadius, 20.0);
  const motion::CollisionChecker before_place(*checker);
  const motion::PrimitiveSummary place = primitives.Place(pick.program.final_q, drop);
  ASSERT_TRUE(place.ok()) << place.message;
  motion::CollisionChecker after_place(before_place);
  after_place.SetObjectActive(ball, false);
  // The retreat runs with the ball gone from the board (certified against that world).
  motion::MotionProgram to_release = place.program;
  to_release.steps.pop_back();
  RunProgram(rig.driver, before_place, to_release, {carrying, carrying, carrying});
  const motion::MotionStep& retreat = place.program.steps.back();
  const driver::ExecutionSummary last = rig.driver.Execute(retreat.trajectory, after_place);
  ASSERT_TRUE(last.ok()) << last.BriefReport();

  const ArmRecord& record = rig.arm.record();
  ASSERT_EQ(record.balls.size(), 2u);
  EXPECT_EQ(record.balls[0].kind, BallEventKind::kGrasped);
  EXPECT_EQ(record.balls[1].kind, BallEventKind::kReleased);
  EXPECT_EQ(record.balls[1].where, "bin red");
  EXPECT_EQ(rig.arm.held_ball(), -1);
  const cell::Bin& bin = *cell.FindBin("red");
  const Eigen::Vector3d rest = rig.arm.balls()[0].p_base;
  EXPECT_LT((rest.head<2>() - bin.center_mm).cwiseAbs().maxCoeff(),
            0.5 * bin.size_mm.x() - bin.wall_mm - kRadius + 1e-9);
  EXPECT_NEAR(rest.z(), cell.table_z_mm + bin.wall_mm + kRadius, 1e-9);
  EXPECT_EQ(record.Collisions(), 0);
  EXPECT_EQ(record.LimitViolations(), 0);
  EXPECT_EQ(record.gripper.size(), 3u);  // open, close, open
}

}  // namespace
}  // namespace pickplace::sim
