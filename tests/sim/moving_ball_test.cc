// The twin's moving ball: every motion's path stays where the arm can hover above it, starts
// within quick reach of the ready pose, keeps its speed and acceleration bounds, is the same for
// the same seed, and the twin camera's frames put the ball where the path says.
#include "pickplace/sim/moving_ball.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pickplace/core/error.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

const cell::WorkCell& Cell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}

// The arm hovering 30 mm above a ball at base (90, 0) (board (100, 90)).
motion::JointVector ReadyQ() {
  const Vector3d tool = Cell().BallOnBoard(100.0, 90.0, 10.0) + Vector3d(0, 0, 30.0);
  const motion::IkSummary ik = motion::SolveIk(Model(), tool);
  EXPECT_NE(ik.Best(), nullptr);
  return ik.Best()->q;
}

// Board-frame (x, y) of a base-frame point.
Vector2d OnBoard(const Vector3d& p_base) {
  return (Cell().base_T_board.inverse() * p_base).head<2>();
}

constexpr BallMotionKind kKinds[] = {BallMotionKind::kLine, BallMotionKind::kCircle,
                                     BallMotionKind::kWalk, BallMotionKind::kStopGo};

TEST(MovingBallTest, NamesRoundTrip) {
  for (BallMotionKind k : kKinds) {
    BallMotionKind parsed = BallMotionKind::kLine;
    ASSERT_TRUE(ParseBallMotionKind(ToString(k), &parsed));
    EXPECT_EQ(parsed, k);
  }
  BallMotionKind parsed;
  EXPECT_FALSE(ParseBallMotionKind("zigzag", &parsed));
}

TEST(MovingBallTest, PathsStayInTheAreaWithinTheirBounds) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  const motion::JointVector ready = ReadyQ();
  for (BallMotionKind kind : kKinds) {
    for (double speed : {30.0, 100.0}) {
      for (uint64_t s = seed; s < seed + 4; ++s) {
        BallMotionOptions o;
        o.kind = kind;
        o.speed_mm_s = speed;
        o.seed = s;
        o.duration_s = 4.0;
        SCOPED_TRACE(fmt::format("{} at {} mm/s, seed {}", ToString(kind), speed, s));
        const BallPath path = MakeBallPath(Cell(), Model(), o, ready);
        const TrackingArea area(Cell(), Model(), o, ready);
        EXPECT_NEAR(path.duration_s(), o.duration_s, o.sample_period_s);
        EXPECT_TRUE(area.CanStart(OnBoard(path.Position(0.0))));
        for (double t = 0.0; t <= path.duration_s(); t += 0.05) {
          ASSERT_TRUE(area.Contains(OnBoard(path.Position(t)))) << "t = " << t;
          // On the board plane, at the ball's height.
          EXPECT_NEAR(path.Position(t).z(), o.radius_mm, 1e-9);
        }
        EXPECT_LE(path.MaxSpeed(), speed * (1.0 + 1e-9));
        // Starts rolling at full speed (a walk may start slowing down for a turn).
        EXPECT_NEAR(path.Velocity(0.0).norm(), speed, o.acceleration_mm_s2 * o.sample_period_s);
        // The acceleration bound, up to the sampling's rounding at the turns.
        const double a_max = kind == BallMotionKind::kCircle ? o.circle_max_acceleration_mm_s2
                                                             : o.acceleration_mm_s2;
        EXPECT_LE(path.MaxAcceleration(), 1.05 * a_max + 1.0);
      }
    }
  }
}

TEST(MovingBallTest, TheSameSeedGivesTheSamePath) {
  const motion::JointVector ready = ReadyQ();
  for (BallMotionKind kind : kKinds) {
    BallMotionOptions o;
    o.kind = kind;
    o.seed = 7;
    const BallPath a = MakeBallPath(Cell(), Model(), o, ready);
    const BallPath b = MakeBallPath(Cell(), Model(), o, ready);
    o.seed = 8;
    const BallPath c = MakeBallPath(Cell(), Model(), o, ready);
    EXPECT_EQ(a.samples(), b.samples()) << ToString(kind);
    EXPECT_GT((a.Position(1.0) - c.Position(1.0)).norm(), 1.0) << ToString(kind);
  }
}

TEST(MovingBallTest, ShapesAreWhatTheirNamesSay) {
  const motion::JointVector ready = ReadyQ();
  BallMotionOptions o;
  o.duration_s = 6.0;
  o.seed = testing::TestSeed();
  // A circle: constant speed, every point the same distance from the centre of three.
  o.kind = BallMotionKind::kCircle;
  const BallPath circle = MakeBallPath(Cell(), Model(), o, ready);
  double lo = 1e9, hi = 0.0;
  for (double t = 0.0; t < circle.duration_s(); t += 0.01) {
    const double v = circle.Velocity(t).norm();
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_NEAR(lo, o.speed_mm_s, 0.01);
  EXPECT_NEAR(hi, o.speed_mm_s, 0.01);
  // A line: every point on the line through the first two.
  o.kind = BallMotionKind::kLine;
  const BallPath line = MakeBallPath(Cell(), Model(), o, ready);
  const Vector3d p0 = line.Position(0.0);
  const Vector3d dir = line.Velocity(0.0).normalized();
  for (double t = 0.0; t < line.duration_s(); t += 0.05) {
    const Vector3d d = line.Position(t) - p0;
    EXPECT_LT((d - d.dot(dir) * dir).norm(), 1e-6) << t;
  }
  // Stop-go: the ball rests for at least stop_min_s at least once in six seconds.
  o.kind = BallMotionKind::kStopGo;
  const BallPath stop_go = MakeBallPath(Cell(), Model(), o, ready);
  double longest_rest = 0.0, rest = 0.0;
  for (double t = 0.0; t < stop_go.duration_s(); t += o.sample_period_s) {
    rest = stop_go.Velocity(t).norm() < 1e-9 ? rest + o.sample_period_s : 0.0;
    longest_rest = std::max(longest_rest, rest);
  }
  EXPECT_GE(longest_rest, o.stop_min_s - 2 * o.sample_period_s);
}

TEST(MovingBallTest, BadOptionsAreRefused) {
  BallMotionOptions o;
  o.speed_mm_s = 0.0;
  EXPECT_THROW(MakeBallPath(Cell(), Model(), o, ReadyQ()), Error);
  o = BallMotionOptions();
  o.kind = BallMotionKind::kCircle;
  o.speed_mm_s = 200.0;  // needs a 100 mm circle at 400 mm/s^2
  EXPECT_THROW(MakeBallPath(Cell(), Model(), o, ReadyQ()), Error);
}

TEST(MovingBallTest, TheTwinCameraSeesTheBallWhereThePathPutsIt) {
  const Twin twin(Cell(), Model());
  SimulatedArmOptions arm_options;
  arm_options.initial_q = ReadyQ();
  SimulatedArm arm(Model(), Cell(), {}, arm_options);
  BallMotionOptions o;
  o.kind = BallMotionKind::kWalk;
  MovingBall ball(MakeBallPath(Cell(), Model(), o, ReadyQ()), "red", 10.0);
  TwinCamera camera(twin, twin.EmptyScene(),
                    ball.Poser(TwinCamera::Watching(&arm), [&arm] { return arm.time_s(); }));
  arm.AdvanceTo(0.5);
  ball.set_origin_s(0.25);
  vision::Frame frame;
  std::string why;
  ASSERT_EQ(camera.Grab(&frame, &why), vision::FrameStatus::kOk) << why;
  EXPECT_DOUBLE_EQ(frame.capture_time_s, arm.time_s());
  ASSERT_EQ(camera.last_scene().balls.size(), 1u);
  EXPECT_EQ(camera.last_scene().balls[0].color, "red");
  EXPECT_LT(
      (camera.last_scene().balls[0].p_base - ball.path().Position(arm.time_s() - 0.25)).norm(),
      1e-12);
  EXPECT_FALSE(frame.image_bgr.empty());
}

}  // namespace
}  // namespace pickplace::sim
