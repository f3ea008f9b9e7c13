// Following a moving ball end to end on the twin: the simulated arm in-process on its simulated
// clock, the twin's camera rendering the arm and the rolling ball at each frame's exposure. The
// arm reaches the ball within a second of its first detection and stays within 5 mm of it;
// nothing it was sent leaves the limits (the simulator's record), nothing collides, the arm never
// touches the ball; the seed's approach (a cubic from rest to each detection) trails it.
#include "pickplace/tasks/tracker.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <utility>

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

// What the twin's camera does to one frame's ball: shows it, hides it (a missed detection), or
// shows it kFalseOffsetMm off (a false detection where the ball is not).
enum class FrameFault { kNone, kMissed, kFalse };
constexpr double kFalseOffsetMm = 30.0;
// The runs track for this long [s]: the ball is reached within 1 s and followed after that.
constexpr double kRunS = 1.8;
// The goal: within this of the ball, horizontally, from the reach on [mm] ...
constexpr double kFollowMm = 5.0;
// ... reached within this of the first detection [s].
constexpr double kReachS = 1.0;
// Missed and false detections move the arm by less than this from its path without them [mm].
constexpr double kMaxDeviationMm = 2.0;
// Frames that may go without a plan at the start (see ReachesAndFollowsTheBall).
constexpr int kUnplannedFrames = 5;

struct TrackRun {
  TrackSummary summary;
  sim::ArmRecord record;
  sim::BallPath path;
};

// A run on the twin: the ball's `motion` at `speed_mm_s` for `options.duration_s`; `faults` (may
// be empty) says what the camera does to each frame's ball, by frame index.
TrackRun TrackOnTwin(sim::BallMotionKind motion, double speed_mm_s, uint64_t seed,
                     TrackOptions options = {},
                     const std::function<FrameFault(int frame)>& faults = {}) {
  const sim::Twin& twin = LabTwin();
  options.color = "red";
  Tracker tracker(twin.cell(), Model(), vision::LoadColorClasses(""), options);
  sim::BallMotionOptions ball_options;
  ball_options.kind = motion;
  ball_options.speed_mm_s = speed_mm_s;
  ball_options.seed = seed;
  ball_options.duration_s = options.duration_s + 1.0;
  ball_options.hover_height_mm = options.intercept.hover_height_mm;
  ball_options.radius_mm = tracker.ball_radius_mm();
  sim::MovingBall ball(sim::MakeBallPath(twin.cell(), Model(), ball_options, tracker.ready_q()),
                       "red", ball_options.radius_mm);

  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = tracker.ready_q();
  sim::SimulatedArm arm(Model(), twin.cell(), {}, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, Model());
  sim::TwinCamera::Poser poser =
      ball.Poser(sim::TwinCamera::Watching(&arm), [&arm] { return arm.time_s(); });
  int frame = 0;
  if (faults) {
    poser = [inner = std::move(poser), &faults, &frame](sim::Scene* scene, double* time_s,
                                                        std::string* why) {
      if (!inner(scene, time_s, why)) return false;
      const FrameFault fault = faults(frame++);
      if (fault == FrameFault::kMissed) scene->balls.clear();
      if (fault == FrameFault::kFalse) scene->balls[0].p_base.x() += kFalseOffsetMm;
      return true;
    };
  }
  sim::TwinCameraOptions camera_options;
  camera_options.render.supersampling = 1;
  sim::TwinCamera camera(twin, twin.EmptyScene(), std::move(poser), camera_options);
  TrackHooks hooks;
  hooks.progress = [](const std::string& line) {
    if (std::getenv("PICKPLACE_TEST_VERBOSE")) std::fprintf(stderr, "%s\n", line.c_str());
  };
  hooks.started = [&](double t0) { ball.set_origin_s(t0); };
  hooks.ball_truth = [&](double t) -> std::optional<Eigen::Vector3d> {
    return ball.path().Position(t);
  };
  hooks.ball_moving = [&](double t) { return ball.path().Velocity(t).norm() > 0.0; };
  TrackRun run;
  run.summary = tracker.Run(camera, driver, hooks);
  run.record = arm.record();
  run.path = ball.path();
  return run;
}

// The intercept's run of `motion` at 50 mm/s for kRunS with the default options and no faults,
// made once per motion and seed (the runs are deterministic: the simulated clock, seeded
// camera noise) and shared by the tests that need it.
const TrackRun& CleanRun(sim::BallMotionKind motion, uint64_t seed) {
  static std::map<std::pair<sim::BallMotionKind, uint64_t>, TrackRun> runs;
  auto it = runs.find({motion, seed});
  if (it == runs.end()) {
    TrackOptions options;
    options.duration_s = kRunS;
    it = runs.emplace(std::make_pair(motion, seed), TrackOnTwin(motion, 50.0, seed, options)).first;
  }
  return it->second;
}

// Safe all along: no setpoint outside the limits, no collision, the ball never touched; the
// arm at rest and held at the end.
void ExpectSafe(const TrackRun& run) {
  EXPECT_EQ(run.record.LimitViolations(), 0);
  EXPECT_EQ(run.record.Collisions(), 0);
  ASSERT_TRUE(run.summary.min_ball_clearance_mm.has_value());
  EXPECT_GT(*run.summary.min_ball_clearance_mm, 0.0);
  EXPECT_TRUE(run.summary.stream.held);
}

class TrackerMotionTest : public ::testing::TestWithParam<sim::BallMotionKind> {};

// Each motion at the goal's 50 mm/s, its path seeded: reached within 1 s of the first
// detection, within 5 mm from then on, every frame's figures the twin's truth.
TEST_P(TrackerMotionTest, ReachesAndFollowsTheBall) {
  const uint64_t seed = testing::TestSeed() + static_cast<uint64_t>(GetParam());
  SCOPED_TRACE(fmt::format("{} seed {}", sim::ToString(GetParam()), seed));
  TrackOptions options;
  options.duration_s = kRunS;
  const TrackRun& run = CleanRun(GetParam(), seed);
  const TrackSummary& s = run.summary;
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  ASSERT_TRUE(s.first_detection_s.has_value()) << s.BriefReport();
  // The first frame shows the ball; its image arrives one latency later.
  EXPECT_DOUBLE_EQ(*s.first_detection_s, 0.0);
  ASSERT_TRUE(s.time_to_reach_s.has_value()) << s.BriefReport();
  EXPECT_LE(*s.time_to_reach_s, kReachS) << s.BriefReport();
  EXPECT_LE(s.max_error_mm, kFollowMm) << s.BriefReport();
  EXPECT_LE(s.rms_error_mm, s.max_error_mm);
  // Exposed every 1/30 s; those whose image arrives by the end are processed.
  const int expected_frames =
      static_cast<int>(std::floor((kRunS - options.latency_s) * options.rate_hz + 1e-9)) + 1;
  EXPECT_EQ(static_cast<int>(s.frames.size()), expected_frames);
  EXPECT_EQ(s.detections, expected_frames);
  // A retarget for nearly every frame (the first few may find no intercept within reach while
  // the filter's velocity is still uncertain, or be refused by the driver as too close to the
  // arm's own links: the previous trajectory then goes on).
  EXPECT_GE(s.replacements + s.refusals, expected_frames - kUnplannedFrames) << s.BriefReport();
  EXPECT_GE(s.replacements, expected_frames / 2) << s.BriefReport();
  ExpectSafe(run);
  // The log's rows: the truth and the end effector where the run says.
  for (const TrackFrame& f : s.frames) {
    ASSERT_TRUE(f.true_base.has_value());
    EXPECT_LT((*f.true_base - run.path.Position(f.t_s)).norm(), 1e-9);
    EXPECT_NEAR(f.error_mm, (f.ee_base - *f.true_base).head<2>().norm(), 1e-9);
    ASSERT_TRUE(f.detected) << f.t_s;
    EXPECT_LT((f.detected_base - *f.true_base).head<2>().norm(), 3.0) << f.t_s;
  }
}

INSTANTIATE_TEST_SUITE_P(Motions, TrackerMotionTest,
                         ::testing::Values(sim::BallMotionKind::kLine, sim::BallMotionKind::kCircle,
                                           sim::BallMotionKind::kWalk,
                                           sim::BallMotionKind::kStopGo),
                         [](const ::testing::TestParamInfo<sim::BallMotionKind>& info) {
                           std::string name = sim::ToString(info.param);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

// Missed frames and a false detection while following: the filter coasts through the misses
// and gates the false one out, so the arm goes on as it would have without them (the same run
// without the faults, frame by frame) and stays within 5 mm of the ball.
TEST(TrackerTest, MissedAndFalseDetectionsDoNotJerkTheArm) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  TrackOptions options;
  options.duration_s = kRunS;
  // After the reach (frame 30 is at 1 s): two frames missed, then one showing the ball 30 mm
  // off, then another missed.
  const auto faults = [](int frame) {
    if (frame == 33 || frame == 34 || frame == 40) return FrameFault::kMissed;
    if (frame == 37) return FrameFault::kFalse;
    return FrameFault::kNone;
  };
  const TrackRun& clean = CleanRun(sim::BallMotionKind::kLine, seed);
  const TrackRun faulty = TrackOnTwin(sim::BallMotionKind::kLine, 50.0, seed, options, faults);
  const TrackSummary& s = faulty.summary;
  ASSERT_TRUE(s.ok()) << s.BriefReport();
  ASSERT_TRUE(clean.summary.reached_s.has_value()) << clean.summary.BriefReport();
  ASSERT_LT(*clean.summary.reached_s, 1.0) << clean.summary.BriefReport();
  ASSERT_EQ(s.frames.size(), clean.summary.frames.size());
  // The faults happened: no detection in the missed frames, the false one seen where it was
  // put and gated out.
  for (int k : {33, 34, 40}) {
    EXPECT_FALSE(s.frames[k].detected) << k;
    EXPECT_EQ(s.frames[k].note, "no detection") << k;
  }
  const TrackFrame& wrong = s.frames[37];
  ASSERT_TRUE(wrong.detected);
  EXPECT_NEAR((wrong.detected_base - *wrong.true_base).head<2>().norm(), kFalseOffsetMm, 3.0);
  EXPECT_EQ(wrong.note, fmt::format("detection {}", ToString(FilterUpdate::kRejected)));
  EXPECT_EQ(s.detections, clean.summary.detections - 3);
  // The arm as without the faults: a few tenths of a mm apart where the misses let the
  // estimate coast (the false ball let in would have pulled it by up to 30 mm).
  double deviation = 0.0;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    deviation = std::max(deviation,
                         (s.frames[k].ee_base - clean.summary.frames[k].ee_base).head<2>().norm());
  }
  EXPECT_LT(deviation, kMaxDeviationMm);
  EXPECT_LE(s.max_error_mm, kFollowMm) << s.BriefReport();
  ExpectSafe(faulty);
}

// The seed's approach, a cubic from rest to each detection, trails a moving ball: it may come
// near the ball once it stops, but it is further from it than the intercept over the run.
TEST(TrackerTest, TheSeedsCubicTrailsTheIntercept) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  TrackOptions options;
  options.duration_s = kRunS;
  const TrackRun& intercept = CleanRun(sim::BallMotionKind::kLine, seed);
  options.strategy = TrackStrategy::kSeedCubic;
  const TrackRun cubic = TrackOnTwin(sim::BallMotionKind::kLine, 50.0, seed, options);
  ASSERT_TRUE(cubic.summary.ok()) << cubic.summary.BriefReport();
  EXPECT_EQ(cubic.summary.strategy, TrackStrategy::kSeedCubic);
  // Its retargets wait for the arm to come to rest: fewer than the frames.
  EXPECT_LT(cubic.summary.replacements, static_cast<int>(cubic.summary.frames.size()) / 2);
  // Over the last half second, the cubic is further from the ball than the intercept.
  const auto late_rms = [](const TrackSummary& s) {
    double sum = 0.0;
    int n = 0;
    for (const TrackFrame& f : s.frames) {
      if (f.t_s < kRunS - 0.5 || !std::isfinite(f.error_mm)) continue;
      sum += f.error_mm * f.error_mm;
      ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : std::nan("");
  };
  EXPECT_GT(late_rms(cubic.summary), 2.0 * late_rms(intercept.summary));
  ExpectSafe(cubic);
}

}  // namespace
}  // namespace pickplace::tasks
