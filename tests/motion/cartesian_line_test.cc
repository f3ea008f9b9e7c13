// Straight tool-point lines (vertical approach and retreat) as joint trajectories: on the line,
// within the joint limits, rest to rest, and the failure reasons.
#include "pickplace/motion/cartesian_line.h"

#include <gtest/gtest.h>

#include <random>

#include "pickplace/core/error.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// The bound on the distance of the tool from its line [mm].
constexpr double kLineTolerance = 0.1;
// Forward kinematics checks per line, independent of the generator's own checks.
constexpr int kDenseSamples = 4000;
constexpr int kRandomLines = 150;

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

double DistanceToSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - t * ab).norm();
}

// Checks a successful line from q_start to p_end densely.
void ExpectOnTheLine(const LineSummary& r, const JointVector& q_start, const Vector3d& p_end) {
  const RobotModel& m = Model();
  const Vector3d p_start = ToolPosition(m, q_start);
  const JointTrajectory& t = r.trajectory;
  ASSERT_FALSE(t.empty());
  EXPECT_LE((t.Start() - q_start).norm(), 1e-12);
  EXPECT_LE((ToolPosition(m, t.End()) - p_end).norm(), 1e-6);
  EXPECT_LE((r.q_end - t.End()).norm(), 1e-12);
  double worst = 0.0;
  for (int i = 0; i <= kDenseSamples; ++i) {
    const JointVector q = t.Position(t.duration() * i / kDenseSamples);
    worst = std::max(worst, DistanceToSegment(ToolPosition(m, q), p_start, p_end));
    ASSERT_TRUE(m.WithinLimits(q, 1e-12)) << q.transpose();
  }
  EXPECT_LE(worst, kLineTolerance);
  // Rest to rest, within the velocity and acceleration limits.
  const TrajectorySample s0 = t.Sample(0.0);
  const TrajectorySample s1 = t.Sample(t.duration());
  EXPECT_LE(s0.qd.norm(), 1e-9);
  EXPECT_LE(s1.qd.norm(), 1e-9);
  const TrajectoryPeaks peaks = t.Peaks();
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_LE(peaks.velocity[j], m.joint(j).max_velocity * (1 + 1e-9));
    EXPECT_LE(peaks.acceleration[j], m.joint(j).max_acceleration * (1 + 1e-9));
  }
}

// A configuration within the limits with the tool at p, or nullopt.
std::optional<JointVector> InLimitIk(const Vector3d& p) {
  const IkSummary ik = SolveIk(Model(), p, JointVector::Zero());
  for (const IkSolution& s : ik.Solutions()) {
    if (s.within_limits()) return s.q;
  }
  return std::nullopt;
}

TEST(CartesianLineTest, VerticalApproachesOverTheBoardStayOnTheLine) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(60.0, 150.0), y(-100.0, 100.0), z(10.0, 30.0),
      h(20.0, 60.0);
  int ok = 0;
  for (int c = 0; c < kRandomLines; ++c) {
    const Vector3d p_end(x(rng), y(rng), z(rng));
    const std::optional<JointVector> q_start = InLimitIk(p_end + Vector3d(0, 0, h(rng)));
    if (!q_start) continue;
    const LineSummary r = StraightLine(Model(), *q_start, p_end);
    if (!r.ok()) {
      // The only acceptable reason over the board: the line needs angles outside the limits.
      EXPECT_EQ(r.termination, LineTermination::kOutsideLimits) << r.message;
      continue;
    }
    ++ok;
    ExpectOnTheLine(r, *q_start, p_end);
  }
  EXPECT_GT(ok, kRandomLines * 8 / 10);
}

TEST(CartesianLineTest, LinesInAnyDirectionStayOnTheLine) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 1);
  std::uniform_real_distribution<double> x(40.0, 170.0), y(-120.0, 120.0), z(20.0, 150.0),
      d(-60.0, 60.0);
  int ok = 0;
  for (int c = 0; c < kRandomLines; ++c) {
    const Vector3d p_start(x(rng), y(rng), z(rng));
    const Vector3d p_end = p_start + Vector3d(d(rng), d(rng), d(rng));
    const std::optional<JointVector> q_start = InLimitIk(p_start);
    if (!q_start) continue;
    const LineSummary r = StraightLine(Model(), *q_start, p_end);
    if (!r.ok()) continue;  // out of reach, limits or a singularity on the way
    ++ok;
    ExpectOnTheLine(r, *q_start, p_end);
  }
  EXPECT_GT(ok, kRandomLines / 2);
}

TEST(CartesianLineTest, TighterToleranceUsesMoreKnots) {
  const Vector3d p_end(120.0, 40.0, 10.0);
  const std::optional<JointVector> q_start = InLimitIk(p_end + Vector3d(0, 0, 60.0));
  ASSERT_TRUE(q_start);
  LineOptions loose;
  loose.tolerance_mm = 0.1;
  LineOptions tight;
  tight.tolerance_mm = 0.001;
  const LineSummary a = StraightLine(Model(), *q_start, p_end, loose);
  const LineSummary b = StraightLine(Model(), *q_start, p_end, tight);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LE(a.max_deviation_mm, 0.1);
  EXPECT_LE(b.max_deviation_mm, 0.001);
  EXPECT_GE(b.intervals, a.intervals);
}

TEST(CartesianLineTest, FailuresSayWhy) {
  const RobotModel& m = Model();
  const JointVector q = testing::Deg(0, 30, 0);
  // Out of reach (the arm reaches about 295 mm from the base).
  const LineSummary far = StraightLine(m, q, Vector3d(400.0, 0.0, 50.0));
  EXPECT_EQ(far.termination, LineTermination::kUnreachable) << far.message;
  EXPECT_FALSE(far.message.empty());
  // No motion: an empty trajectory at the start.
  const LineSummary none = StraightLine(m, q, ToolPosition(m, q));
  EXPECT_TRUE(none.ok());
  EXPECT_TRUE(none.trajectory.empty());
  EXPECT_LE((none.q_end - q).norm(), 0.0);
  // Bad input throws.
  EXPECT_THROW(StraightLine(m, testing::Deg(120, 0, 0), Vector3d(100, 0, 50)), Error);
  LineOptions bad;
  bad.tolerance_mm = 0.0;
  EXPECT_THROW(StraightLine(m, q, Vector3d(100, 0, 50), bad), Error);
}

}  // namespace
}  // namespace pickplace::motion
