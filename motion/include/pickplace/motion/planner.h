// The planner interface (after OMPL's ompl::base::Planner): set up on a collision checker, solve
// a request before a deadline, clear between unrelated queries.
//
//   std::unique_ptr<Planner> planner = MakePlanner(PlannerKind::kOmpl);
//   planner->Setup(checker);                                // shared_ptr<const CollisionChecker>
//   PlanningRequest request{q_start, {q_goal}};
//   const PlanSummary r = planner->Solve(request, Deadline(0.01));   // a 10 ms budget
//   if (!r.ok()) spdlog::warn("{}", r.message);             // "goal in collision: gripper vs ..."
//   r.stage;                                                // PlanStage::kDirect, kRoadmap, ...
//
// Implementations: OmplPlanner (ompl_planner.h, sampling-based, then path simplification),
// NloptPlanner (nlopt_planner.h, trajectory optimisation) and SmoothPlanner (smooth_planner.h,
// the default: OMPL for a feasible path, NLopt to smooth it). Every path a planner returns is
// valid as the result says it should be interpolated (PathCurve), checked continuously.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/robot_model.h"

namespace pickplace::motion {

enum class PlanTermination {
  kSuccess,
  kStartOutsideLimits,  // the start violates a joint limit
  kStartInCollision,    // the start is closer to something than its margin
  kGoalUnreachable,     // no joint angles put the tool at the goal position (out of reach)
  kGoalOutsideLimits,   // every goal configuration violates a joint limit
  kGoalInCollision,     // every goal configuration within the limits is in collision
  kNoPathWithinBudget,  // the planner found no valid path before the deadline
};
const char* ToString(PlanTermination termination);  // "success", "start outside limits", ...

// How consecutive waypoints of a path are joined.
enum class PathCurve {
  kLinear,              // straight joint-space segments (each one checked)
  kUniformCubicSpline,  // the C2 cubic spline through the waypoints at uniform parameter
                        // spacing, zero velocity at both ends (what NloptPlanner optimises)
};
const char* ToString(PathCurve curve);

// Which stage of a planner found the path.
enum class PlanStage {
  kNone,          // no path (the planner failed)
  kDirect,        // the straight segment from the start to the goal
  kRoadmap,       // a roadmap of the static cell, searched lazily (PlanSummary::roadmap: which)
  kDetour,        // one of the fixed detours (PlanSummary::detour: which)
  kSampling,      // the sampling planner (OmplPlannerOptions::algorithm)
  kOptimization,  // NLopt's spline, from the straight line or a given path
};
const char* ToString(PlanStage stage);  // "none", "direct", "roadmap", ...

// The fixed detours OmplPlanner tries (DetourPaths, ompl_planner.h).
enum class DetourKind {
  kYawFirst,         // turn the yaw, then the pitches
  kYawLast,          // the pitches, then the yaw
  kLiftThenTurn,     // lift, then turn and descend together
  kTurnAndLift,      // turn and lift together, then descend
  kLiftTurnDescend,  // lift, turn, descend
};
const char* ToString(DetourKind kind);  // "yaw first", ...

// When a solve must stop: after a time budget, or earlier when `stop` says so. Evaluated by the
// solver in its own thread, never by a watchdog thread.
class Deadline {
 public:
  explicit Deadline(double budget_s, std::function<bool()> stop = nullptr);
  bool operator()() const;
  double budget_s() const { return budget_s_; }
  double RemainingSeconds() const;

 private:
  using Clock = std::chrono::steady_clock;
  double budget_s_;
  Clock::time_point deadline_;
  std::function<bool()> stop_;
};

struct PlanningRequest {
  JointVector start = JointVector::Zero();  // [rad]
  std::vector<JointVector> goals;           // any one of them will do [rad]
  // An initial path start..goal for planners that refine one (NloptPlanner); empty: none.
  std::vector<JointVector> initial_path;
};

struct PlanSummary {
  PlanTermination termination = PlanTermination::kNoPathWithinBudget;
  // Why the planner failed, or why a success is less than asked (SmoothPlanner: the smoothing
  // failed and the feasible path is kept); empty otherwise.
  std::string message;
  std::string planner;                 // name of the planner that produced it
  PlanStage stage = PlanStage::kNone;  // which of its stages found the path
  int roadmap = -1;                    // kRoadmap: index in the planner's roadmaps (0: the first)
  DetourKind detour = DetourKind::kYawFirst;  // kDetour: which one
  std::vector<JointVector> path;              // waypoints from the start to the reached goal [rad]
  PathCurve curve = PathCurve::kLinear;
  int goal_index = -1;           // which request goal was reached
  double length = 0.0;           // joint-space length of the waypoint polyline [rad]
  double solve_time_s = 0.0;     // finding a path
  double simplify_time_s = 0.0;  // simplifying or smoothing it
  double total_time_s = 0.0;     // the whole Solve() call

  bool ok() const { return termination == PlanTermination::kSuccess; }
  // The stage with its detail: "direct", "roadmap 2" (counted from 1), "detour yaw first",
  // "sampling", "optimization"; "none" on failure.
  std::string StageName() const;
  // One line, e.g. "success (ompl RRTConnect, roadmap 1): 4 waypoints, 2.31 rad, 38 us".
  std::string BriefReport() const;
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string name() const = 0;
  // Binds the planner to a robot and world. Call again after the checker's world changes.
  virtual void Setup(std::shared_ptr<const CollisionChecker> checker) = 0;
  // Plans from request.start to one of request.goals. Invalid starts and goals are reported
  // (ValidateRequest), not thrown; malformed requests (no goals, NaN) throw pickplace::Error.
  virtual PlanSummary Solve(const PlanningRequest& request, const Deadline& deadline) = 0;
  // Forgets what earlier queries built (trees, roadmaps).
  virtual void Clear() = 0;
};

// Checks the start and goals of a request against the checker: nullopt when the start is valid
// and at least one goal is; otherwise the failure, with the reason, credited to `planner`.
// `valid_goals` receives the indices of the valid goals, nearest the start (joint-space distance)
// first.
std::optional<PlanSummary> ValidateRequest(const CollisionChecker& checker,
                                           const PlanningRequest& request,
                                           const std::string& planner,
                                           std::vector<int>* valid_goals);

// Goal configurations for a tool position: every IK solution within the limits, nearest
// `q_near` first. A failure (unreachable, outside the limits) comes back with its reason.
struct PositionGoals {
  PlanTermination termination = PlanTermination::kSuccess;
  std::string message;
  std::vector<JointVector> goals;
};
PositionGoals GoalsForPosition(const RobotModel& model, const Eigen::Vector3d& p_base,
                               const JointVector& q_near);

// Joint-space length of a polyline [rad].
double PathLength(const std::vector<JointVector>& path);

}  // namespace pickplace::motion
