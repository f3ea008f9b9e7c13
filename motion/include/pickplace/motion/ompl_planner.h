// Sampling-based planning in joint space with OMPL (RRTConnect by default), then OMPL's path
// simplification. The state space is the joint-limit box; states are checked with
// CollisionChecker::IsValid and motions with its continuous check.
//
//   OmplPlanner planner;                      // OmplPlannerOptions{} defaults
//   planner.Setup(checker);
//   const PlanSummary r = planner.Solve({q_start, {q_goal}}, Deadline(0.01));
//
// Before growing trees it tries the straight segment to each goal, then the roadmaps of the static
// cell that cover the checker (set_roadmaps, roadmap.h), then a few fixed detours (DetourPaths);
// the result's stage says which. The deadline is evaluated in the calling thread (OMPL's
// solve(double) would start a watchdog thread for budgets >= 1 s).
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
  // Then search the roadmaps set (set_roadmaps) that cover the checker.
  bool try_roadmap = true;
  // Then a few fixed detours through one or two waypoints, shortest first (DetourPaths): turn the
  // yaw first or last, or lift to `lift_pitch`, turn there and descend. Returned as they are.
  bool try_detours = true;
  // (J2, J3) of the lifted posture the lift detours turn at [rad]: the upper arm upright and the
  // forearm raised 60 deg (the RBE3001's camera-clear pitch, PickPlaceOptions::camera_clear_q).
  Eigen::Vector2d lift_pitch = Eigen::Vector2d(0.0, -1.0471975511965976);
  // Simplify the roadmaps' and the trees' paths (PathSimplifier: reduceVertices, shortcutPath).
  bool simplify = true;
  // Anytime planners (RRT*): improve until the deadline instead of returning the first solution.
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

  // Roadmaps of the static cell, shared between planners, coarse to fine (a null entry is
  // skipped): each is searched only when the ones before it hold no path or do not cover the
  // checker (Roadmap::Covers). A coarse one answers most queries fastest, a fine one holds the
  // narrow passages, one built holding a ball serves carrying motions. Call before Setup(), or
  // Setup() again after.
  void set_roadmaps(std::vector<std::shared_ptr<const Roadmap>> roadmaps);
  void set_roadmap(std::shared_ptr<const Roadmap> roadmap) { set_roadmaps({std::move(roadmap)}); }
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
