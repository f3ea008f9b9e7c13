// The planner interface (after OMPL's ompl::base::Planner): set up on a collision checker, solve
// a request under a termination condition, clear between unrelated queries.
//
//   std::unique_ptr<Planner> planner = MakePlanner(PlannerKind::kOmpl);
//   planner->Setup(checker);                                // shared_ptr<const CollisionChecker>
//   PlanningRequest request{q_start, {q_goal}};
//   const PlanResult r = planner->Solve(request, Termination(0.01));   // a 10 ms budget
//   if (!r.ok()) spdlog::warn("{}", r.message);             // "goal in collision: gripper vs ..."
//
// Implementations: OmplPlanner (ompl_planner.h, sampling-based, then path simplification),
// NloptPlanner (nlopt_planner.h, trajectory optimisation) and SmoothPlanner (smooth_planner.h,
// the default: OMPL for a feasible path, NLopt to smooth it). Every path a planner returns is
// valid as the result says it should be interpolated (PathInterpolation), checked continuously.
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

enum class PlanStatus {
  kSuccess,
  kStartOutsideLimits,  // the start violates a joint limit
  kStartInCollision,    // the start is closer to something than its margin
  kGoalUnreachable,     // no joint angles put the tool at the goal position (out of reach)
  kGoalOutsideLimits,   // every goal configuration violates a joint limit
  kGoalInCollision,     // every goal configuration within the limits is in collision
  kNoPathWithinBudget,  // the planner found no valid path before the termination condition
};
const char* ToString(PlanStatus status);  // "success", "start outside limits", ...

// How consecutive waypoints of a path are joined.
enum class PathInterpolation {
  kLinear,              // straight joint-space segments (each one checked)
  kUniformCubicSpline,  // the C2 cubic spline through the waypoints at uniform parameter
                        // spacing, zero velocity at both ends (what NloptPlanner optimises)
};
const char* ToString(PathInterpolation interpolation);

// When a solve must stop: after a time budget, or earlier when `stop` says so. Evaluated by the
// solver in its own thread, never by a watchdog thread.
class Termination {
 public:
  explicit Termination(double budget_s, std::function<bool()> stop = nullptr);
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

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPathWithinBudget;
  std::string message;            // why, when not successful; how, when successful
  std::string planner;            // name of the planner that produced it
  std::vector<JointVector> path;  // waypoints from the start to the reached goal [rad]
  PathInterpolation interpolation = PathInterpolation::kLinear;
  int goal_index = -1;           // which request goal was reached
  double length = 0.0;           // joint-space length of the waypoint polyline [rad]
  double solve_time_s = 0.0;     // finding a path
  double simplify_time_s = 0.0;  // simplifying or smoothing it
  double total_time_s = 0.0;     // the whole Solve() call

  bool ok() const { return status == PlanStatus::kSuccess; }
  // One line, e.g. "success (ompl RRTConnect): 4 waypoints, 2.31 rad, 38 us".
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
  virtual PlanResult Solve(const PlanningRequest& request, const Termination& termination) = 0;
  // Forgets what earlier queries built (trees, roadmaps).
  virtual void Clear() = 0;
};

// Checks the start and goals of a request against the checker: nullopt when the start is valid
// and at least one goal is; otherwise the failure, with the reason. `valid_goals` receives the
// indices of the valid goals, nearest the start (joint-space distance) first.
std::optional<PlanResult> ValidateRequest(const CollisionChecker& checker,
                                          const PlanningRequest& request,
                                          std::vector<int>* valid_goals);

// Goal configurations for a tool position: every IK solution within the limits, nearest
// `q_near` first. A failure (unreachable, outside the limits) comes back with its reason.
struct PositionGoals {
  PlanStatus status = PlanStatus::kSuccess;
  std::string message;
  std::vector<JointVector> goals;
};
PositionGoals GoalsForPosition(const RobotModel& model, const Eigen::Vector3d& p_base,
                               const JointVector& q_near);

// Joint-space length of a polyline [rad].
double PathLength(const std::vector<JointVector>& path);

}  // namespace pickplace::motion
