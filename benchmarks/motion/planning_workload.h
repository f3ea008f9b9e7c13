// The planning benchmarks' workload: random feasible queries in the lab cell, each with 0..10
// extra random obstacles (query i has i % 11), start and goal random valid configurations, kept
// only when a planner with a generous budget connects them (so every query is feasible).
#pragma once

#include <memory>
#include <random>
#include <vector>

#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/testing/motion_worlds.h"

namespace pickplace::motion::bench {

inline constexpr uint64_t kPlanningSeed = 20261213;
inline constexpr int kMaxExtraObstacles = 10;
// Budget of the planner that certifies a query feasible [s].
inline constexpr double kFeasibilityBudget = 1.0;

struct PlanningQuery {
  std::shared_ptr<const CollisionChecker> checker;
  JointVector start, goal;
  int extra_obstacles = 0;
};

inline const RobotModel& Rbe3001Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

inline std::vector<PlanningQuery> MakePlanningQueries(int count, uint64_t seed = kPlanningSeed) {
  std::vector<PlanningQuery> queries;
  // The sampling planner alone (as when the workload was defined): detours would admit the same
  // feasible queries, but the set must not change with the planner being measured. OMPL is seeded
  // (when this is the process's first planner; OMPL seeds globally) so certification repeats.
  OmplPlannerOptions certifier_options;
  certifier_options.try_detours = false;
  certifier_options.seed = seed;
  OmplPlanner certifier(certifier_options);
  for (uint64_t draw = 0; static_cast<int>(queries.size()) < count; ++draw) {
    // Each draw its own stream: a world redrawn because certification failed (it is timed, so a
    // hard query can pass in one run and not in another) changes no other query.
    std::mt19937_64 rng(seed + draw);
    PlanningQuery q;
    q.extra_obstacles = static_cast<int>(queries.size()) % (kMaxExtraObstacles + 1);
    CollisionWorld world = testing::LabWorld();
    testing::AddRandomObstacles(&world, q.extra_obstacles, rng);
    auto checker = std::make_shared<CollisionChecker>(Rbe3001Model(), std::move(world));
    certifier.Setup(checker);
    // A world whose obstacles leave no room for the queries is redrawn.
    for (int attempt = 0; attempt < 20; ++attempt) {
      const std::optional<JointVector> start = testing::RandomValidConfiguration(*checker, rng);
      const std::optional<JointVector> goal = testing::RandomValidConfiguration(*checker, rng);
      if (!start || !goal) break;
      q.start = *start;
      q.goal = *goal;
      if (certifier.Solve({q.start, {q.goal}, {}}, Deadline(kFeasibilityBudget)).ok()) {
        q.checker = checker;
        break;
      }
    }
    if (q.checker != nullptr) queries.push_back(q);
  }
  return queries;
}

}  // namespace pickplace::motion::bench
