#include "pickplace/motion/planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/inverse_kinematics.h"

namespace pickplace::motion {
namespace {

std::string DegText(const JointVector& q) {
  return fmt::format("({:.2f}, {:.2f}, {:.2f}) deg", RadToDeg(q[0]), RadToDeg(q[1]),
                     RadToDeg(q[2]));
}

std::string ViolatedJoints(const RobotModel& model, const JointVector& q) {
  std::string text;
  const unsigned violations = model.LimitViolations(q);
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(violations & (1u << i))) continue;
    const JointSpec& j = model.joint(i);
    if (!text.empty()) text += ", ";
    text += fmt::format("{} at {:.2f} deg outside [{:.1f}, {:.1f}]", j.name, RadToDeg(q[i]),
                        RadToDeg(j.min), RadToDeg(j.max));
  }
  return text;
}

PlanSummary Failure(PlanTermination termination, std::string message, const std::string& planner) {
  PlanSummary r;
  r.planner = planner;
  r.termination = termination;
  r.message = std::move(message);
  return r;
}

}  // namespace

const char* ToString(PlanTermination termination) {
  switch (termination) {
    case PlanTermination::kSuccess:
      return "success";
    case PlanTermination::kStartOutsideLimits:
      return "start outside limits";
    case PlanTermination::kStartInCollision:
      return "start in collision";
    case PlanTermination::kGoalUnreachable:
      return "goal unreachable";
    case PlanTermination::kGoalOutsideLimits:
      return "goal outside limits";
    case PlanTermination::kGoalInCollision:
      return "goal in collision";
    case PlanTermination::kNoPathWithinBudget:
      return "no path within budget";
  }
  return "?";
}

const char* ToString(PlanStage stage) {
  switch (stage) {
    case PlanStage::kNone:
      return "none";
    case PlanStage::kDirect:
      return "direct";
    case PlanStage::kRoadmap:
      return "roadmap";
    case PlanStage::kDetour:
      return "detour";
    case PlanStage::kSampling:
      return "sampling";
    case PlanStage::kOptimization:
      return "optimization";
  }
  return "?";
}

const char* ToString(DetourKind kind) {
  switch (kind) {
    case DetourKind::kYawFirst:
      return "yaw first";
    case DetourKind::kYawLast:
      return "yaw last";
    case DetourKind::kLiftThenTurn:
      return "lift, then turn and descend";
    case DetourKind::kTurnAndLift:
      return "turn and lift, then descend";
    case DetourKind::kLiftTurnDescend:
      return "lift, turn, descend";
  }
  return "?";
}

const char* ToString(PathCurve curve) {
  return curve == PathCurve::kLinear ? "linear" : "uniform cubic spline";
}

Deadline::Deadline(double budget_s, std::function<bool()> stop)
    : budget_s_(budget_s), stop_(std::move(stop)) {
  if (!(budget_s >= 0.0) || !std::isfinite(budget_s)) {
    throw Error(
        fmt::format("deadline: the time budget must be finite and >= 0 s, got {}", budget_s));
  }
  deadline_ = Clock::now() +
              std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(budget_s));
}

bool Deadline::operator()() const {
  return Clock::now() >= deadline_ || (stop_ != nullptr && stop_());
}

double Deadline::RemainingSeconds() const {
  return std::max(0.0, std::chrono::duration<double>(deadline_ - Clock::now()).count());
}

std::string PlanSummary::StageName() const {
  switch (stage) {
    case PlanStage::kRoadmap:
      return fmt::format("roadmap {}", roadmap + 1);
    case PlanStage::kDetour:
      return fmt::format("detour {}", ToString(detour));
    default:
      return ToString(stage);
  }
}

std::string PlanSummary::BriefReport() const {
  if (!ok()) return fmt::format("{} ({}): {}", ToString(termination), planner, message);
  return fmt::format("success ({}, {}): {} waypoints ({}), {:.3f} rad, {:.0f} us{}", planner,
                     StageName(), path.size(), ToString(curve), length, total_time_s * 1e6,
                     message.empty() ? "" : "; " + message);
}

std::optional<PlanSummary> ValidateRequest(const CollisionChecker& checker,
                                           const PlanningRequest& request,
                                           const std::string& planner,
                                           std::vector<int>* valid_goals) {
  const RobotModel& model = checker.robot();
  if (request.goals.empty()) throw Error("planning request: no goal configurations");
  if (!request.start.allFinite()) throw Error("planning request: the start is not finite");
  for (size_t i = 0; i < request.goals.size(); ++i) {
    if (!request.goals[i].allFinite()) {
      throw Error(fmt::format("planning request: goal {} is not finite", i));
    }
  }
  if (!model.WithinLimits(request.start)) {
    return Failure(
        PlanTermination::kStartOutsideLimits,
        fmt::format("start {}: {}", DegText(request.start), ViolatedJoints(model, request.start)),
        planner);
  }
  if (!checker.IsValid(request.start)) {
    return Failure(PlanTermination::kStartInCollision,
                   fmt::format("start {}: {}", DegText(request.start),
                               checker.Describe(checker.Clearance(request.start))),
                   planner);
  }
  valid_goals->clear();
  int first_in_limits = -1;
  for (int i = 0; i < static_cast<int>(request.goals.size()); ++i) {
    const JointVector& goal = request.goals[i];
    if (!model.WithinLimits(goal)) continue;
    if (first_in_limits < 0) first_in_limits = i;
    if (checker.IsValid(goal)) valid_goals->push_back(i);
  }
  if (!valid_goals->empty()) {
    std::sort(valid_goals->begin(), valid_goals->end(), [&](int a, int b) {
      return (request.goals[a] - request.start).squaredNorm() <
             (request.goals[b] - request.start).squaredNorm();
    });
    return std::nullopt;
  }
  if (first_in_limits < 0) {
    const JointVector& goal = request.goals.front();
    return Failure(PlanTermination::kGoalOutsideLimits,
                   fmt::format("goal {}: {}", DegText(goal), ViolatedJoints(model, goal)), planner);
  }
  const JointVector& goal = request.goals[first_in_limits];
  return Failure(PlanTermination::kGoalInCollision,
                 fmt::format("goal {}{}: {}", DegText(goal),
                             request.goals.size() > 1 ? " (and every other goal)" : "",
                             checker.Describe(checker.Clearance(goal))),
                 planner);
}

PositionGoals GoalsForPosition(const RobotModel& model, const Eigen::Vector3d& p_base,
                               const JointVector& q_near) {
  PositionGoals goals;
  if (!p_base.allFinite()) throw Error("goal position is not finite");
  const IkSummary ik = SolveIk(model, p_base, q_near);
  const std::string where =
      fmt::format("tool at ({:.1f}, {:.1f}, {:.1f}) mm", p_base.x(), p_base.y(), p_base.z());
  if (ik.termination == IkTermination::kOutOfReach) {
    goals.termination = PlanTermination::kGoalUnreachable;
    goals.message = fmt::format("{}: {}", where, ik.message);
    return goals;
  }
  if (ik.termination == IkTermination::kOutsideJointLimits) {
    goals.termination = PlanTermination::kGoalOutsideLimits;
    goals.message = fmt::format("{}: {}", where, ik.message);
    return goals;
  }
  for (const IkSolution& s : ik.Solutions()) {
    if (s.within_limits()) goals.goals.push_back(s.q);
  }
  return goals;
}

double PathLength(const std::vector<JointVector>& path) {
  double length = 0.0;
  for (size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  return length;
}

}  // namespace pickplace::motion
