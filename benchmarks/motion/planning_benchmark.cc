// Kernels: exact distances (this library's and, for comparison, FCL's), validity, clearance and
// motion checks; trajectory generation per segment and sampling per sample.
//
// Planning in the lab cell: this project's OMPL planner (the direct segment, then the lab cell's
// roadmaps, coarse then fine, with per-query obstacles checked lazily, then fixed detours, then
// RRTConnect with shortcut simplification; continuous motion checks; the roadmaps are built once,
// their time reported as set-up) against OMPL's
// out-of-the-box RRTConnect + simplifier (SimpleSetup, discrete motion checks at 1% resolution,
// simplifySolution()), both on the same random feasible queries (planning_workload.h), plus RRT*
// with 50 ms as the path-length reference, the NLopt optimiser alone and the default OMPL + NLopt
// combination, and the smoothness of cubic, quintic, spline and NLopt-smoothed trajectories on the
// same paths. Then carrying motions (a ball held) on the same worlds, with and without roadmaps
// built holding the ball. With --lazyprm also OMPL's LazyPRM and LazyPRMstar on the coarse
// roadmap's graph (and LazyPRMstar on none) against ours with the coarse roadmap alone. The
// sorter's moves (BM_SortMoves) time whole picks and places.
//
//   planning_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   planning_benchmark --benchmark_filter=none --queries=1000      # the study only
//   planning_benchmark --benchmark_filter=none --plan_only         # ours and OMPL's default only
//   planning_benchmark --benchmark_filter=none --ours_only         # ours only
//   planning_benchmark --benchmark_filter=none --no_nlopt          # with RRT*, without NLopt
//   planning_benchmark --benchmark_filter=none --no_roadmap        # ours without the roadmaps
//   planning_benchmark --benchmark_filter=none --lazyprm           # + OMPL's lazy roadmaps
//   planning_benchmark --benchmark_filter=none --cpu_budget        # budgets in thread CPU time
//
// Google Benchmark times one query per iteration, cycling through the workload; the study that
// follows times every query once and prints the median, the 99th and 99.9th percentiles and the
// successes within the budget.
#include <benchmark/benchmark.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "benchmark_format.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/statistics.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/nlopt_planner.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/motion/roadmap.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/motion/trajectory_generation.h"
#include "pickplace/testing/fcl_oracle.h"
#include "planning_workload.h"

namespace pickplace::motion::bench {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// Queries for the Google Benchmark kernels (the study's count comes from --queries).
constexpr int kKernelQueries = 200;
// The budgets the goals name [s].
constexpr double kPlanBudget = 0.010;
constexpr double kRrtStarBudget = 0.050;
constexpr double kNloptBudget = 0.050;
constexpr double kFeasibleLengthSlack = 1.10;  // "within 10% of RRT*"

// Where the study prints: stdout, or stderr when --benchmark_format asks for json or csv there.
FILE* g_out = stdout;
int g_queries = 1000;
int g_reference_queries = 1000;  // queries given to RRT* (50 ms each)
// --plan_only: only ours and OMPL's default (no RRT*, NLopt or smoothness), for quick runs.
bool g_plan_only = false;
// --ours_only: skip OMPL's default (a quicker --plan_only).
bool g_ours_only = false;
// --no_nlopt: skip the NLopt planners and the smoothness table (RRT* still runs).
bool g_no_nlopt = false;
// --no_roadmap: ours without the lab cell's roadmaps (direct, detours, then trees).
bool g_no_roadmap = false;
// --lazyprm: also OMPL's LazyPRM and LazyPRMstar on the coarse roadmap's graph, and ours with the
// coarse roadmap alone (the same roadmap size), on the same queries.
bool g_lazyprm = false;
// --cpu_budget: the study's budgets count this thread's CPU time instead of the wall clock (on a
// machine shared with other jobs the wall clock counts the time the thread waited for a core).
bool g_cpu_budget = false;

// The lab cell's roadmaps, coarse and fine (OmplPlanner::set_roadmaps), built once per process
// (their build time is set-up, reported by the study); empty with --no_roadmap.
constexpr int kCoarseRoadmapNodes = 1000;  // RoadmapOptions' default: fastest on most queries
// The fallback where the coarse one holds no path: of the 7 study queries the coarse one does
// not solve, 10,000 nodes solve 5 (4,000: 3), in 1-9 ms; a single 10,000-node roadmap would be
// 1.5x slower on the others (paired medians 255 vs 394 us).
constexpr int kFineRoadmapNodes = 10000;
// The coarse and the fine roadmap of the lab cell, built with the arm holding a ball of
// `held_radius` [mm] (0: empty-handed).
std::vector<std::shared_ptr<const Roadmap>> BuildLabRoadmaps(double held_radius,
                                                             std::vector<RoadmapSummary>* built) {
  CollisionChecker cell(Rbe3001Model(), testing::LabWorld());
  cell.set_grasp({-1, held_radius});
  std::vector<std::shared_ptr<const Roadmap>> maps;
  for (int nodes : {kCoarseRoadmapNodes, kFineRoadmapNodes}) {
    RoadmapOptions options;
    options.nodes = nodes;
    maps.push_back(Roadmap::Build(cell, options, &built->emplace_back()));
  }
  return maps;
}

std::vector<std::shared_ptr<const Roadmap>> LabRoadmaps(
    std::vector<RoadmapSummary>* summaries = nullptr) {
  static std::vector<RoadmapSummary> built;
  static const std::vector<std::shared_ptr<const Roadmap>> roadmaps = BuildLabRoadmaps(0.0, &built);
  if (summaries != nullptr) *summaries = built;
  if (g_no_roadmap) return {};
  return roadmaps;
}

// The lab's balls (config/colors.yaml radius_mm) [mm].
constexpr double kCarriedBallRadius = 10.0;

// The lab cell's roadmaps built holding a ball (for carrying motions), once per process.
const std::vector<std::shared_ptr<const Roadmap>>& HeldBallRoadmaps(
    std::vector<RoadmapSummary>* summaries = nullptr) {
  static std::vector<RoadmapSummary> built;
  static const std::vector<std::shared_ptr<const Roadmap>> roadmaps =
      BuildLabRoadmaps(kCarriedBallRadius, &built);
  if (summaries != nullptr) *summaries = built;
  return roadmaps;
}

const std::vector<PlanningQuery>& Queries(int count) {
  static std::vector<PlanningQuery> queries;
  if (static_cast<int>(queries.size()) < count) queries = MakePlanningQueries(count);
  return queries;
}

// OMPL used the way its documentation shows: SimpleSetup, the state validity checker, defaults.
struct OmplDefault {
  std::unique_ptr<og::SimpleSetup> setup;

  explicit OmplDefault(const std::shared_ptr<const CollisionChecker>& checker) {
    const RobotModel& model = checker->robot();
    auto space = std::make_shared<ob::RealVectorStateSpace>(kNumJoints);
    ob::RealVectorBounds bounds(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) {
      bounds.setLow(i, model.joint(i).min);
      bounds.setHigh(i, model.joint(i).max);
    }
    space->setBounds(bounds);
    setup = std::make_unique<og::SimpleSetup>(space);
    const CollisionChecker* c = checker.get();
    setup->setStateValidityChecker([c](const ob::State* s) {
      const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
      return c->IsValid(JointVector(v->values[0], v->values[1], v->values[2]));
    });
    setup->setPlanner(std::make_shared<og::RRTConnect>(setup->getSpaceInformation()));
    setup->setup();
  }

  // Plans and simplifies; the path (empty on failure).
  std::vector<JointVector> Solve(const JointVector& a, const JointVector& b,
                                 const Deadline& deadline) {
    setup->clear();
    ob::ScopedState<> start(setup->getStateSpace()), goal(setup->getStateSpace());
    for (int i = 0; i < kNumJoints; ++i) {
      start[i] = a[i];
      goal[i] = b[i];
    }
    setup->setStartAndGoalStates(start, goal);
    // A non-threaded deadline (solve(double) would start a thread for >= 1 s budgets).
    const ob::PlannerStatus status =
        setup->solve(ob::PlannerTerminationCondition([&deadline] { return deadline(); }));
    std::vector<JointVector> path;
    if (status != ob::PlannerStatus::EXACT_SOLUTION) return path;
    setup->simplifySolution();
    const og::PathGeometric& p = setup->getSolutionPath();
    for (size_t i = 0; i < p.getStateCount(); ++i) {
      const auto* v = p.getState(i)->as<ob::RealVectorStateSpace::StateType>();
      path.emplace_back(v->values[0], v->values[1], v->values[2]);
    }
    return path;
  }
};

void BM_PlanSimplify_Ours(benchmark::State& state) {
  const std::vector<PlanningQuery>& queries = Queries(kKernelQueries);
  std::vector<std::unique_ptr<OmplPlanner>> planners;
  for (const PlanningQuery& q : queries) {
    planners.push_back(std::make_unique<OmplPlanner>());
    planners.back()->set_roadmaps(LabRoadmaps());
    planners.back()->Setup(q.checker);
  }
  size_t i = 0, solved = 0, n = 0;
  for (auto _ : state) {
    const size_t k = i++ % queries.size();
    const PlanSummary r =
        planners[k]->Solve({queries[k].start, {queries[k].goal}, {}}, Deadline(kPlanBudget));
    solved += r.ok();
    ++n;
    benchmark::DoNotOptimize(r);
  }
  state.counters["success_rate"] = double(solved) / double(n);
}
BENCHMARK(BM_PlanSimplify_Ours)->Unit(benchmark::kMicrosecond);

void BM_PlanSimplify_OmplDefault(benchmark::State& state) {
  const std::vector<PlanningQuery>& queries = Queries(kKernelQueries);
  std::vector<std::unique_ptr<OmplDefault>> setups;
  for (const PlanningQuery& q : queries) setups.push_back(std::make_unique<OmplDefault>(q.checker));
  size_t i = 0, solved = 0, n = 0;
  for (auto _ : state) {
    const size_t k = i++ % queries.size();
    const std::vector<JointVector> path =
        setups[k]->Solve(queries[k].start, queries[k].goal, Deadline(kPlanBudget));
    solved += !path.empty();
    ++n;
    benchmark::DoNotOptimize(path);
  }
  state.counters["success_rate"] = double(solved) / double(n);
}
BENCHMARK(BM_PlanSimplify_OmplDefault)->Unit(benchmark::kMicrosecond);

// ---- The sorter's moves ----

// Ball bottom above a bin's rim at release [mm], as in the pick and place tests.
constexpr double kDropHeight = 20.0;
constexpr int kSortedBalls = 6;  // one per lab bin

// Sorting six balls from the board's middle rows into the six bins, a pick and a place per ball
// (PickPlacePlanner: free motions planned, vertical ones along tool-point lines, all timed and
// checked), from a fresh world each iteration. Arg 0: the OMPL planner with the lab cell's
// roadmaps (empty-handed and holding a ball); 1: the same followed by NLopt smoothing
// (SmoothPlanner, pick_place.h's example). `per_ball`: one pick and one place.
void BM_SortMoves(benchmark::State& state) {
  const cell::WorkCell& lab = testing::LabCell();
  std::vector<std::shared_ptr<const Roadmap>> roadmaps = LabRoadmaps();
  for (const auto& map : HeldBallRoadmaps()) roadmaps.push_back(map);
  int sorted = 0, tried = 0;
  for (auto _ : state) {
    CollisionWorld world = testing::LabWorld();
    std::vector<int> balls;
    for (int i = 0; i < kSortedBalls; ++i) {
      const Eigen::Vector3d p =
          lab.BallOnBoard(25.0 + 50.0 * (i % 4), 75.0 + 50.0 * (i / 4), kCarriedBallRadius);
      balls.push_back(world.AddBall("ball " + std::to_string(i), p, kCarriedBallRadius));
    }
    auto checker = std::make_shared<CollisionChecker>(Rbe3001Model(), std::move(world));
    std::unique_ptr<Planner> planner;
    if (state.range(0) == 0) {
      auto ompl = std::make_unique<OmplPlanner>();
      ompl->set_roadmaps(roadmaps);
      planner = std::move(ompl);
    } else {
      auto smooth = std::make_unique<SmoothPlanner>();
      smooth->set_roadmaps(roadmaps);
      planner = std::move(smooth);
    }
    PickPlacePlanner primitives(checker, std::move(planner));
    JointVector q = primitives.options().camera_clear_q;
    for (int i = 0; i < kSortedBalls; ++i) {
      ++tried;
      const PrimitiveSummary pick = primitives.Pick(q, balls[i], kCarriedBallRadius);
      if (!pick.ok()) continue;
      const PrimitiveSummary place =
          primitives.Place(pick.program.final_q,
                           cell::BinDropPoint(lab, lab.bins[i], kCarriedBallRadius, kDropHeight));
      if (!place.ok()) break;  // the ball is still held: the next pick would throw
      ++sorted;
      q = place.program.final_q;
    }
  }
  state.counters["per_ball"] = benchmark::Counter(
      kSortedBalls, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["sorted"] = static_cast<double>(sorted) / std::max(tried, 1);
}
BENCHMARK(BM_SortMoves)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// ---- Distance queries: this library's closed forms and GJK, FCL's GJK for comparison ----

// Random configurations within the limits, valid or not (the checker's cost depends on both).
std::vector<JointVector> RandomConfigurations(int count) {
  std::mt19937_64 rng(kPlanningSeed);
  std::vector<JointVector> qs(count);
  for (JointVector& q : qs) q = testing::RandomWithinLimits(Rbe3001Model(), rng);
  return qs;
}
constexpr int kConfigurations = 1024;  // a power of two: the kernels cycle with a mask

CollisionChecker LabChecker() { return CollisionChecker(Rbe3001Model(), testing::LabWorld()); }

// One exact distance between a posed moving body and a bounded world object (boxes, cylinders;
// FCL has no half-spaces): Arg 0 the library's ShapeGap, 1 FCL's GJK (fcl_oracle.h, the tests'
// oracle; the world's FCL geometries made once, the body's per pair).
void BM_PairDistance(benchmark::State& state) {
  const bool fcl = state.range(0) == 1;
  const CollisionChecker checker = LabChecker();
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  std::vector<int> objects;
  std::vector<testing::FclShape> fcl_objects;
  for (int o = 0; o < checker.world().size(); ++o) {
    const Shape& shape = checker.world().objects[o].shape;
    if (std::holds_alternative<HalfSpace>(shape)) continue;
    objects.push_back(o);
    fcl_objects.push_back(testing::ToFcl(shape));
  }
  const ArmBody bodies[] = {ArmBody::kUpperArm, ArmBody::kForearm, ArmBody::kGripper};
  size_t i = 0;
  for (auto _ : state) {
    const PosedArm arm = checker.arm().Pose(qs[i++ & (kConfigurations - 1)]);
    for (ArmBody body : bodies) {
      const Shape shape = arm.Body(body);
      for (size_t k = 0; k < objects.size(); ++k) {
        benchmark::DoNotOptimize(fcl ? testing::FclDistance(testing::ToFcl(shape), fcl_objects[k])
                                     : ShapeGap(shape, checker.world().objects[objects[k]].shape));
      }
    }
  }
  state.SetLabel(fcl ? "fcl" : "library");
  state.counters["per_pair"] = benchmark::Counter(
      static_cast<double>(objects.size() * 3),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PairDistance)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The whole-arm queries the planners make.
void BM_IsValid(benchmark::State& state) {
  const CollisionChecker checker = LabChecker();
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.IsValid(qs[i++ & (kConfigurations - 1)]));
}
BENCHMARK(BM_IsValid)->Unit(benchmark::kNanosecond);

void BM_Clearance(benchmark::State& state) {
  const CollisionChecker checker = LabChecker();
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.Clearance(qs[i++ & (kConfigurations - 1)]));
}
BENCHMARK(BM_Clearance)->Unit(benchmark::kNanosecond);

// The continuous check of a straight joint segment between two valid configurations.
void BM_MotionCheck(benchmark::State& state) {
  const CollisionChecker checker = LabChecker();
  std::vector<JointVector> valid;
  for (const JointVector& q : RandomConfigurations(4 * kConfigurations)) {
    if (checker.IsValid(q)) valid.push_back(q);
  }
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % (valid.size() - 1);
    benchmark::DoNotOptimize(checker.IsMotionValid(valid[k], valid[k + 1]));
  }
}
BENCHMARK(BM_MotionCheck)->Unit(benchmark::kMicrosecond);

// ---- Trajectories: generation per segment, sampling per sample ----

std::vector<std::vector<JointVector>> RandomPaths(int count, int waypoints) {
  std::mt19937_64 rng(kPlanningSeed);
  std::vector<std::vector<JointVector>> paths(count);
  for (auto& path : paths) {
    for (int k = 0; k < waypoints; ++k)
      path.push_back(testing::RandomWithinLimits(Rbe3001Model(), rng));
  }
  return paths;
}

// MakeTrajectory through `waypoints` random waypoints (range(1)), mode range(0).
void BM_TrajectoryGeneration(benchmark::State& state) {
  TrajectoryOptions options;
  options.profile = static_cast<TrajectoryProfile>(state.range(0));
  const int waypoints = static_cast<int>(state.range(1));
  const auto paths = RandomPaths(256, waypoints);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(MakeTrajectory(Rbe3001Model(), paths[i++ & 255], options));
  }
  state.SetLabel(ToString(options.profile));
  state.counters["per_segment"] = benchmark::Counter(
      waypoints - 1, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_TrajectoryGeneration)->ArgsProduct({{0, 1, 2}, {2, 6}})->Unit(benchmark::kMicrosecond);

// TrajectorySampler::Next over a whole trajectory at 1 kHz (no allocation per sample).
void BM_Sampling(benchmark::State& state) {
  TrajectoryOptions options;
  options.profile = static_cast<TrajectoryProfile>(state.range(0));
  const JointTrajectory trajectory =
      MakeTrajectory(Rbe3001Model(), RandomPaths(1, 8).front(), options).trajectory;
  constexpr double kRateHz = 1000.0;
  int64_t samples = 0;
  for (auto _ : state) {
    TrajectorySampler sampler(trajectory, kRateHz);
    TrajectorySample s;
    while (sampler.Next(&s)) {
      benchmark::DoNotOptimize(s);
      ++samples;
    }
  }
  state.SetLabel(ToString(options.profile));
  state.counters["per_sample"] = benchmark::Counter(
      static_cast<double>(samples), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Sampling)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond);

// ---- The study ----

// This thread's CPU time [s]: on a machine shared with other jobs the wall clock also counts
// the time the thread waited for a core, so the study reports both.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall and CPU time of one call.
struct Timer {
  Stopwatch wall;
  double cpu0 = ThreadCpuSeconds();
  void Restart() {
    wall.Restart();
    cpu0 = ThreadCpuSeconds();
  }
};

// A planning budget of `budget_s`: wall clock, or with --cpu_budget this thread's CPU time.
Deadline Budget(double budget_s) {
  if (!g_cpu_budget) return Deadline(budget_s);
  // The wall-clock bound only guards against a thread that never gets a core.
  constexpr double kWallGuard = 100.0;
  const double cpu0 = ThreadCpuSeconds();
  return Deadline(budget_s * kWallGuard,
                  [cpu0, budget_s] { return ThreadCpuSeconds() - cpu0 >= budget_s; });
}

// The elapsed time that counts against a budget [us]: wall or CPU (--cpu_budget).
double BudgetTimeUs(const std::vector<double>& us, const std::vector<double>& cpu_us) {
  return g_cpu_budget ? cpu_us.back() : us.back();
}

struct Latencies {
  std::vector<double> us, cpu_us;
  int solved = 0;  // successes within the budget
  int total = 0;
  void Add(const Timer& t) {
    us.push_back(t.wall.ElapsedSeconds() * 1e6);
    cpu_us.push_back((ThreadCpuSeconds() - t.cpu0) * 1e6);
  }
  // Counts one query: a success counts only when it came within `budget_s` (a path found after
  // the budget, e.g. by a simplification that overran it, is a failure).
  bool Count(bool ok, double budget_s) {
    ++total;
    const bool in_time = ok && BudgetTimeUs(us, cpu_us) <= budget_s * 1e6;
    solved += in_time;
    return in_time;
  }
  void Print(const char* name) const {
    std::fprintf(
        g_out,
        "  %-34s median %8.1f us (cpu %8.1f)   p99 %9.1f us (cpu %9.1f)   p99.9 %9.1f us (cpu "
        "%9.1f)   success %6.2f %% (%d / %d)\n",
        name, Median(us), Median(cpu_us), Percentile(us, 0.99), Percentile(cpu_us, 0.99),
        Percentile(us, 0.999), Percentile(cpu_us, 0.999), 100.0 * solved / std::max(total, 1),
        solved, total);
  }
};

// OMPL's lazy roadmap planners on our coarse roadmap's graph (its nodes and edges as PlannerData;
// the same roadmap size), or on none (LazyPRM grows its own for the query), with our checker as
// state validity checker and continuous motion validator, so that what they certify is what ours
// does: the straight segment first, then LazyPRM or LazyPRMstar, its path simplified
// (reduceVertices, shortcutPath), and where it finds none our planner without roadmaps (detours,
// RRTConnect) in what is left of the budget.
class LazyPrmPeer {
 public:
  // LazyPRM keeps sampling until the termination condition when the roadmap holds no path (it
  // has no failure of its own): after this many new milestones the peer moves on.
  static constexpr unsigned kMaxNewMilestones = 200;

  LazyPrmPeer(const std::shared_ptr<const CollisionChecker>& checker, const Roadmap* roadmap,
              bool star)
      : checker_(checker) {
    const RobotModel& model = checker->robot();
    auto space = std::make_shared<ob::RealVectorStateSpace>(kNumJoints);
    ob::RealVectorBounds bounds(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) {
      bounds.setLow(i, model.joint(i).min);
      bounds.setHigh(i, model.joint(i).max);
    }
    space->setBounds(bounds);
    si_ = std::make_shared<ob::SpaceInformation>(space);
    const CollisionChecker* c = checker.get();
    si_->setStateValidityChecker([c](const ob::State* s) { return c->IsValid(Joints(s)); });
    si_->setMotionValidator(std::make_shared<Motion>(si_, c));
    si_->setup();
    if (roadmap == nullptr) {
      prm_ = std::make_shared<og::LazyPRM>(si_, star);
    } else {
      // PlannerData tells vertices apart by their state pointers: one state each, freed once
      // LazyPRM has cloned them.
      ob::PlannerData data(si_);
      std::vector<ob::State*> states;
      for (int i = 0; i < roadmap->num_nodes(); ++i) {
        states.push_back(si_->allocState());
        auto* v = states.back()->as<ob::RealVectorStateSpace::StateType>();
        for (int j = 0; j < kNumJoints; ++j) v->values[j] = roadmap->node(i)[j];
        data.addVertex(ob::PlannerDataVertex(states.back()));
      }
      for (int e = 0; e < roadmap->num_edges(); ++e) {
        const Roadmap::Edge& edge = roadmap->edge(e);
        data.addEdge(edge.a, edge.b, ob::PlannerDataEdge(), ob::Cost(edge.length));
      }
      prm_ = std::make_shared<og::LazyPRM>(data, star);
      for (ob::State* state : states) si_->freeState(state);
    }
    simplifier_ = std::make_shared<og::PathSimplifier>(si_);
    fallback_options_.try_roadmap = false;
    fallback_ = std::make_unique<OmplPlanner>(fallback_options_);
    fallback_->Setup(checker);
  }

  // The path (empty on failure) and how it was found: "direct", "lazy roadmap" or the fallback's.
  std::vector<JointVector> Solve(const JointVector& a, const JointVector& b,
                                 const Deadline& deadline, std::string* how) {
    if (checker_->IsMotionValid(a, b)) {
      *how = "direct";
      return {a, b};
    }
    auto pdef = std::make_shared<ob::ProblemDefinition>(si_);
    ob::ScopedState<> start(si_->getStateSpace()), goal(si_->getStateSpace());
    for (int i = 0; i < kNumJoints; ++i) {
      start[i] = a[i];
      goal[i] = b[i];
    }
    pdef->setStartAndGoalStates(start, goal);
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si_);
    objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
    pdef->setOptimizationObjective(objective);
    prm_->setProblemDefinition(pdef);
    prm_->setup();
    const unsigned long cap = prm_->milestoneCount() + kMaxNewMilestones;
    const ob::PlannerStatus status = prm_->solve(ob::PlannerTerminationCondition(
        [&] { return deadline() || prm_->milestoneCount() > cap; }));
    if (status == ob::PlannerStatus::EXACT_SOLUTION) {
      og::PathGeometric& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
      simplifier_->reduceVertices(path);
      simplifier_->shortcutPath(path);
      std::vector<JointVector> out;
      for (size_t i = 0; i < path.getStateCount(); ++i) out.push_back(Joints(path.getState(i)));
      *how = "lazy roadmap";
      return out;
    }
    const PlanSummary r = fallback_->Solve({a, {b}, {}}, deadline);
    *how = r.ok() ? r.StageName() : "failed";
    return r.ok() ? r.path : std::vector<JointVector>();
  }

 private:
  static JointVector Joints(const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    return JointVector(v->values[0], v->values[1], v->values[2]);
  }
  class Motion : public ob::MotionValidator {
   public:
    Motion(const ob::SpaceInformationPtr& si, const CollisionChecker* c)
        : ob::MotionValidator(si), c_(c) {}
    bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
      return c_->IsMotionValid(Joints(s1), Joints(s2));
    }
    bool checkMotion(const ob::State* s1, const ob::State* s2,
                     std::pair<ob::State*, double>& last_valid) const override {
      double s = 0.0;
      const bool ok = c_->IsMotionValid(Joints(s1), Joints(s2), &s);
      last_valid.second = s;
      if (!ok && last_valid.first != nullptr) {
        const JointVector q = Joints(s1) + s * (Joints(s2) - Joints(s1));
        auto* out = last_valid.first->as<ob::RealVectorStateSpace::StateType>();
        for (int i = 0; i < kNumJoints; ++i) out->values[i] = q[i];
      }
      return ok;
    }

   private:
    const CollisionChecker* c_;
  };

  std::shared_ptr<const CollisionChecker> checker_;
  ob::SpaceInformationPtr si_;
  std::shared_ptr<og::LazyPRM> prm_;
  std::shared_ptr<og::PathSimplifier> simplifier_;
  OmplPlannerOptions fallback_options_;
  std::unique_ptr<OmplPlanner> fallback_;
};

void RunStudy() {
  // OMPL warns on every re-setup of a planner for a new problem (OmplPlanner does that by design).
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  const std::vector<PlanningQuery>& queries = Queries(g_queries);
  std::vector<RoadmapSummary> roadmap_summaries;
  const std::vector<std::shared_ptr<const Roadmap>> roadmaps = LabRoadmaps(&roadmap_summaries);
  std::fprintf(g_out, "\nSet-up, once per process%s:\n",
               roadmaps.empty() ? " (not used: --no_roadmap)" : "");
  for (const RoadmapSummary& summary : roadmap_summaries) {
    std::fprintf(g_out, "  lab cell %s\n", summary.BriefReport().c_str());
  }
  std::fprintf(g_out,
               "Planning study: %zu random feasible queries in the lab cell, 0..%d extra "
               "obstacles (seed %llu), budget %.0f ms of %s time\n",
               queries.size(), kMaxExtraObstacles, static_cast<unsigned long long>(kPlanningSeed),
               kPlanBudget * 1e3, g_cpu_budget ? "thread CPU" : "wall-clock");

  Latencies ours, ootb, nlopt_alone, both;
  std::map<std::string, Latencies> by_method;
  std::vector<double> ours_length, ootb_length, ratio_vs_rrtstar;
  std::map<std::string, std::vector<double>> ratio_by_method;
  int ootb_colliding = 0, within_slack = 0, reference_count = 0, direct = 0;
  int ours_late = 0, ootb_late = 0;  // paths found after the budget
  // Smoothness on the non-direct paths: peaks per interpolation and the NLopt-smoothed spline.
  struct Smooth {
    std::vector<double> duration, acc, jerk, acc_at_common, jerk_at_common;
  };
  Smooth cubic, quintic, spline, smoothed;
  int smoothed_ok = 0, smoothing_tried = 0;
  // --lazyprm: the peers on the coarse roadmap alone; their lengths for the RRT* ratios.
  struct Peer {
    const char* name;
    Latencies all, setup;
    std::map<std::string, Latencies> by_method;
    std::map<std::string, std::vector<double>> ratio_by_method;
    std::vector<double> ratio;
    double length = 0.0;  // this query's path length (0: none)
    std::string how;      // and how it was found
  };
  std::vector<Peer> peers;
  if (g_lazyprm && !roadmaps.empty()) {
    for (const char* name :
         {"ours, coarse roadmap only", "OMPL LazyPRM, coarse roadmap",
          "OMPL LazyPRMstar, coarse roadmap", "OMPL LazyPRMstar, no prebuilt roadmap"}) {
      peers.push_back(Peer{name, {}, {}, {}, {}, {}, 0.0, ""});
    }
  }
  const auto record = [](std::map<std::string, Latencies>* by, const Latencies& all,
                         const std::string& how, bool ok) {
    Latencies& l = (*by)[ok ? how : "failed"];
    l.us.push_back(all.us.back());
    l.cpu_us.push_back(all.cpu_us.back());
    ++l.total;
    l.solved += ok;
  };

  for (size_t i = 0; i < queries.size(); ++i) {
    const PlanningQuery& q = queries[i];
    const PlanningRequest request{q.start, {q.goal}, {}};

    OmplPlanner planner;
    planner.set_roadmaps(roadmaps);
    planner.Setup(q.checker);
    Timer clock;
    const PlanSummary r = planner.Solve(request, Budget(kPlanBudget));
    ours.Add(clock);
    // "Success within 10 ms": a path found after the budget (the simplification that follows the
    // trees can overrun it) counts as a failure in the overall rate.
    const bool in_time = ours.Count(r.ok(), kPlanBudget);
    ours_late += r.ok() && !in_time;
    // Per way of solving: "direct", a detour's name, "roadmap", or the sampling planner's.
    record(&by_method, ours, r.StageName(), r.ok());
    if (r.ok()) {
      ours_length.push_back(r.length);
      direct += r.path.size() == 2;
    }
    for (size_t k = 0; k < peers.size(); ++k) {
      Peer& peer = peers[k];
      std::vector<JointVector> path;
      if (k == 0) {
        OmplPlanner coarse;
        coarse.set_roadmaps({roadmaps.front()});
        clock.Restart();
        coarse.Setup(q.checker);
        peer.setup.Add(clock);
        clock.Restart();
        const PlanSummary c = coarse.Solve(request, Budget(kPlanBudget));
        peer.all.Add(clock);
        peer.how = c.StageName();
        path = c.path;
      } else {
        clock.Restart();
        LazyPrmPeer lazy(q.checker, k == 3 ? nullptr : roadmaps.front().get(), /*star=*/k >= 2);
        peer.setup.Add(clock);
        clock.Restart();
        path = lazy.Solve(q.start, q.goal, Budget(kPlanBudget), &peer.how);
        peer.all.Add(clock);
      }
      peer.all.Count(!path.empty(), kPlanBudget);
      record(&peer.by_method, peer.all, peer.how, !path.empty());
      peer.length = path.empty() ? 0.0 : PathLength(path);
    }
    if (g_ours_only) continue;
    OmplDefault baseline(q.checker);
    clock.Restart();
    const std::vector<JointVector> path = baseline.Solve(q.start, q.goal, Budget(kPlanBudget));
    ootb.Add(clock);
    const bool ootb_in_time = ootb.Count(!path.empty(), kPlanBudget);
    ootb_late += !path.empty() && !ootb_in_time;
    if (!path.empty()) {
      ootb_length.push_back(PathLength(path));
      // Does the default discrete check let a collision through between its states?
      for (size_t k = 1; k < path.size(); ++k) {
        if (!q.checker->IsMotionValid(path[k - 1], path[k])) {
          ++ootb_colliding;
          break;
        }
      }
    }

    if (g_plan_only) continue;
    if (static_cast<int>(i) < g_reference_queries && r.ok()) {
      OmplPlannerOptions star;
      star.algorithm = OmplAlgorithm::kRRTstar;
      star.optimize = true;
      star.try_direct = false;
      star.try_detours = false;  // the reference optimises; a detour would end it at once
      star.simplify = false;
      OmplPlanner reference(star);
      reference.Setup(q.checker);
      const PlanSummary ref = reference.Solve(request, Budget(kRrtStarBudget));
      for (Peer& peer : peers) {
        if (ref.ok() && peer.length > 0.0) {
          peer.ratio.push_back(peer.length / ref.length);
          peer.ratio_by_method[peer.how].push_back(peer.length / ref.length);
        }
      }
      if (ref.ok()) {
        ++reference_count;
        ratio_vs_rrtstar.push_back(r.length / ref.length);
        ratio_by_method[r.StageName()].push_back(r.length / ref.length);
        within_slack += r.length <= kFeasibleLengthSlack * ref.length;
      }
    }

    if (g_no_nlopt) continue;
    NloptPlanner optimiser;
    optimiser.Setup(q.checker);
    clock.Restart();
    const PlanSummary n = optimiser.Solve(request, Budget(kNloptBudget));
    nlopt_alone.Add(clock);
    ++nlopt_alone.total;
    nlopt_alone.solved += n.ok();

    SmoothPlanner combined;
    combined.set_roadmaps(roadmaps);
    combined.Setup(q.checker);
    clock.Restart();
    const PlanSummary c = combined.Solve(request, Budget(kNloptBudget));
    both.Add(clock);
    ++both.total;
    both.solved += c.ok();

    if (r.ok() && r.path.size() > 2) {
      ++smoothing_tried;
      std::vector<JointTrajectory> trajs;
      for (TrajectoryProfile mode : {TrajectoryProfile::kCubic, TrajectoryProfile::kQuintic,
                                     TrajectoryProfile::kCubicSpline}) {
        TrajectoryOptions options;
        options.profile = mode;
        trajs.push_back(MakeTrajectory(q.checker->robot(), r.path, options).trajectory);
      }
      if (c.ok() && c.curve == PathCurve::kUniformCubicSpline) {
        ++smoothed_ok;
        trajs.push_back(MakeUniformSplineTrajectory(q.checker->robot(), c.path, {}).trajectory);
      }
      double common = 0.0;
      for (const JointTrajectory& t : trajs) common = std::max(common, t.duration());
      Smooth* bins[] = {&cubic, &quintic, &spline, &smoothed};
      for (size_t k = 0; k < trajs.size(); ++k) {
        const TrajectoryPeaks p = trajs[k].Peaks();
        const double T = trajs[k].duration();
        const double s = T / common;  // slowing to the common duration scales acc by s^2
        bins[k]->duration.push_back(T);
        bins[k]->acc.push_back(p.acceleration.maxCoeff());
        bins[k]->jerk.push_back(p.jerk.maxCoeff());
        bins[k]->acc_at_common.push_back(p.acceleration.maxCoeff() * s * s);
        bins[k]->jerk_at_common.push_back(p.jerk.maxCoeff() * s * s * s);
      }
    }
  }

  std::fprintf(g_out, "plan + simplify (budget %.0f ms each):\n", kPlanBudget * 1e3);
  ours.Print(!roadmaps.empty() ? "ours (direct, roadmap, detours, RRT)"
                               : "ours (direct, detours, RRTConnect)");
  ootb.Print("OMPL default (SimpleSetup)");
  std::fprintf(
      g_out, "  paths found after the 10 ms budget (not counted as successes): ours %d, OMPL %d\n",
      ours_late, ootb_late);
  std::fprintf(g_out, "  ours: %d of %d solved queries were the direct segment\n", direct,
               ours.solved + ours_late);
  for (const auto& [method, latencies] : by_method) {
    latencies.Print(("  ours, " + method).c_str());
  }
  std::fprintf(g_out, "  OMPL default paths that collide between their checked states: %d of %d\n",
               ootb_colliding, ootb.solved);
  std::fprintf(g_out, "  median path length [rad]: ours %.3f, OMPL default %.3f\n",
               Median(ours_length), Median(ootb_length));
  std::fprintf(g_out,
               "  vs RRT* (%.0f ms, %d queries): length ratio median %.4f, p99 %.4f; within 10%%: "
               "%.2f %%\n",
               kRrtStarBudget * 1e3, reference_count, Median(ratio_vs_rrtstar),
               Percentile(ratio_vs_rrtstar, 0.99),
               100.0 * within_slack / std::max(reference_count, 1));
  for (const auto& [method, ratios] : ratio_by_method) {
    const auto within = std::count_if(ratios.begin(), ratios.end(),
                                      [](double r) { return r <= kFeasibleLengthSlack; });
    std::fprintf(g_out,
                 "    %-32s length ratio median %.4f, p90 %.4f; within 10%%: %.1f %% (%zu)\n",
                 method.c_str(), Median(ratios), Percentile(ratios, 0.9),
                 100.0 * within / std::max<size_t>(ratios.size(), 1), ratios.size());
  }
  for (const Peer& peer : peers) {
    peer.all.Print(peer.name);
    std::fprintf(g_out, "    set-up per query world: median %.1f us (cpu %.1f)\n",
                 Median(peer.setup.us), Median(peer.setup.cpu_us));
    for (const auto& [method, latencies] : peer.by_method) {
      latencies.Print(("  " + method).c_str());
    }
    const auto within = std::count_if(peer.ratio.begin(), peer.ratio.end(),
                                      [](double r) { return r <= kFeasibleLengthSlack; });
    std::fprintf(
        g_out,
        "    vs RRT* (%zu queries): length ratio median %.4f, p99 %.4f; within 10%%: %.2f %%\n",
        peer.ratio.size(), Median(peer.ratio), Percentile(peer.ratio, 0.99),
        100.0 * within / std::max<size_t>(peer.ratio.size(), 1));
  }
  if (g_no_nlopt) return;
  std::fprintf(g_out, "trajectory optimisation (budget %.0f ms each):\n", kNloptBudget * 1e3);
  nlopt_alone.Print("NLopt alone (from the line)");
  both.Print("OMPL + NLopt (default)");
  std::fprintf(g_out,
               "smoothness on the %d non-direct paths (NLopt-smoothed: %d), medians over paths of "
               "the largest joint's peak:\n",
               smoothing_tried, smoothed_ok);
  std::fprintf(g_out, "  %-16s %10s %14s %16s %16s %18s\n", "", "duration", "acc [rad/s2]",
               "jerk [rad/s3]", "acc @ common T", "jerk @ common T");
  const char* names[] = {"cubic (PCHIP)", "quintic", "cubic spline C2", "NLopt-smoothed"};
  const Smooth* all[] = {&cubic, &quintic, &spline, &smoothed};
  for (int k = 0; k < 4; ++k) {
    const Smooth& s = *all[k];
    std::fprintf(g_out, "  %-16s %8.3f s %14.3f %16.2f %16.3f %18.2f\n", names[k],
                 Median(s.duration), Median(s.acc), Median(s.jerk), Median(s.acc_at_common),
                 Median(s.jerk_at_common));
  }
}

// Start and goal draws for the carrying queries (their own stream: the study's are untouched).
constexpr uint64_t kCarrySeed = 777;

// Carrying a ball: on each of the study's worlds a start and a goal valid with the ball held
// (those joined by the straight segment skipped), planned with the empty-handed roadmaps alone
// (which do not cover a held ball: detours and trees do the work) and with roadmaps built holding
// the ball after them. Not certified feasible: some have no path at all.
void RunCarryStudy() {
  const std::vector<PlanningQuery>& queries = Queries(g_queries);
  std::vector<RoadmapSummary> summaries;
  const std::vector<std::shared_ptr<const Roadmap>> empty = LabRoadmaps();
  std::vector<std::shared_ptr<const Roadmap>> with_held = empty;
  for (const auto& map : HeldBallRoadmaps(&summaries)) with_held.push_back(map);
  std::fprintf(g_out, "\nCarrying a %.0f mm ball, set-up once per process:\n", kCarriedBallRadius);
  for (const RoadmapSummary& summary : summaries) {
    std::fprintf(g_out, "  lab cell %s\n", summary.BriefReport().c_str());
  }
  Latencies alone, both;
  int skipped_direct = 0, solved_by_both = 0, longer = 0;
  double length_alone = 0.0, length_both = 0.0;
  for (size_t i = 0; i < queries.size(); ++i) {
    auto checker = std::make_shared<CollisionChecker>(*queries[i].checker);
    checker->set_grasp({-1, kCarriedBallRadius});
    std::mt19937_64 rng(kCarrySeed + i);
    const auto start = testing::RandomValidConfiguration(*checker, rng);
    const auto goal = testing::RandomValidConfiguration(*checker, rng);
    if (!start || !goal) continue;
    if (checker->IsMotionValid(*start, *goal)) {
      ++skipped_direct;
      continue;
    }
    double length[2] = {0.0, 0.0};
    bool ok[2] = {false, false};
    for (int variant = 0; variant < 2; ++variant) {
      OmplPlanner planner;
      planner.set_roadmaps(variant == 0 ? empty : with_held);
      planner.Setup(checker);
      Timer clock;
      const PlanSummary r = planner.Solve({*start, {*goal}, {}}, Budget(kPlanBudget));
      Latencies& l = variant == 0 ? alone : both;
      l.Add(clock);
      ok[variant] = l.Count(r.ok(), kPlanBudget);
      length[variant] = r.length;
    }
    if (ok[0] && ok[1]) {
      ++solved_by_both;
      length_alone += length[0];
      length_both += length[1];
      longer += length[0] > kFeasibleLengthSlack * length[1];
    }
  }
  std::fprintf(g_out, "  %d queries (%d joined by the straight segment skipped), budget %.0f ms:\n",
               alone.total, skipped_direct, kPlanBudget * 1e3);
  alone.Print("ours, empty-handed roadmaps only");
  both.Print("ours, + roadmaps holding the ball");
  std::fprintf(
      g_out,
      "  solved by both: %d; path length %.1f rad without the held-ball roadmaps, %.1f with; "
      "over 10%% longer without: %d\n",
      solved_by_both, length_alone, length_both, longer);
}

}  // namespace
}  // namespace pickplace::motion::bench

int main(int argc, char** argv) {
  using namespace pickplace::motion::bench;
  if (BenchmarkFormat(argc, argv) != "console") g_out = stderr;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--queries=", 10) == 0) g_queries = std::atoi(argv[i] + 10);
    if (std::strcmp(argv[i], "--plan_only") == 0) g_plan_only = true;
    if (std::strcmp(argv[i], "--no_roadmap") == 0) g_no_roadmap = true;
    if (std::strcmp(argv[i], "--ours_only") == 0) g_ours_only = g_plan_only = true;
    if (std::strcmp(argv[i], "--no_nlopt") == 0) g_no_nlopt = true;
    if (std::strcmp(argv[i], "--lazyprm") == 0) g_lazyprm = true;
    if (std::strcmp(argv[i], "--cpu_budget") == 0) g_cpu_budget = true;
    if (std::strncmp(argv[i], "--reference_queries=", 20) == 0) {
      g_reference_queries = std::atoi(argv[i] + 20);
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (g_queries > 0) {
    RunStudy();
    if (!g_no_roadmap) RunCarryStudy();
  }
  return 0;
}
