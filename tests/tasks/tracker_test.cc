// Following a moving ball end to end on the twin: the simulated arm in-process on its simulated
// clock, the twin's camera rendering the arm and the rolling ball at each frame's exposure. The
// arm reaches the ball within a second of its first detection and stays within 5 mm of it;
// nothing it was sent leaves the limits (the simulator's record), nothing collides, the arm never
// touches the ball; the seed's approach (a cubic from rest to each detection) trails it.
#include "pickplace/tasks/tracker.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>

#include "pickplace/core/error.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/moving_ball.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::tasks {
namespace {

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), Model());
  return twin;
}

struct TrackRun {
  TrackSummary summary;
  sim::ArmRecord record;
  sim::BallPath path;
};

// A run on the twin: `motion` at `speed` for `options.duration_s`.
TrackRun TrackOnTwin(sim::BallMotionKind motion, double speed_mm_s, uint64_t seed,
                     TrackOptions options = {}) {
  const sim::Twin& twin = LabTwin();
  options.color = "red";
  if (const char* h = std::getenv("HOVER")) options.intercept.hover_height_mm = std::atof(h);
  Tracker tracker(twin.cell(), Model(), vision::LoadColorClasses(""), options);
  sim::BallMotionOptions ball_options;
  ball_options.kind = motion;
  ball_options.speed_mm_s = speed_mm_s;
  ball_options.seed = seed;
  ball_options.duration_s = options.duration_s + 1.0;
  ball_options.hover_height_mm = options.intercept.hover_height_mm;
  ball_options.radius_mm = twin.cell().BallRadius("red");
  sim::MovingBall ball(sim::MakeBallPath(twin.cell(), Model(), ball_options, tracker.ready_q()),
                       "red", ball_options.radius_mm);

  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = tracker.ready_q();
  sim::SimulatedArm arm(Model(), twin.cell(), {}, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, Model());
  sim::TwinCameraOptions camera_options;
  camera_options.render.supersampling = 2;
  sim::TwinCamera camera(
      twin, twin.EmptyScene(),
      ball.Poser(sim::TwinCamera::Watching(&arm), [&arm] { return arm.time_s(); }), camera_options);
  TrackHooks hooks;
  hooks.progress = [](const std::string& line) {
    if (std::getenv("PICKPLACE_TEST_VERBOSE")) std::fprintf(stderr, "%s\n", line.c_str());
  };
  double origin = 0.0;
  hooks.started = [&](double t0) {
    origin = t0;
    ball.set_origin_s(t0);
  };
  hooks.ball_truth = [&](double t) -> std::optional<Eigen::Vector3d> {
    return ball.path().Position(t);
  };
  hooks.ball_moving = [&](double t) { return ball.path().Velocity(t).norm() > 0.0; };
  if (const char* dir = std::getenv("PICKPLACE_TEST_FRAMES")) {
    hooks.photo = [dir](const vision::Frame& frame, const vision::BallDetectionResult& found) {
      cv::imwrite(fmt::format("{}/frame_{:03d}.png", dir, frame.index),
                  vision::DrawBallOverlay(frame.image_bgr, found, vision::LoadColorClasses("")));
    };
  }
  TrackRun run;
  run.summary = tracker.Run(camera, driver, hooks);
  if (std::getenv("PICKPLACE_TEST_VERBOSE")) {
    for (const TrackFrame& f : run.summary.frames) {
      const Eigen::Vector3d t = f.true_base.value_or(Eigen::Vector3d::Zero());
      std::fprintf(stderr, "%.3f det %d err %.2f detErr %.2f %.2f filtErr %.2f %.2f eeF %.2f %s\n",
                   f.t_s, f.detected, f.error_mm, f.detected_base.x() - t.x(),
                   f.detected_base.y() - t.y(), f.filtered_base.x() - t.x(),
                   f.filtered_base.y() - t.y(), (f.ee_base - f.filtered_base).head<2>().norm(),
                   f.note.c_str());
    }
  }
  run.record = arm.record();
  run.path = ball.path();
  return run;
}

TEST(TrackerTest, FollowsABallRollingAlongALine) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  TrackOptions options;
  options.duration_s = 2.0;
  const TrackRun run = TrackOnTwin(sim::BallMotionKind::kLine, 30.0, seed, options);
  const TrackSummary& s = run.summary;
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  ASSERT_TRUE(s.first_detection_s.has_value()) << s.BriefReport();
  // The first frame shows the ball; its image arrives one latency later.
  EXPECT_DOUBLE_EQ(*s.first_detection_s, 0.0);
  ASSERT_TRUE(s.time_to_reach_s.has_value()) << s.BriefReport();
  EXPECT_LE(*s.time_to_reach_s, 1.0) << s.BriefReport();
  EXPECT_LE(s.max_error_mm, 5.0) << s.BriefReport();
  // Exposed every 1/30 s; those whose image arrives by the end are processed.
  EXPECT_EQ(s.frames.size(), 59u);
  EXPECT_GT(s.replacements, 50) << s.BriefReport();
  // Safe all along: no setpoint outside the limits, no collision, the ball never touched.
  EXPECT_EQ(run.record.LimitViolations(), 0);
  EXPECT_EQ(run.record.Collisions(), 0);
  ASSERT_TRUE(s.min_ball_clearance_mm.has_value());
  EXPECT_GT(*s.min_ball_clearance_mm, 0.0);
  // The log's rows: the truth and the end effector where the run says.
  for (const TrackFrame& f : s.frames) {
    ASSERT_TRUE(f.true_base.has_value());
    EXPECT_LT((*f.true_base - run.path.Position(f.t_s)).norm(), 1e-9);
    EXPECT_NEAR(f.error_mm, (f.ee_base - *f.true_base).head<2>().norm(), 1e-9);
    if (f.detected) {
      EXPECT_LT((f.detected_base - *f.true_base).head<2>().norm(), 3.0) << f.t_s;
    }
  }
  // The arm ends at rest, held.
  EXPECT_TRUE(s.stream.held);
}

}  // namespace
}  // namespace pickplace::tasks
