// Trajectory generation (cubic, C2 spline, quintic), time scaling to the joint limits, the exact
// peaks and ranges, reversal and sampling.
#include "pickplace/motion/trajectory.h"

#include <gtest/gtest.h>

#include <array>

#include <cmath>
#include <random>
#include <vector>

#include "pickplace/core/error.h"
#include "pickplace/motion/trajectory_generation.h"
#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using testing::Deg;
using testing::RandomWithinLimits;

// Continuity of q and qd at the knots, and waypoints met: polynomial evaluation rounding [rad].
constexpr double kExact = 1e-9;
// Limits may be reached, not exceeded, up to rounding (relative).
constexpr double kLimitSlack = 1e-7;
// Random paths per test and their waypoint counts.
constexpr int kRandomPaths = 300;
constexpr int kMaxWaypoints = 7;

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

std::vector<JointVector> RandomPath(std::mt19937_64& rng) {
  const int n = std::uniform_int_distribution<int>(2, kMaxWaypoints)(rng);
  std::vector<JointVector> path;
  for (int i = 0; i < n; ++i) path.push_back(RandomWithinLimits(Model(), rng));
  return path;
}

// One sample of a segment at local time tau.
TrajectorySample At(const TrajectorySegment& s, double tau) {
  TrajectorySample out;
  s.Evaluate(tau, &out);
  return out;
}

void ExpectNear(const JointVector& a, const JointVector& b, double tol, const std::string& what) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol)
      << what << ": " << a.transpose() << " vs " << b.transpose();
}

// Peaks and position range within the (scaled) limits.
void ExpectWithinLimits(const JointTrajectory& t, double velocity_scale = 1.0,
                        double acceleration_scale = 1.0) {
  const TrajectoryPeaks peaks = t.Peaks();
  JointVector lo, hi;
  t.PositionRange(&lo, &hi);
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& spec = Model().joint(j);
    EXPECT_LE(peaks.velocity[j], spec.max_velocity * velocity_scale * (1 + kLimitSlack)) << j;
    EXPECT_LE(peaks.acceleration[j], spec.max_acceleration * acceleration_scale * (1 + kLimitSlack))
        << j;
    EXPECT_GE(lo[j], spec.min - kExact) << j;
    EXPECT_LE(hi[j], spec.max + kExact) << j;
  }
}

class InterpolationTest : public ::testing::TestWithParam<TrajectoryProfile> {};

TEST_P(InterpolationTest, MeetsWaypointsWithContinuousVelocityWithinLimits) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed);
  int smooth_knots = 0;  // interior knots that are not stops (where C2 is asserted)
  for (int c = 0; c < kRandomPaths; ++c) {
    const std::vector<JointVector> path = RandomPath(rng);
    TrajectoryOptions options;
    options.profile = GetParam();
    const TrajectorySummary r = MakeTrajectory(Model(), path, options);
    ASSERT_TRUE(r.ok()) << r.message;
    const std::vector<TrajectorySegment>& segs = r.trajectory.segments();
    ASSERT_EQ(segs.size() + 1, path.size());
    ExpectNear(r.trajectory.Start(), path.front(), kExact, "start");
    ExpectNear(r.trajectory.End(), path.back(), kExact, "end");
    ExpectNear(At(segs.front(), 0.0).qd, JointVector::Zero(), kExact, "start velocity");
    ExpectNear(At(segs.back(), segs.back().duration).qd, JointVector::Zero(), kExact,
               "end velocity");
    for (size_t k = 0; k + 1 < segs.size(); ++k) {
      const TrajectorySample end = At(segs[k], segs[k].duration);
      const TrajectorySample next = At(segs[k + 1], 0.0);
      ExpectNear(end.q, path[k + 1], kExact, "waypoint");
      ExpectNear(next.q, path[k + 1], kExact, "waypoint");
      // Velocities are O(1) rad/s; relative rounding of the polynomial sums.
      ExpectNear(end.qd, next.qd, 1e-8, "velocity continuity");
      // A stop (added where a spline would overshoot a joint limit) ends one C2 run.
      smooth_knots += !r.stops[k + 1];
      if (GetParam() != TrajectoryProfile::kCubic && !r.stops[k + 1]) {
        const double scale = std::max(1.0, next.qdd.cwiseAbs().maxCoeff());
        ExpectNear(end.qdd, next.qdd, 1e-7 * scale, "acceleration continuity");
      }
      if (GetParam() == TrajectoryProfile::kQuintic) {
        ExpectNear(next.qdd, JointVector::Zero(), 1e-7, "quintic: zero acceleration at waypoints");
      }
    }
    ExpectWithinLimits(r.trajectory);
  }
  EXPECT_GT(smooth_knots, kRandomPaths / 2);
}

TEST_P(InterpolationTest, ScaledLimitsAndBoundaryVelocitiesAreHonoured) {
  const uint64_t seed = pickplace::testing::TestSeed() + 1;
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  int checked = 0;
  for (int c = 0; c < kRandomPaths; ++c) {
    std::vector<JointVector> path = RandomPath(rng);
    TrajectoryOptions options;
    options.profile = GetParam();
    options.velocity_scale = 0.5;
    options.acceleration_scale = 0.25;
    // Boundary velocities within the scaled limits (0.3 of 0.785 rad/s).
    options.start_velocity = JointVector(u(rng), u(rng), u(rng));
    options.end_velocity = JointVector(u(rng), u(rng), u(rng));
    const TrajectorySummary r = MakeTrajectory(Model(), path, options);
    if (!r.ok()) {
      // Only a boundary velocity that pushes a joint out of its limits may fail.
      EXPECT_EQ(r.termination, TrajectoryTermination::kLeavesJointLimits) << r.message;
      continue;
    }
    ++checked;
    const auto& segs = r.trajectory.segments();
    ExpectNear(At(segs.front(), 0.0).qd, options.start_velocity, kExact, "start velocity");
    ExpectNear(At(segs.back(), segs.back().duration).qd, options.end_velocity, kExact,
               "end velocity");
    ExpectWithinLimits(r.trajectory, options.velocity_scale, options.acceleration_scale);
  }
  EXPECT_GT(checked, kRandomPaths / 2);
}

INSTANTIATE_TEST_SUITE_P(AllModes, InterpolationTest,
                         ::testing::Values(TrajectoryProfile::kCubic,
                                           TrajectoryProfile::kCubicSpline,
                                           TrajectoryProfile::kQuintic),
                         [](const auto& info) { return std::string(ToString(info.param)); });

TEST(TrajectoryGenerationTest, RestToRestDurationKnownAnswer) {
  // One joint moves 90 deg; v = 90 deg/s, a = 360 deg/s^2. Cubic: peak velocity 1.5 d / T and
  // peak acceleration 6 d / T^2, so T = max(1.5 * 1 s, sqrt(6 * 0.25 s^2)) = 1.5 s. Quintic:
  // T = max(1.875 s, sqrt(5.7735 * 0.25) s) = 1.875 s.
  const std::vector<JointVector> path = {Deg(0, 0, 0), Deg(90, 0, 0)};
  TrajectoryOptions options;
  EXPECT_NEAR(MakeTrajectory(Model(), path, options).trajectory.duration(), 1.5, 1e-9);
  options.profile = TrajectoryProfile::kQuintic;
  EXPECT_NEAR(MakeTrajectory(Model(), path, options).trajectory.duration(), 1.875, 1e-9);
  // A short move is acceleration-bound: d = 9 deg, T = sqrt(6 * 9 / 360) s.
  options.profile = TrajectoryProfile::kCubic;
  const TrajectorySummary r = MakeTrajectory(Model(), {Deg(0, 0, 0), Deg(0, 9, 0)}, options);
  EXPECT_NEAR(r.trajectory.duration(), std::sqrt(6.0 * 9.0 / 360.0), 1e-9);
  EXPECT_NEAR(r.trajectory.Peaks().acceleration[1], Model().joint(1).max_acceleration, 1e-6);
}

TEST(TrajectoryGenerationTest, TimeScalingIsTight) {
  // Stretched only as far as needed: some joint reaches one of its limits on every path.
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 2);
  for (int c = 0; c < kRandomPaths; ++c) {
    const TrajectorySummary r = MakeTrajectory(Model(), RandomPath(rng), TrajectoryOptions());
    ASSERT_TRUE(r.ok());
    const TrajectoryPeaks peaks = r.trajectory.Peaks();
    double best = 0.0;
    for (int j = 0; j < kNumJoints; ++j) {
      best = std::max({best, peaks.velocity[j] / Model().joint(j).max_velocity,
                       peaks.acceleration[j] / Model().joint(j).max_acceleration});
    }
    EXPECT_GT(best, 0.99);
  }
}

TEST(TrajectoryGenerationTest, StopsRunAlongTheStraightJointSegment) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 3);
  for (int c = 0; c < 50; ++c) {
    const std::vector<JointVector> path = {RandomWithinLimits(Model(), rng),
                                           RandomWithinLimits(Model(), rng),
                                           RandomWithinLimits(Model(), rng)};
    for (TrajectoryProfile mode : {TrajectoryProfile::kCubic, TrajectoryProfile::kCubicSpline,
                                   TrajectoryProfile::kQuintic}) {
      TrajectoryOptions options;
      options.profile = mode;
      const TrajectorySummary r = MakeTrajectory(Model(), path, options, {false, true, false});
      ASSERT_TRUE(r.ok());
      for (int k = 0; k < 2; ++k) {
        const TrajectorySegment& s = r.trajectory.segments()[k];
        const JointVector d = (path[k + 1] - path[k]).normalized();
        for (int i = 1; i < 20; ++i) {
          const JointVector off = s.Position(s.duration * i / 20.0) - path[k];
          EXPECT_LE((off - off.dot(d) * d).norm(), 1e-9) << ToString(mode);
          EXPECT_GE(off.dot(d), -1e-12);
          EXPECT_LE(off.dot(d), (path[k + 1] - path[k]).norm() + 1e-12);
        }
      }
      ExpectNear(At(r.trajectory.segments()[1], 0.0).qd, JointVector::Zero(), kExact, "stop");
    }
  }
}

TEST(TrajectoryGenerationTest, WaypointsNearLimitsStayInside) {
  // Joint 1 runs up to its limit and back: a PCHIP cubic or a spline could overshoot, a stop is
  // then added.
  const RobotModel& m = Model();
  const double top = m.joint(1).max;
  const std::vector<JointVector> path = {JointVector(0, top - 0.5, 0), JointVector(0.5, top, 0.3),
                                         JointVector(1.0, top - 0.5, 0.6)};
  for (TrajectoryProfile mode :
       {TrajectoryProfile::kCubic, TrajectoryProfile::kCubicSpline, TrajectoryProfile::kQuintic}) {
    TrajectoryOptions options;
    options.profile = mode;
    const TrajectorySummary r = MakeTrajectory(m, path, options);
    ASSERT_TRUE(r.ok());
    ExpectWithinLimits(r.trajectory);
  }
}

TEST(TrajectoryTest, PeaksAndRangesAreExact) {
  // Exact extrema bound every dense sample and are attained (the densest sample comes close).
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 4);
  for (int c = 0; c < 40; ++c) {
    TrajectoryOptions options;
    options.profile = static_cast<TrajectoryProfile>(c % 3);
    const JointTrajectory t = MakeTrajectory(Model(), RandomPath(rng), options).trajectory;
    const TrajectoryPeaks peaks = t.Peaks();
    JointVector lo, hi;
    t.PositionRange(&lo, &hi);
    JointVector v_max = JointVector::Zero(), a_max = JointVector::Zero();
    JointVector q_lo = JointVector::Constant(INFINITY), q_hi = JointVector::Constant(-INFINITY);
    const int n = 20000;
    for (int i = 0; i <= n; ++i) {
      const TrajectorySample s = t.Sample(t.duration() * i / n);
      v_max = v_max.cwiseMax(s.qd.cwiseAbs());
      a_max = a_max.cwiseMax(s.qdd.cwiseAbs());
      q_lo = q_lo.cwiseMin(s.q);
      q_hi = q_hi.cwiseMax(s.q);
    }
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_GE(peaks.velocity[j], v_max[j] - 1e-12);
      EXPECT_LE(peaks.velocity[j], v_max[j] + 1e-4);
      EXPECT_GE(peaks.acceleration[j], a_max[j] - 1e-12);
      EXPECT_LE(peaks.acceleration[j], a_max[j] + 1e-2);
      EXPECT_LE(lo[j], q_lo[j] + 1e-12);
      EXPECT_GE(lo[j], q_lo[j] - 1e-6);
      EXPECT_GE(hi[j], q_hi[j] - 1e-12);
      EXPECT_LE(hi[j], q_hi[j] + 1e-6);
    }
  }
}

TEST(TrajectoryTest, DerivativesMatchCentralDifferences) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 5);
  TrajectoryOptions options;
  options.profile = TrajectoryProfile::kQuintic;
  const JointTrajectory t = MakeTrajectory(Model(), RandomPath(rng), options).trajectory;
  const double h = 1e-5;
  for (int i = 1; i < 100; ++i) {
    const double time = t.duration() * i / 100.0;
    const TrajectorySample s = t.Sample(time);
    const JointVector qd = (t.Position(time + h) - t.Position(time - h)) / (2 * h);
    const JointVector qdd = (t.Sample(time + h).qd - t.Sample(time - h).qd) / (2 * h);
    ExpectNear(s.qd, qd, 1e-6, "qd");
    ExpectNear(s.qdd, qdd, 1e-4, "qdd");
  }
}

TEST(TrajectoryTest, ReversedRetracesTheMotion) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 6);
  for (int c = 0; c < 30; ++c) {
    TrajectoryOptions options;
    options.profile = static_cast<TrajectoryProfile>(c % 3);
    const JointTrajectory t = MakeTrajectory(Model(), RandomPath(rng), options).trajectory;
    const JointTrajectory r = t.Reversed();
    EXPECT_NEAR(r.duration(), t.duration(), 1e-12);
    for (int i = 0; i <= 50; ++i) {
      const double time = t.duration() * i / 50.0;
      ExpectNear(r.Position(time), t.Position(t.duration() - time), 1e-9, "reversed");
    }
  }
}

TEST(TrajectorySamplerTest, SamplesMatchTheAnalyticTrajectory) {
  // Every interpolation: the sampler evaluates cubic and quintic segments on separate paths.
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 7);
  const std::array modes = {TrajectoryProfile::kCubic, TrajectoryProfile::kQuintic,
                            TrajectoryProfile::kCubicSpline, TrajectoryProfile::kQuintic};
  const std::array rates = {50.0, 100.0, 500.0, 1000.0};
  for (size_t r = 0; r < rates.size(); ++r) {
    const double rate = rates[r];
    TrajectoryOptions options;
    options.profile = modes[r];
    const JointTrajectory t = MakeTrajectory(Model(), RandomPath(rng), options).trajectory;
    TrajectorySampler sampler(t, rate);
    EXPECT_EQ(sampler.num_samples(), static_cast<int>(std::ceil(t.duration() * rate - 1e-9)) + 1);
    TrajectorySample s;
    int k = 0;
    double last_t = -1.0;
    while (sampler.Next(&s)) {
      const bool last = k + 1 == sampler.num_samples();
      EXPECT_DOUBLE_EQ(s.t, last ? t.duration() : k / rate);
      EXPECT_GT(s.t, last_t);
      last_t = s.t;
      const TrajectorySample ref = t.Sample(s.t);
      ExpectNear(s.q, ref.q, 1e-12, "q");
      ExpectNear(s.qd, ref.qd, 1e-12, "qd");
      ExpectNear(s.qdd, ref.qdd, 1e-12, "qdd");
      ++k;
    }
    EXPECT_EQ(k, sampler.num_samples());
    ExpectNear(s.q, t.End(), 1e-12, "last sample");
    EXPECT_FALSE(sampler.Next(&s));
  }
}

TEST(TrajectoryGenerationTest, UniformSplineKeepsItsCurveAndLimits) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 8);
  for (int c = 0; c < 50; ++c) {
    const std::vector<JointVector> knots = RandomPath(rng);
    const TrajectorySummary r = MakeUniformSplineTrajectory(Model(), knots, {});
    const JointTrajectory curve = UniformSplineCurve(knots);
    if (!r.ok()) {
      EXPECT_EQ(r.termination, TrajectoryTermination::kLeavesJointLimits);
      continue;
    }
    ExpectWithinLimits(r.trajectory);
    // The timed trajectory is the curve at a uniformly scaled parameter.
    const double scale = r.trajectory.duration() / curve.duration();
    for (int i = 0; i <= 40; ++i) {
      const double s = curve.duration() * i / 40.0;
      ExpectNear(r.trajectory.Position(s * scale), curve.Position(s), 1e-9, "uniform scaling");
    }
  }
}

TEST(TrajectoryGenerationTest, BadInputThrowsWithTheReason) {
  const RobotModel& m = Model();
  TrajectoryOptions options;
  EXPECT_THROW(MakeTrajectory(m, {}, options), Error);
  EXPECT_THROW(MakeTrajectory(m, {Deg(0, 0, 0), Deg(120, 0, 0)}, options), Error);
  EXPECT_THROW(MakeTrajectory(m, {Deg(0, 0, 0), Deg(10, 0, 0)}, options, {true}), Error);
  options.velocity_scale = 0.0;
  EXPECT_THROW(MakeTrajectory(m, {Deg(0, 0, 0), Deg(10, 0, 0)}, options), Error);
  options = TrajectoryOptions();
  options.start_velocity = Deg(200, 0, 0);  // over the 90 deg/s limit
  try {
    MakeTrajectory(m, {Deg(0, 0, 0), Deg(10, 0, 0)}, options);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("J1"), std::string::npos) << e.what();
  }
  // A single waypoint (or repeats) is no motion.
  const TrajectorySummary r = MakeTrajectory(m, {Deg(1, 2, 3), Deg(1, 2, 3)}, TrajectoryOptions());
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.trajectory.empty());
  EXPECT_THROW(TrajectorySampler(r.trajectory, 0.0), Error);
}

}  // namespace
}  // namespace pickplace::motion
