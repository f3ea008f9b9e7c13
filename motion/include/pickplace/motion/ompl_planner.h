// Sampling-based planning in joint space with OMPL (RRTConnect by default), then OMPL's path
// simplification. The state space is the joint-limit box; states are checked with
// CollisionChecker::IsValid and motions with its continuous check.
//
//   OmplPlanner planner;                      // OmplPlannerOptions{} defaults
//   planner.Setup(checker);
//   const PlanSummary r = planner.Solve({q_start, {q_goal}}, Deadline(0.01));
//
// Before growing trees it tries the straight segment from the start to each goal (most queries
// in an uncluttered cell need nothing else), then, when one is set and covers the checker, a
// roadmap of the static cell searched lazily for the query's own obstacles (set_roadmap, or
// set_roadmaps for a coarse one and finer fallbacks; roadmap.h), then a few fixed detours
// (DetourPaths); the result's stage says which (PlanStage). The deadline is evaluated in the
// calling thread: OMPL's solve(double) would start a watchdog thread for budgets >= 1 s.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "pickplace/motion/planner.h"

namespace pickplace::motion {

enum class OmplAlgorithm {
  kRRTConnect,  // bidirectional RRT (Kuffner & LaValle 2000): fast, not optimal
  kRRTstar,     // asymptotically optimal; uses the whole budget when `optimize`
  kPRM,
  kKPIECE1,
  kBiEST,
};
const char* ToString(OmplAlgorithm algorithm);  // OMPL's class name, e.g. "RRTConnect"

struct OmplPlannerOptions {
  OmplAlgorithm algorithm = OmplAlgorithm::kRRTConnect;
  // Longest edge a tree adds [rad]; 0 keeps OMPL's default (a fifth of the space's extent).
  double range = 0.0;
  // First try the straight segment from the start to each goal, nearest goal first.
  bool try_direct = true;
  // Then (after the roadmap, when one is set) a few fixed detours through one or two waypoints,
  // shortest first, each segment checked continuously like the straight one (DetourPaths): turn the
  // yaw first or last, or lift to `lift_pitch`, turn there and descend. Over a table most queries
  // the straight segment misses fall to one of them in a few checks. Detours are returned as
  // they are (simplifying them does not bring them closer to RRT*'s lengths).
  bool try_detours = true;
  // After the straight segment, search the roadmaps set (set_roadmaps) that cover the checker;
  // a roadmap's path is then simplified as the trees' are.
  bool try_roadmap = true;
  // (J2, J3) of the lifted posture the lift detours turn at [rad]: the upper arm upright and the
  // forearm raised 60 deg (the RBE3001's camera-clear pitch, PickPlaceOptions::camera_clear_q).
  Eigen::Vector2d lift_pitch = Eigen::Vector2d(0.0, -1.0471975511965976);
  // Simplify the roadmaps' and the trees' paths: reduceVertices, then shortcutPath (OMPL's
  // PathSimplifier), once each.
  bool simplify = true;
  // Anytime planners (RRT*): keep improving until the deadline instead of returning the first
  // solution.
  bool optimize = false;
  // Seed of OMPL's random number generator, set once per process before the first planner is
  // made (OMPL seeds globally); 0 leaves OMPL's own seeding.
  unsigned long seed = 0;

  bool IsValid(std::string* why) const;
};

// A candidate path from `start` to `goal` (both included).
struct Detour {
  DetourKind kind;
  std::vector<JointVector> path;
};
// The detours OmplPlanner tries, shortest (joint-space length) first. Every waypoint is within
// the joint limits: it takes its joints from the start, the goal or the lift pitch, which is
// clamped into the limits.
std::vector<Detour> DetourPaths(const RobotModel& model, const JointVector& start,
                                const JointVector& goal, const Eigen::Vector2d& lift_pitch);

class Roadmap;
class RoadmapSearch;

class OmplPlanner : public Planner {
 public:
  explicit OmplPlanner(const OmplPlannerOptions& options = OmplPlannerOptions());
  ~OmplPlanner() override;

  std::string name() const override;
  void Setup(std::shared_ptr<const CollisionChecker> checker) override;
  PlanSummary Solve(const PlanningRequest& request, const Deadline& deadline) override;
  void Clear() override;

  const OmplPlannerOptions& options() const { return options_; }

  // A roadmap of the static cell (may be null: none), shared between planners. It is used for a
  // checker it covers (Roadmap::Covers: the checker's world starts with the roadmap's); call
  // before Setup(), or Setup() again after.
  void set_roadmap(std::shared_ptr<const Roadmap> roadmap);
  // Roadmaps of the static cell, coarse to fine (a null entry is skipped): each is searched
  // only when the ones before it hold no path for the query or do not cover its checker. A
  // coarse roadmap answers most queries fastest; a fine one holds the narrow passages that many
  // added obstacles leave and the coarse one has no node in; one built holding a ball answers
  // the carrying motions an empty-handed one does not cover. The result's stage and roadmap
  // index say which found the path.
  void set_roadmaps(std::vector<std::shared_ptr<const Roadmap>> roadmaps);
  // Why a roadmap is not used with the current checker ("roadmap 2: ..." when several are set):
  // "" when every one set is used or none is set.
  const std::string& roadmap_unused_reason() const { return roadmap_unused_reason_; }

 private:
  struct Impl;
  void Rebuild();
  // Simplifies a path of straight segments in place (options_.simplify).
  void Simplify(std::vector<JointVector>* waypoints) const;
  OmplPlannerOptions options_;
  std::shared_ptr<const CollisionChecker> checker_;
  std::unique_ptr<Impl> impl_;
  std::vector<std::shared_ptr<const Roadmap>> roadmaps_;
  // One per roadmap, for checker_; null where the roadmap does not cover it.
  std::vector<std::unique_ptr<RoadmapSearch>> roadmap_searches_;
  std::string roadmap_unused_reason_;
};

}  // namespace pickplace::motion
