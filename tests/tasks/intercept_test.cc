// Reaching a moving ball: from random moving arm states to random rolling balls, the trajectory
// starts at the arm's state, arrives above where the ball is at that time, with its velocity,
// keeps every joint within its velocity and acceleration limits, and is nearly the fastest cubic.
#include "pickplace/tasks/intercept.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/jacobian.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::tasks {
namespace {

using motion::JointVector;

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

TEST(InterceptTest, FastestHermiteKeepsTheLimitsAndIsNearlyTheFastest) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const JointVector vmax = JointVector::Constant(1.5), amax = JointVector::Constant(6.0);
  for (int i = 0; i < 200; ++i) {
    const JointVector q0 = JointVector(u(rng), u(rng), u(rng));
    const JointVector q1 = JointVector(u(rng), u(rng), u(rng));
    const JointVector v0 = 1.4 * JointVector(u(rng), u(rng), u(rng));
    const JointVector v1 = 1.4 * JointVector(u(rng), u(rng), u(rng));
    double T = 0.0;
    ASSERT_TRUE(FastestHermiteDuration(q0, v0, q1, v1, vmax, amax, 0.01, 10.0, &T)) << i;
    const motion::JointTrajectory fast({HermiteSegment(q0, v0, q1, v1, T)});
    const motion::TrajectoryPeaks peaks = fast.Peaks();
    EXPECT_LE(peaks.velocity.maxCoeff(), 1.5 * (1 + 1e-6)) << i;
    EXPECT_LE(peaks.acceleration.maxCoeff(), 6.0 * (1 + 1e-6)) << i;
    EXPECT_LT((fast.End() - q1).norm(), 1e-9);
    EXPECT_LT((fast.Sample(T).qd - v1).norm(), 1e-9);
    // 5 % shorter breaks a limit (unless the search's lower end was reached).
    if (T > 0.011) {
      const motion::JointTrajectory faster({HermiteSegment(q0, v0, q1, v1, 0.95 * T)});
      const motion::TrajectoryPeaks p = faster.Peaks();
      EXPECT_TRUE(p.velocity.maxCoeff() > 1.5 || p.acceleration.maxCoeff() > 6.0) << i;
    }
  }
}

TEST(InterceptTest, ArrivesAboveTheMovingBallWithItsVelocityWithinTheLimits) {
  std::mt19937_64 rng(testing::TestSeed() + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const motion::RobotModel& model = Model();
  const InterceptOptions options;
  int planned = 0;
  for (int i = 0; i < 200; ++i) {
    // A ball on the board in front of the arm, rolling at up to 100 mm/s.
    BallState ball;
    ball.t_s = 1.0;
    ball.p_base = Eigen::Vector3d(130.0 + 30.0 * u(rng), 50.0 * u(rng), 10.0);
    ball.velocity_base = Eigen::Vector3d(70.0 * u(rng), 70.0 * u(rng), 0.0);  // up to 100 mm/s
    // The arm somewhere above the board, moving.
    ArmMotionState arm;
    arm.t_s = 1.0 + 0.02 * u(rng);
    const motion::IkSummary ik = motion::SolveIk(
        model, Eigen::Vector3d(140.0 + 30.0 * u(rng), 50.0 * u(rng), 60.0 + 20.0 * u(rng)));
    ASSERT_NE(ik.Best(), nullptr);
    arm.q = ik.Best()->q;
    arm.qd = 0.5 * JointVector(u(rng), u(rng), u(rng));
    const InterceptPlan plan = PlanIntercept(model, arm, ball, options);
    // A ball that stays within reach for the next two seconds must be reached.
    bool stays = true;
    for (double dt = 0.0; dt <= 2.0; dt += 0.05) {
      const Eigen::Vector3d p = ball.p_base + dt * ball.velocity_base;
      stays &= motion::SolveIk(model, p + Eigen::Vector3d(0, 0, options.hover_height_mm)).Best() !=
               nullptr;
    }
    if (stays) {
      EXPECT_TRUE(plan.ok()) << i << ": " << plan.message;
    }
    if (!plan.ok()) continue;
    ++planned;
    const motion::JointTrajectory& t = plan.trajectory;
    EXPECT_LT((t.Start() - arm.q).norm(), 1e-12) << i;
    EXPECT_LT((t.Sample(0.0).qd - arm.qd).norm(), 1e-12) << i;
    // Above the ball when it gets there.
    const double arrive = arm.t_s + plan.reach_s;
    const Eigen::Vector3d ball_then = ball.p_base + (arrive - ball.t_s) * ball.velocity_base;
    const Eigen::Vector3d tool = motion::ToolPosition(model, t.Position(plan.reach_s));
    EXPECT_LT((tool - ball_then - Eigen::Vector3d(0, 0, options.hover_height_mm)).norm(), 0.1) << i;
    // Moving with it, unless a joint would have to pass its velocity limit to do so.
    const motion::TrajectorySample at = t.Sample(plan.reach_s);
    const Eigen::Vector3d tool_v = motion::GeometricJacobian(model, at.q).topRows<3>() * at.qd;
    const JointVector needed = motion::InverseVelocity(model, at.q, ball.velocity_base).q_dot;
    bool clamped = false;
    for (int j = 0; j < motion::kNumJoints; ++j) {
      clamped |= std::abs(needed[j]) > 0.8 * options.limit_scale * model.joint(j).max_velocity;
    }
    if (!clamped) {
      EXPECT_LT((tool_v - ball.velocity_base).norm(), 1.0) << i;
    }
    // Within the scaled limits.
    const motion::TrajectoryPeaks peaks = t.Peaks();
    for (int j = 0; j < motion::kNumJoints; ++j) {
      EXPECT_LE(peaks.velocity[j], options.limit_scale * model.joint(j).max_velocity * (1 + 1e-6));
      EXPECT_LE(peaks.acceleration[j],
                options.limit_scale * model.joint(j).max_acceleration * (1 + 1e-6));
    }
  }
  EXPECT_GT(planned, 150);
}

TEST(InterceptTest, ABallOutOfReachIsReported) {
  ArmMotionState arm;
  BallState ball;
  ball.p_base = Eigen::Vector3d(500.0, 0.0, 10.0);
  const InterceptPlan plan = PlanIntercept(Model(), arm, ball);
  EXPECT_EQ(plan.termination, InterceptTermination::kUnreachable);
  EXPECT_FALSE(plan.message.empty());
}

}  // namespace
}  // namespace pickplace::tasks
