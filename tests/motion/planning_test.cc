// The planners (OMPL, NLopt, the default OMPL + NLopt) in the lab cell with random extra
// obstacles: every produced path and timed trajectory is within the joint limits and collision
// free, checked densely and independently of the library's continuous check; each failure reason
// is produced by a case built for it.
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/nlopt_planner.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/roadmap.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/testing/motion_worlds.h"
#include "pickplace/testing/test_support.h"
#include "planning_support.h"

namespace pickplace::motion {
namespace {

using testing::Deg;
using testing::DenselyValid;

// Random queries per planner (OMPL's are cheap; the optimiser's take milliseconds each).
constexpr int kOmplQueries = 1000;
constexpr int kTimedQueries = 200;
constexpr int kOptimiserQueries = 80;
// Queries share one random world this many at a time (building a checker costs a little).
constexpr int kQueriesPerWorld = 10;
constexpr int kMaxExtraObstacles = 10;
// Budgets: the tests are about validity, the benchmark about speed; a query that random
// obstacles leave infeasible costs its whole budget [s]. Scaled for the sanitizer build.
constexpr double kPlanBudget = 0.02 * pickplace::testing::kTimeScale;
constexpr double kOptimiserBudget = 0.1 * pickplace::testing::kTimeScale;

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

struct Query {
  std::shared_ptr<const CollisionChecker> checker;
  JointVector start, goal;
};

// `count` queries between random valid configurations; world w has w % 11 extra obstacles.
std::vector<Query> RandomQueries(int count, uint64_t seed, int max_extra = kMaxExtraObstacles) {
  std::mt19937_64 rng(seed);
  std::vector<Query> queries;
  std::shared_ptr<const CollisionChecker> checker;
  for (int w = 0; static_cast<int>(queries.size()) < count; ++w) {
    CollisionWorld world = testing::LabWorld();
    testing::AddRandomObstacles(&world, w % (max_extra + 1), rng);
    checker = std::make_shared<CollisionChecker>(Model(), std::move(world));
    for (int i = 0; i < kQueriesPerWorld && static_cast<int>(queries.size()) < count; ++i) {
      const auto start = testing::RandomValidConfiguration(*checker, rng);
      const auto goal = testing::RandomValidConfiguration(*checker, rng);
      if (!start || !goal) break;  // an obstacle over the shoulder: draw another world
      queries.push_back({checker, *start, *goal});
    }
  }
  return queries;
}

// What every successful result must satisfy.
void ExpectValidResult(const Query& q, const PlanSummary& r) {
  ASSERT_TRUE(r.ok());
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_LE((r.path.front() - q.start).norm(), 1e-12);
  EXPECT_LE((r.path.back() - q.goal).norm(), 1e-9);
  EXPECT_EQ(r.goal_index, 0);
  EXPECT_NEAR(r.length, PathLength(r.path), 1e-12);
  std::string why;
  EXPECT_TRUE(DenselyValid(*q.checker, r.path, r.curve, &why))
      << r.BriefReport() << " invalid at " << why;
}

TEST(OmplPlannerTest, RandomQueriesGiveValidPaths) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  const std::vector<Query> queries = RandomQueries(kOmplQueries, seed);
  OmplPlanner planner;
  int solved = 0, direct = 0, detours = 0;
  const CollisionChecker* bound = nullptr;
  for (const Query& q : queries) {
    if (q.checker.get() != bound) {
      planner.Setup(q.checker);
      bound = q.checker.get();
    }
    const PlanSummary r = planner.Solve({q.start, {q.goal}, {}}, Deadline(kPlanBudget));
    if (!r.ok()) {
      // Start and goal are valid: running out of time (or a disconnected world) is the only
      // possible failure.
      EXPECT_EQ(r.termination, PlanTermination::kNoPathWithinBudget) << r.message;
      continue;
    }
    ++solved;
    // Each path says which stage found it.
    direct += r.stage == PlanStage::kDirect;
    detours += r.stage == PlanStage::kDetour;
    EXPECT_TRUE(r.stage == PlanStage::kDirect || r.stage == PlanStage::kDetour ||
                r.stage == PlanStage::kSampling)
        << r.StageName();
    if (r.stage == PlanStage::kDirect) {
      EXPECT_EQ(r.path.size(), 2u);
    }
    EXPECT_EQ(r.curve, PathCurve::kLinear);
    ExpectValidResult(q, r);
  }
  RecordProperty("solved", solved);
  RecordProperty("detours", detours);
  // Random obstacles can wall a start or goal off (3 to 5 % of the queries); the rest is solved.
  EXPECT_GE(solved, kOmplQueries * 90 / 100);
  // The direct segment, the detours and the sampling planner were all exercised.
  EXPECT_GT(direct, kOmplQueries / 2);
  EXPECT_GT(detours, kOmplQueries / 50);
  EXPECT_GT(solved - direct - detours, kOmplQueries / 50);
}

TEST(OmplPlannerTest, DetoursJoinStartAndGoalWithinTheLimits) {
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 6);
  // A lift pitch beyond J3's upper limit is clamped into it.
  const Eigen::Vector2d lift(0.0, Model().joint(2).max + 1.0);
  for (int i = 0; i < 200; ++i) {
    const JointVector a = testing::RandomWithinLimits(Model(), rng);
    const JointVector b = testing::RandomWithinLimits(Model(), rng);
    const std::vector<Detour> detours = DetourPaths(Model(), a, b, lift);
    ASSERT_EQ(detours.size(), 5u);
    double previous = 0.0;
    for (const Detour& d : detours) {
      ASSERT_GE(d.path.size(), 3u) << ToString(d.kind);
      EXPECT_EQ(d.path.front(), a) << ToString(d.kind);
      EXPECT_EQ(d.path.back(), b) << ToString(d.kind);
      for (const JointVector& q : d.path) {
        EXPECT_TRUE(Model().WithinLimits(q, 0.0)) << ToString(d.kind) << ": " << q.transpose();
      }
      // Every waypoint keeps the yaw of the start or of the goal: the turn happens on its own.
      for (size_t k = 1; k + 1 < d.path.size(); ++k) {
        EXPECT_TRUE(d.path[k][0] == a[0] || d.path[k][0] == b[0]) << ToString(d.kind);
      }
      const double length = PathLength(d.path);
      EXPECT_GE(length, previous) << ToString(d.kind) << " is out of order";
      EXPECT_GE(length, PathLength({a, b}) - 1e-12) << ToString(d.kind);
      previous = length;
    }
  }
}

TEST(OmplPlannerTest, TimedTrajectoriesStayValidAndWithinTheLimits) {
  const std::vector<Query> queries =
      RandomQueries(kTimedQueries, pickplace::testing::TestSeed() + 1);
  OmplPlanner planner;
  int ok = 0, stops = 0;
  for (int i = 0; i < static_cast<int>(queries.size()); ++i) {
    const Query& q = queries[i];
    planner.Setup(q.checker);
    TrajectoryOptions options;
    options.profile = static_cast<TrajectoryProfile>(i % 3);
    const MotionSummary m =
        PlanMotion(planner, *q.checker, {q.start, {q.goal}, {}}, options, Deadline(kPlanBudget));
    if (!m.ok()) {
      EXPECT_EQ(m.termination, MotionTermination::kPlanningFailed) << m.message;
      continue;
    }
    ++ok;
    stops += m.stops_added;
    EXPECT_LE((m.trajectory.Start() - q.start).norm(), 1e-9);
    EXPECT_LE((m.trajectory.End() - q.goal).norm(), 1e-9);
    std::string why;
    EXPECT_TRUE(DenselyValid(*q.checker, m.trajectory, &why)) << why;
    testing::ExpectWithinDynamicLimits(Model(), m.trajectory);
  }
  EXPECT_GE(ok, kTimedQueries * 90 / 100);
  RecordProperty("stops_added", stops);
}

TEST(OmplPlannerTest, OtherAlgorithmsAndMultipleGoals) {
  const std::vector<Query> queries = RandomQueries(20, pickplace::testing::TestSeed() + 2, 4);
  for (OmplAlgorithm algorithm : {OmplAlgorithm::kRRTstar, OmplAlgorithm::kPRM,
                                  OmplAlgorithm::kKPIECE1, OmplAlgorithm::kBiEST}) {
    const char* name = ToString(algorithm);
    OmplPlannerOptions options;
    options.algorithm = algorithm;
    options.try_direct = false;  // make the algorithm do the work
    options.try_detours = false;
    OmplPlanner planner(options);
    int solved = 0;
    for (const Query& q : queries) {
      planner.Setup(q.checker);
      const PlanSummary r = planner.Solve({q.start, {q.goal}, {}}, Deadline(kPlanBudget));
      if (!r.ok()) continue;
      ++solved;
      ExpectValidResult(q, r);
    }
    EXPECT_GE(solved, 15) << name;
  }

  // Several goals: an invalid one is skipped, the result says which goal it reached.
  const Query& q = queries.front();
  OmplPlanner planner;
  planner.Setup(q.checker);
  const JointVector outside = Deg(120, 0, 0);
  const PlanSummary r = planner.Solve({q.start, {outside, q.goal}, {}}, Deadline(kPlanBudget));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.goal_index, 1);
  EXPECT_LE((r.path.back() - q.goal).norm(), 1e-9);
}

TEST(NloptPlannerTest, OptimisedSplinesAreValid) {
  const std::vector<Query> queries =
      RandomQueries(kOptimiserQueries, pickplace::testing::TestSeed() + 3, 4);
  NloptPlanner planner;
  int solved = 0;
  for (const Query& q : queries) {
    planner.Setup(q.checker);
    const PlanSummary r = planner.Solve({q.start, {q.goal}, {}}, Deadline(kOptimiserBudget));
    if (!r.ok()) {
      EXPECT_EQ(r.termination, PlanTermination::kNoPathWithinBudget) << r.message;
      continue;
    }
    ++solved;
    EXPECT_EQ(r.curve, PathCurve::kUniformCubicSpline);
    EXPECT_EQ(static_cast<int>(r.path.size()), planner.options().interior_knots + 2);
    ExpectValidResult(q, r);
    const MotionSummary m = TimePath(*q.checker, r, TrajectoryOptions());
    ASSERT_TRUE(m.ok()) << m.message;
    std::string why;
    EXPECT_TRUE(DenselyValid(*q.checker, m.trajectory, &why)) << why;
    testing::ExpectWithinDynamicLimits(Model(), m.trajectory);
  }
  // A local method from the straight line: most, not all, queries.
  EXPECT_GE(solved, kOptimiserQueries / 2);
}

TEST(NloptPlannerTest, SmoothingLowersTheCostOfAFeasibleStart) {
  // Started from a spline through the resampled OMPL path that already keeps the asked
  // clearance, the optimiser returns a spline no rougher than its start.
  const std::vector<Query> queries = RandomQueries(200, pickplace::testing::TestSeed() + 4, 6);
  // Sampled paths only (the direct segment and the detours have nothing to smooth or few knots).
  OmplPlannerOptions no_direct;
  no_direct.try_direct = false;
  no_direct.try_detours = false;
  OmplPlanner ompl(no_direct);
  // One attempt: a restart from perturbed knots may settle in another, rougher local optimum.
  NloptPlannerOptions one_attempt;
  one_attempt.max_attempts = 1;
  NloptPlanner nlopt(one_attempt);
  const int intervals = nlopt.options().interior_knots + 1;
  // Integral of |q''|^2 over the spline in its own parameter (exact: q'' is piecewise linear).
  const auto cost = [](const std::vector<JointVector>& knots) {
    double c = 0.0;
    const JointTrajectory curve = UniformSplineCurve(knots);
    for (const TrajectorySegment& s : curve.segments()) {
      TrajectorySample a, b;
      s.Evaluate(0.0, &a);
      s.Evaluate(s.duration, &b);
      c += (a.qdd.squaredNorm() + a.qdd.dot(b.qdd) + b.qdd.squaredNorm()) / 3.0 * s.duration;
    }
    return c;
  };
  // Whether the spline through `knots` keeps `clearance` [mm] at dense samples.
  const auto keeps = [](const CollisionChecker& checker, const std::vector<JointVector>& knots,
                        double clearance) {
    const JointTrajectory curve = UniformSplineCurve(knots);
    for (int i = 0; i <= 2000; ++i) {
      const JointVector q = curve.Position(curve.duration() * i / 2000.0);
      if (!checker.robot().WithinLimits(q) || checker.Clearance(q).clearance < clearance) {
        return false;
      }
    }
    return true;
  };
  int compared = 0;
  for (const Query& q : queries) {
    ompl.Setup(q.checker);
    nlopt.Setup(q.checker);
    const PlanSummary feasible = ompl.Solve({q.start, {q.goal}, {}}, Deadline(kPlanBudget));
    if (!feasible.ok() || feasible.path.size() < 3) continue;
    const std::vector<JointVector> guess = ResamplePath(feasible.path, intervals);
    if (!keeps(*q.checker, guess, nlopt.options().clearance_target_mm + 0.5)) continue;
    const PlanSummary smooth =
        nlopt.Solve({q.start, {q.goal}, feasible.path}, Deadline(kOptimiserBudget));
    if (!smooth.ok()) continue;  // the optimum failed the continuous check
    ExpectValidResult(q, smooth);
    EXPECT_LE(cost(smooth.path), cost(guess) * (1 + 1e-6));
    ++compared;
  }
  EXPECT_GE(compared, 5);
}

TEST(SmoothPlannerTest, DefaultPlannerResultsAreValid) {
  const std::vector<Query> queries =
      RandomQueries(kOptimiserQueries, pickplace::testing::TestSeed() + 5);
  std::unique_ptr<Planner> planner = MakePlanner(PlannerKind::kBoth);
  EXPECT_EQ(planner->name(), "ompl+nlopt");
  int solved = 0, smoothed = 0;
  for (const Query& q : queries) {
    planner->Setup(q.checker);
    const MotionSummary m = PlanMotion(*planner, *q.checker, {q.start, {q.goal}, {}},
                                       TrajectoryOptions(), Deadline(kOptimiserBudget));
    if (!m.ok()) {
      EXPECT_EQ(m.plan.termination, PlanTermination::kNoPathWithinBudget) << m.message;
      continue;
    }
    ++solved;
    smoothed += m.plan.curve == PathCurve::kUniformCubicSpline;
    ExpectValidResult(q, m.plan);
    std::string why;
    EXPECT_TRUE(DenselyValid(*q.checker, m.trajectory, &why)) << why;
    testing::ExpectWithinDynamicLimits(Model(), m.trajectory);
  }
  EXPECT_GE(solved, kOptimiserQueries * 90 / 100);
  EXPECT_GT(smoothed, 0);
}

TEST(SmoothPlannerTest, WithTheCellsRoadmapResultsAreValidAndUseIt) {
  const std::vector<Query> queries =
      RandomQueries(kOptimiserQueries, pickplace::testing::TestSeed() + 6);
  RoadmapOptions options;
  options.nodes = 300;  // enough for these queries, and quick under the sanitizers
  SmoothPlanner planner;
  planner.set_roadmap(Roadmap::Build(CollisionChecker(Model(), testing::LabWorld()), options));
  int solved = 0, through_roadmap = 0;
  for (const Query& q : queries) {
    planner.Setup(q.checker);
    const MotionSummary m = PlanMotion(planner, *q.checker, {q.start, {q.goal}, {}},
                                       TrajectoryOptions(), Deadline(kOptimiserBudget));
    if (!m.ok()) {
      EXPECT_EQ(m.plan.termination, PlanTermination::kNoPathWithinBudget) << m.message;
      continue;
    }
    ++solved;
    through_roadmap += m.plan.stage == PlanStage::kRoadmap;
    ExpectValidResult(q, m.plan);
    std::string why;
    EXPECT_TRUE(DenselyValid(*q.checker, m.trajectory, &why)) << why;
  }
  EXPECT_GE(solved, kOptimiserQueries * 90 / 100);
  EXPECT_GT(through_roadmap, 0);
}

// ---- Failure reasons, each from a case built for it ----

class FailureTest : public ::testing::TestWithParam<PlannerKind> {
 protected:
  // The lab cell plus `extra` objects.
  std::shared_ptr<CollisionChecker> Checker(const std::vector<Shape>& extra = {}) {
    CollisionWorld world = testing::LabWorld();
    for (const Shape& s : extra) world.Add("test obstacle", ObjectKind::kObstacle, s);
    return std::make_shared<CollisionChecker>(Model(), std::move(world));
  }
  PlanSummary Solve(const std::shared_ptr<CollisionChecker>& checker,
                    const PlanningRequest& request, double budget = kPlanBudget) {
    std::unique_ptr<Planner> planner = MakePlanner(GetParam());
    planner->Setup(checker);
    return planner->Solve(request, Deadline(budget));
  }
  // A sphere around the gripper housing's centre at q.
  static Shape AtGripper(const JointVector& q, double radius_mm = 8.0) {
    return Sphere{ArmCollisionModel(Model()).Pose(q).gripper.frame_T_box.translation(), radius_mm};
  }
};

const JointVector kLeft = Deg(-60, 30, 0);
const JointVector kRight = Deg(60, 30, 0);

TEST_P(FailureTest, StartOutsideLimits) {
  const PlanSummary r = Solve(Checker(), {Deg(0, -60, 0), {kRight}, {}});
  EXPECT_EQ(r.termination, PlanTermination::kStartOutsideLimits);
  EXPECT_NE(r.message.find("J2"), std::string::npos) << r.message;
}

TEST_P(FailureTest, StartInCollision) {
  const auto checker = Checker({AtGripper(kLeft)});
  const PlanSummary r = Solve(checker, {kLeft, {kRight}, {}});
  EXPECT_EQ(r.termination, PlanTermination::kStartInCollision);
  EXPECT_NE(r.message.find("test obstacle"), std::string::npos) << r.message;
}

TEST_P(FailureTest, GoalOutsideLimits) {
  const PlanSummary r = Solve(Checker(), {kLeft, {Deg(0, 30, 80)}, {}});
  EXPECT_EQ(r.termination, PlanTermination::kGoalOutsideLimits);
  EXPECT_NE(r.message.find("J3"), std::string::npos) << r.message;
}

TEST_P(FailureTest, GoalInCollision) {
  const auto checker = Checker({AtGripper(kRight)});
  const PlanSummary r = Solve(checker, {kLeft, {kRight}, {}});
  EXPECT_EQ(r.termination, PlanTermination::kGoalInCollision);
  EXPECT_NE(r.message.find("test obstacle"), std::string::npos) << r.message;
}

TEST_P(FailureTest, NoPathWithinBudget) {
  // An obstacle between the two poses blocks the direct segment; no time is left to go around.
  const auto checker = Checker({AtGripper(Deg(0, 30, 0), 30.0)});
  ASSERT_TRUE(checker->IsValid(kLeft) && checker->IsValid(kRight));
  ASSERT_FALSE(checker->IsMotionValid(kLeft, kRight));
  EXPECT_EQ(Solve(checker, {kLeft, {kRight}, {}}, 0.0).termination,
            PlanTermination::kNoPathWithinBudget);
  // A stop request ends a solve as the budget does.
  std::unique_ptr<Planner> planner = MakePlanner(GetParam());
  planner->Setup(checker);
  const PlanSummary r = planner->Solve({kLeft, {kRight}, {}}, Deadline(10.0, [] { return true; }));
  EXPECT_EQ(r.termination, PlanTermination::kNoPathWithinBudget) << r.message;
  EXPECT_FALSE(r.message.empty());
}

INSTANTIATE_TEST_SUITE_P(AllPlanners, FailureTest,
                         ::testing::Values(PlannerKind::kOmpl, PlannerKind::kNlopt,
                                           PlannerKind::kBoth),
                         [](const auto& info) { return std::string(ToString(info.param)); });

TEST(PlanningGoalsTest, PositionGoalsSayWhy) {
  const RobotModel& m = Model();
  const PositionGoals far = GoalsForPosition(m, Eigen::Vector3d(0, 0, 400), JointVector::Zero());
  EXPECT_EQ(far.termination, PlanTermination::kGoalUnreachable);
  EXPECT_TRUE(far.goals.empty());
  EXPECT_FALSE(far.message.empty());
  // Straight above the base, 50 mm up: reachable only with J2 beyond its limit.
  const PositionGoals limits = GoalsForPosition(m, Eigen::Vector3d(0, 0, 50), JointVector::Zero());
  EXPECT_EQ(limits.termination, PlanTermination::kGoalOutsideLimits) << limits.message;
  // A point over the board: every goal within the limits puts the tool there.
  const Eigen::Vector3d p(120, 30, 40);
  const PositionGoals ok = GoalsForPosition(m, p, JointVector::Zero());
  ASSERT_EQ(ok.termination, PlanTermination::kSuccess);
  ASSERT_FALSE(ok.goals.empty());
  for (const JointVector& q : ok.goals) {
    EXPECT_TRUE(m.WithinLimits(q));
    EXPECT_LE((ToolPosition(m, q) - p).norm(), 1e-6);
  }
}

TEST(PlannerKindTest, NamesAndMalformedRequests) {
  std::unique_ptr<Planner> planner = MakePlanner(PlannerKind::kBoth);
  EXPECT_TRUE(PlannerKindFromString("nlopt"));
  EXPECT_FALSE(PlannerKindFromString("rrt"));
  // Malformed requests throw rather than fail.
  planner->Setup(std::make_shared<CollisionChecker>(Model(), testing::LabWorld()));
  EXPECT_THROW(planner->Solve({kLeft, {}, {}}, Deadline(0.01)), Error);
  EXPECT_THROW(Deadline(-1.0), Error);
}

}  // namespace
}  // namespace pickplace::motion
