// Kernels: exact distances, validity, clearance and motion checks with this library's
// primitives and with FCL; trajectory generation per segment and sampling per sample.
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
// built holding the ball.
//
//   planning_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   planning_benchmark --benchmark_filter=none --queries=1000      # the study only
//   planning_benchmark --benchmark_filter=none --plan_only         # ours and OMPL's default only
//   planning_benchmark --benchmark_filter=none --ours_only         # ours only
//   planning_benchmark --benchmark_filter=none --no_nlopt          # with RRT*, without NLopt
//   planning_benchmark --benchmark_filter=none --no_roadmap        # ours without the roadmaps
//
// Google Benchmark times one query per iteration, cycling through the workload; the study that
// follows times every query once and prints medians and the 99th percentile.
#include <benchmark/benchmark.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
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

#include "pickplace/core/statistics.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/nlopt_planner.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/motion/roadmap.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/motion/trajectory_generation.h"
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
  std::vector<JointVector> Solve(const JointVector& a, const JointVector& b, double budget) {
    setup->clear();
    ob::ScopedState<> start(setup->getStateSpace()), goal(setup->getStateSpace());
    for (int i = 0; i < kNumJoints; ++i) {
      start[i] = a[i];
      goal[i] = b[i];
    }
    setup->setStartAndGoalStates(start, goal);
    // A non-threaded deadline (solve(double) would start a thread for >= 1 s budgets).
    const ob::PlannerStatus status = setup->solve(ob::timedPlannerTerminationCondition(budget));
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
    const PlanResult r =
        planners[k]->Solve({queries[k].start, {queries[k].goal}, {}}, Termination(kPlanBudget));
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
        setups[k]->Solve(queries[k].start, queries[k].goal, kPlanBudget);
    solved += !path.empty();
    ++n;
    benchmark::DoNotOptimize(path);
  }
  state.counters["success_rate"] = double(solved) / double(n);
}
BENCHMARK(BM_PlanSimplify_OmplDefault)->Unit(benchmark::kMicrosecond);

// ---- Distance queries: FCL against this library's primitives (CollisionOptions::backend) ----

// Random configurations within the limits, valid or not (the checker's cost depends on both).
std::vector<JointVector> RandomConfigurations(int count) {
  std::mt19937_64 rng(kPlanningSeed);
  std::vector<JointVector> qs(count);
  for (JointVector& q : qs) q = testing::RandomWithinLimits(Rbe3001Model(), rng);
  return qs;
}
constexpr int kConfigurations = 1024;  // a power of two: the kernels cycle with a mask

CollisionChecker LabChecker(DistanceBackend backend) {
  CollisionOptions options;
  options.backend = backend;
  return CollisionChecker(Rbe3001Model(), testing::LabWorld(), options);
}

// One exact distance between a posed moving body and a bounded world object (boxes, cylinders:
// where the backends differ; half-spaces use the closed form in both).
void BM_PairDistance(benchmark::State& state) {
  const auto backend = static_cast<DistanceBackend>(state.range(0));
  const CollisionChecker checker = LabChecker(backend);
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  std::vector<int> objects;
  for (int o = 0; o < checker.world().size(); ++o) {
    if (!std::holds_alternative<HalfSpace>(checker.world().objects[o].shape)) objects.push_back(o);
  }
  const ArmBody bodies[] = {ArmBody::kUpperArm, ArmBody::kForearm, ArmBody::kGripper};
  size_t i = 0;
  for (auto _ : state) {
    const PosedArm arm = checker.arm().Pose(qs[i++ & (kConfigurations - 1)]);
    for (ArmBody body : bodies) {
      const Shape shape = arm.Body(body);
      for (int o : objects) benchmark::DoNotOptimize(checker.PairDistance(body, shape, o));
    }
  }
  state.SetLabel(ToString(backend));
  state.counters["per_pair"] = benchmark::Counter(
      static_cast<double>(objects.size() * 3),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PairDistance)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The whole-arm queries the planners make.
void BM_IsValid(benchmark::State& state) {
  const auto backend = static_cast<DistanceBackend>(state.range(0));
  const CollisionChecker checker = LabChecker(backend);
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.IsValid(qs[i++ & (kConfigurations - 1)]));
  state.SetLabel(ToString(backend));
}
BENCHMARK(BM_IsValid)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

void BM_Clearance(benchmark::State& state) {
  const auto backend = static_cast<DistanceBackend>(state.range(0));
  const CollisionChecker checker = LabChecker(backend);
  const std::vector<JointVector> qs = RandomConfigurations(kConfigurations);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(checker.Clearance(qs[i++ & (kConfigurations - 1)]));
  state.SetLabel(ToString(backend));
}
BENCHMARK(BM_Clearance)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

// The continuous check of a straight joint segment between two valid configurations.
void BM_MotionCheck(benchmark::State& state) {
  const auto backend = static_cast<DistanceBackend>(state.range(0));
  const CollisionChecker checker = LabChecker(backend);
  std::vector<JointVector> valid;
  for (const JointVector& q : RandomConfigurations(4 * kConfigurations)) {
    if (checker.IsValid(q)) valid.push_back(q);
  }
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % (valid.size() - 1);
    benchmark::DoNotOptimize(checker.IsMotionValid(valid[k], valid[k + 1]));
  }
  state.SetLabel(ToString(backend));
}
BENCHMARK(BM_MotionCheck)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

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
  options.interpolation = static_cast<Interpolation>(state.range(0));
  const int waypoints = static_cast<int>(state.range(1));
  const auto paths = RandomPaths(256, waypoints);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(MakeTrajectory(Rbe3001Model(), paths[i++ & 255], options));
  }
  state.SetLabel(ToString(options.interpolation));
  state.counters["per_segment"] = benchmark::Counter(
      waypoints - 1, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_TrajectoryGeneration)->ArgsProduct({{0, 1, 2}, {2, 6}})->Unit(benchmark::kMicrosecond);

// TrajectorySampler::Next over a whole trajectory at 1 kHz (no allocation per sample).
void BM_Sampling(benchmark::State& state) {
  TrajectoryOptions options;
  options.interpolation = static_cast<Interpolation>(state.range(0));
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
  state.SetLabel(ToString(options.interpolation));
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

struct Latencies {
  std::vector<double> us, cpu_us;
  int solved = 0;
  int total = 0;
  void Add(const Timer& t) {
    us.push_back(t.wall.ElapsedSeconds() * 1e6);
    cpu_us.push_back((ThreadCpuSeconds() - t.cpu0) * 1e6);
  }
  void Print(const char* name) const {
    std::printf(
        "  %-34s median %8.1f us (cpu %8.1f)   p99 %9.1f us (cpu %9.1f)   success %6.2f %% "
        "(%d / %d)\n",
        name, Median(us), Median(cpu_us), Percentile(us, 0.99), Percentile(cpu_us, 0.99),
        100.0 * solved / std::max(total, 1), solved, total);
  }
};

void RunStudy() {
  // OMPL warns on every re-setup of a planner for a new problem (OmplPlanner does that by design).
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  const std::vector<PlanningQuery>& queries = Queries(g_queries);
  std::vector<RoadmapSummary> roadmap_summaries;
  const std::vector<std::shared_ptr<const Roadmap>> roadmaps = LabRoadmaps(&roadmap_summaries);
  std::printf("\nSet-up, once per process%s:\n",
              roadmaps.empty() ? " (not used: --no_roadmap)" : "");
  for (const RoadmapSummary& summary : roadmap_summaries) {
    std::printf("  lab cell %s\n", summary.BriefReport().c_str());
  }
  std::printf(
      "Planning study: %zu random feasible queries in the lab cell, 0..%d extra "
      "obstacles (seed %llu), budget %.0f ms\n",
      queries.size(), kMaxExtraObstacles, static_cast<unsigned long long>(kPlanningSeed),
      kPlanBudget * 1e3);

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

  for (size_t i = 0; i < queries.size(); ++i) {
    const PlanningQuery& q = queries[i];
    const PlanningRequest request{q.start, {q.goal}, {}};

    OmplPlanner planner;
    planner.set_roadmaps(roadmaps);
    planner.Setup(q.checker);
    Timer clock;
    const PlanResult r = planner.Solve(request, Termination(kPlanBudget));
    ours.Add(clock);
    ++ours.total;
    // Per way of solving: "direct", a detour's name, "roadmap", or the sampling planner's.
    Latencies& by = by_method[r.ok() ? (r.message.empty() ? "sampling" : r.message) : "failed"];
    by.us.push_back(ours.us.back());
    by.cpu_us.push_back(ours.cpu_us.back());
    ++by.total;
    by.solved += r.ok();
    // "Success within 10 ms": a path found after the budget (the simplification that follows the
    // trees can overrun it) counts as a failure in the overall rate.
    const bool in_time = ours.us.back() <= kPlanBudget * 1e6;
    ours_late += r.ok() && !in_time;
    if (r.ok()) {
      ours.solved += in_time;
      ours_length.push_back(r.length);
      direct += r.path.size() == 2;
    }
    if (g_ours_only) continue;
    OmplDefault baseline(q.checker);
    clock.Restart();
    const std::vector<JointVector> path = baseline.Solve(q.start, q.goal, kPlanBudget);
    ootb.Add(clock);
    ++ootb.total;
    ootb_late += !path.empty() && ootb.us.back() > kPlanBudget * 1e6;
    if (!path.empty()) {
      ootb.solved += ootb.us.back() <= kPlanBudget * 1e6;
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
      star.simplification = Simplification::kNone;
      OmplPlanner reference(star);
      reference.Setup(q.checker);
      const PlanResult ref = reference.Solve(request, Termination(kRrtStarBudget));
      if (ref.ok()) {
        ++reference_count;
        ratio_vs_rrtstar.push_back(r.length / ref.length);
        ratio_by_method[r.message.empty() ? "sampling" : r.message].push_back(r.length /
                                                                              ref.length);
        within_slack += r.length <= kFeasibleLengthSlack * ref.length;
      }
    }

    if (g_no_nlopt) continue;
    NloptPlanner optimiser;
    optimiser.Setup(q.checker);
    clock.Restart();
    const PlanResult n = optimiser.Solve(request, Termination(kNloptBudget));
    nlopt_alone.Add(clock);
    ++nlopt_alone.total;
    nlopt_alone.solved += n.ok();

    SmoothPlanner combined;
    combined.set_roadmaps(roadmaps);
    combined.Setup(q.checker);
    clock.Restart();
    const PlanResult c = combined.Solve(request, Termination(kNloptBudget));
    both.Add(clock);
    ++both.total;
    both.solved += c.ok();

    if (r.ok() && r.path.size() > 2) {
      ++smoothing_tried;
      std::vector<JointTrajectory> trajs;
      for (Interpolation mode :
           {Interpolation::kCubic, Interpolation::kQuintic, Interpolation::kCubicSpline}) {
        TrajectoryOptions options;
        options.interpolation = mode;
        trajs.push_back(MakeTrajectory(q.checker->robot(), r.path, options).trajectory);
      }
      if (c.ok() && c.interpolation == PathInterpolation::kUniformCubicSpline) {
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

  std::printf("plan + simplify (budget %.0f ms each):\n", kPlanBudget * 1e3);
  ours.Print(!roadmaps.empty() ? "ours (direct, roadmap, detours, RRT)"
                               : "ours (direct, detours, RRTConnect)");
  ootb.Print("OMPL default (SimpleSetup)");
  std::printf("  paths found after the 10 ms budget (not counted as successes): ours %d, OMPL %d\n",
              ours_late, ootb_late);
  std::printf("  ours: %d of %d solved queries were the direct segment\n", direct,
              ours.solved + ours_late);
  for (const auto& [method, latencies] : by_method) {
    latencies.Print(("  ours, " + method).c_str());
  }
  std::printf("  OMPL default paths that collide between their checked states: %d of %d\n",
              ootb_colliding, ootb.solved);
  std::printf("  median path length [rad]: ours %.3f, OMPL default %.3f\n", Median(ours_length),
              Median(ootb_length));
  std::printf(
      "  vs RRT* (%.0f ms, %d queries): length ratio median %.4f, p99 %.4f; within 10%%: "
      "%.2f %%\n",
      kRrtStarBudget * 1e3, reference_count, Median(ratio_vs_rrtstar),
      Percentile(ratio_vs_rrtstar, 0.99), 100.0 * within_slack / std::max(reference_count, 1));
  for (const auto& [method, ratios] : ratio_by_method) {
    const auto within = std::count_if(ratios.begin(), ratios.end(),
                                      [](double r) { return r <= kFeasibleLengthSlack; });
    std::printf("    %-32s length ratio median %.4f, p90 %.4f; within 10%%: %.1f %% (%zu)\n",
                method.c_str(), Median(ratios), Percentile(ratios, 0.9),
                100.0 * within / std::max<size_t>(ratios.size(), 1), ratios.size());
  }
  if (g_no_nlopt) return;
  std::printf("trajectory optimisation (budget %.0f ms each):\n", kNloptBudget * 1e3);
  nlopt_alone.Print("NLopt alone (from the line)");
  both.Print("OMPL + NLopt (default)");
  std::printf(
      "smoothness on the %d non-direct paths (NLopt-smoothed: %d), medians over paths of "
      "the largest joint's peak:\n",
      smoothing_tried, smoothed_ok);
  std::printf("  %-16s %10s %14s %16s %16s %18s\n", "", "duration", "acc [rad/s2]", "jerk [rad/s3]",
              "acc @ common T", "jerk @ common T");
  const char* names[] = {"cubic (PCHIP)", "quintic", "cubic spline C2", "NLopt-smoothed"};
  const Smooth* all[] = {&cubic, &quintic, &spline, &smoothed};
  for (int k = 0; k < 4; ++k) {
    const Smooth& s = *all[k];
    std::printf("  %-16s %8.3f s %14.3f %16.2f %16.3f %18.2f\n", names[k], Median(s.duration),
                Median(s.acc), Median(s.jerk), Median(s.acc_at_common), Median(s.jerk_at_common));
  }
}

// Carrying motions: the lab's balls (config/colors.yaml radius_mm) [mm].
constexpr double kCarriedBallRadius = 10.0;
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
  for (const auto& map : BuildLabRoadmaps(kCarriedBallRadius, &summaries)) {
    with_held.push_back(map);
  }
  std::printf("\nCarrying a %.0f mm ball, set-up once per process:\n", kCarriedBallRadius);
  for (const RoadmapSummary& summary : summaries) {
    std::printf("  lab cell %s\n", summary.BriefReport().c_str());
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
      const PlanResult r = planner.Solve({*start, {*goal}, {}}, Termination(kPlanBudget));
      Latencies& l = variant == 0 ? alone : both;
      l.Add(clock);
      ++l.total;
      ok[variant] = r.ok() && l.us.back() <= kPlanBudget * 1e6;
      l.solved += ok[variant];
      length[variant] = r.length;
    }
    if (ok[0] && ok[1]) {
      ++solved_by_both;
      length_alone += length[0];
      length_both += length[1];
      longer += length[0] > kFeasibleLengthSlack * length[1];
    }
  }
  std::printf("  %d queries (%d joined by the straight segment skipped), budget %.0f ms:\n",
              alone.total, skipped_direct, kPlanBudget * 1e3);
  alone.Print("ours, empty-handed roadmaps only");
  both.Print("ours, + roadmaps holding the ball");
  std::printf(
      "  solved by both: %d; path length %.1f rad without the held-ball roadmaps, %.1f with; "
      "over 10%% longer without: %d\n",
      solved_by_both, length_alone, length_both, longer);
}

}  // namespace
}  // namespace pickplace::motion::bench

int main(int argc, char** argv) {
  using namespace pickplace::motion::bench;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--queries=", 10) == 0) g_queries = std::atoi(argv[i] + 10);
    if (std::strcmp(argv[i], "--plan_only") == 0) g_plan_only = true;
    if (std::strcmp(argv[i], "--no_roadmap") == 0) g_no_roadmap = true;
    if (std::strcmp(argv[i], "--ours_only") == 0) g_ours_only = g_plan_only = true;
    if (std::strcmp(argv[i], "--no_nlopt") == 0) g_no_nlopt = true;
    if (std::strncmp(argv[i], "--reference_queries=", 20) == 0) {
      g_reference_queries = std::atoi(argv[i] + 20);
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  RunStudy();
  if (!g_no_roadmap) RunCarryStudy();
  return 0;
}
