// The driver's streaming session against the simulated arm (in-process, simulated clock): the
// arm follows a replaced reference, and every replacement that would jump, leave the limits,
// collide, start late or end moving is refused with the reference unchanged.
#include "pickplace/driver/stream_session.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::driver {
namespace {

using motion::JointTrajectory;
using motion::JointVector;

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

// A rest-to-rest cubic from q0 to q1 over duration_s.
JointTrajectory Cubic(const JointVector& q0, const JointVector& q1, double duration_s) {
  motion::TrajectorySegment s;
  s.duration = duration_s;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const double d = q1[j] - q0[j];
    s.c[j][0] = q0[j];
    s.c[j][2] = 3.0 * d / (duration_s * duration_s);
    s.c[j][3] = -2.0 * d / (duration_s * duration_s * duration_s);
  }
  return JointTrajectory({s});
}

struct Rig {
  cell::WorkCell cell = cell::LoadWorkCell("");
  JointVector start = motion::PickPlaceOptions().camera_clear_q;
  sim::SimulatedArm arm;
  sim::InProcessTransport link;
  ArmDriver driver;
  motion::CollisionChecker checker;
  Rig()
      : arm(Model(), cell, {},
            [this] {
              sim::SimulatedArmOptions o;
              o.initial_q = start;
              return o;
            }()),
        link(&arm),
        driver(link, Model()),
        checker(Model(), motion::MakeCollisionWorld(cell)) {}
};

TEST(StreamSessionTest, FollowsReplacementsThatJoinTheReference) {
  Rig rig;
  StreamSession stream(rig.driver, rig.checker);
  ASSERT_TRUE(stream.Start());
  const JointVector a = rig.start + JointVector(-0.3, 0.2, 0.1);
  const JointVector b = rig.start + JointVector(-0.5, 0.1, 0.3);
  ASSERT_TRUE(stream.Replace(Cubic(rig.start, a, 1.0), 0.05).ok());
  ASSERT_TRUE(stream.RunUntil(0.5));
  // Mid-way, replaced from where the reference will be, moving: a cubic Hermite from that state
  // to b at rest (position c0, velocity c1, and the cubic's two remaining coefficients).
  const ReferenceState from = stream.ReferenceAt(stream.reference_time_s() + 0.01);
  EXPECT_GT(from.qd.norm(), 0.1);
  const double T = 1.2;
  motion::TrajectorySegment s;
  s.duration = T;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const double d = b[j] - from.q[j];
    s.c[j][0] = from.q[j];
    s.c[j][1] = from.qd[j];
    s.c[j][2] = (3.0 * d - 2.0 * from.qd[j] * T) / (T * T);
    s.c[j][3] = (-2.0 * d + from.qd[j] * T) / (T * T * T);
  }
  const ReplaceOutcome r = stream.Replace(JointTrajectory({s}), from.t_s);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(stream.RestTimeS(), from.t_s + T, 1e-9);
  ASSERT_TRUE(stream.RunUntil(stream.RestTimeS() + 0.5));
  const ExecutionSummary summary = stream.Stop();
  EXPECT_EQ(summary.status, ExecutionStatus::kSucceeded) << summary.message;
  EXPECT_EQ(stream.replacements(), 2);
  EXPECT_EQ(stream.refusals(), 0);
  // The arm is at b, held, and was never sent a setpoint outside the limits.
  EXPECT_LT((rig.arm.position() - b).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_TRUE(summary.held);
  EXPECT_EQ(rig.arm.record().LimitViolations(), 0);
  EXPECT_EQ(rig.arm.record().Collisions(), 0);
}

TEST(StreamSessionTest, RefusesReplacementsThatWouldJumpLeaveTheLimitsOrCollide) {
  Rig rig;
  StreamSession stream(rig.driver, rig.checker);
  ASSERT_TRUE(stream.Start());
  const JointVector a = rig.start + JointVector(-0.3, 0.2, 0.1);
  const auto expect_refused = [&](const JointTrajectory& t, double start_s, Refusal why) {
    const double rest = stream.RestTimeS();
    const ReferenceState before = stream.ReferenceAt(stream.reference_time_s() + 0.2);
    const ReplaceOutcome r = stream.Replace(t, start_s);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.refusal, why) << r.message;
    EXPECT_FALSE(r.message.empty());
    // The reference is unchanged.
    EXPECT_EQ(stream.RestTimeS(), rest);
    EXPECT_EQ(stream.ReferenceAt(before.t_s).q, before.q);
  };
  // Not where the reference is.
  expect_refused(Cubic(a, rig.start, 1.0), 0.05, Refusal::kStartMismatch);
  // Too fast for the velocity limits.
  expect_refused(Cubic(rig.start, rig.start + JointVector(-1.2, 0.0, 0.0), 0.3), 0.05,
                 Refusal::kOverVelocity);
  // Beyond a joint limit.
  JointVector beyond = rig.start;
  beyond[1] = Model().joint(1).max + 0.2;
  expect_refused(Cubic(rig.start, beyond, 5.0), 0.05, Refusal::kOutsideLimits);
  // Into the cell: the first configuration on a sweep of the shoulder and elbow that the checker
  // finds in collision.
  JointVector into = rig.start;
  bool found = false;
  for (double q2 = Model().joint(1).min; q2 <= Model().joint(1).max && !found; q2 += 0.05) {
    for (double q3 = Model().joint(2).min; q3 <= Model().joint(2).max && !found; q3 += 0.05) {
      into = JointVector(rig.start[0], q2, q3);
      found = rig.checker.Clearance(into).clearance < 0.0;
    }
  }
  ASSERT_TRUE(found);
  expect_refused(Cubic(rig.start, into, 6.0), 0.05, Refusal::kNotCertified);
  // Ending on the move.
  motion::TrajectorySegment moving;
  moving.duration = 0.5;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    moving.c[j][0] = rig.start[j];
    moving.c[j][2] = 0.2;
  }
  expect_refused(JointTrajectory({moving}), 0.05, Refusal::kInvalidInput);
  // Late: before the reference clock.
  ASSERT_TRUE(stream.RunUntil(0.3));
  expect_refused(Cubic(rig.start, a, 1.0), 0.1, Refusal::kStartMismatch);
  EXPECT_EQ(stream.refusals(), 6);
  EXPECT_EQ(stream.replacements(), 0);
  // The arm held still throughout.
  const ExecutionSummary summary = stream.Stop();
  EXPECT_EQ(summary.status, ExecutionStatus::kSucceeded) << summary.message;
  EXPECT_LT((rig.arm.position() - rig.start).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(rig.arm.record().LimitViolations(), 0);
}

TEST(StreamSessionTest, BrakesToRestWithinTheLimits) {
  Rig rig;
  StreamSession stream(rig.driver, rig.checker);
  ASSERT_TRUE(stream.Start());
  const JointVector a = rig.start + JointVector(-0.6, 0.2, 0.2);
  ASSERT_TRUE(stream.Replace(Cubic(rig.start, a, 1.5), 0.05).ok());
  ASSERT_TRUE(stream.RunUntil(0.6));
  const double t = stream.reference_time_s() + 0.01;
  const ReferenceState moving = stream.ReferenceAt(t);
  ASSERT_GT(moving.qd.cwiseAbs().maxCoeff(), 0.1);
  const ReplaceOutcome brake = stream.BrakeToRest(t);
  ASSERT_TRUE(brake.ok()) << brake.message;
  // Stopped well before the cubic's end, short of a, at rest.
  EXPECT_LT(stream.RestTimeS(), 1.55);
  const ReferenceState rest = stream.ReferenceAt(stream.RestTimeS());
  EXPECT_LT(rest.qd.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((rest.q - a).cwiseAbs().maxCoeff(), 0.01);
  ASSERT_TRUE(stream.RunUntil(stream.RestTimeS() + 0.3));
  const ExecutionSummary summary = stream.Stop();
  EXPECT_EQ(summary.status, ExecutionStatus::kSucceeded) << summary.message;
  EXPECT_LT((rig.arm.position() - rest.q).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(rig.arm.record().LimitViolations(), 0);
}

}  // namespace
}  // namespace pickplace::driver
