#include "pickplace/motion/ompl_planner.h"

#include <fmt/format.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <array>
#include <limits>
#include <mutex>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/roadmap.h"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace pickplace::motion {
namespace {

constexpr std::array<std::pair<OmplAlgorithm, const char*>, 5> kAlgorithmNames = {{
    {OmplAlgorithm::kRRTConnect, "RRTConnect"},
    {OmplAlgorithm::kRRTstar, "RRTstar"},
    {OmplAlgorithm::kPRM, "PRM"},
    {OmplAlgorithm::kKPIECE1, "KPIECE1"},
    {OmplAlgorithm::kBiEST, "BiEST"},
}};

// Largest range a user may set [rad]: the diagonal of any joint box within [-pi, pi]^3.
constexpr double kMaxRange = 11.0;

JointVector ToJoints(const ob::State* state) {
  const auto* s = state->as<ob::RealVectorStateSpace::StateType>();
  return JointVector(s->values[0], s->values[1], s->values[2]);
}

void FromJoints(const JointVector& q, ob::State* state) {
  auto* s = state->as<ob::RealVectorStateSpace::StateType>();
  for (int i = 0; i < kNumJoints; ++i) s->values[i] = q[i];
}

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const CollisionChecker* checker)
      : ob::StateValidityChecker(si), checker_(checker) {}
  bool isValid(const ob::State* state) const override { return checker_->IsValid(ToJoints(state)); }

 private:
  const CollisionChecker* checker_;
};

// OMPL's motion validator interface on the continuous check.
class ContinuousMotion : public ob::MotionValidator {
 public:
  ContinuousMotion(const ob::SpaceInformationPtr& si, const CollisionChecker* checker)
      : ob::MotionValidator(si), checker_(checker) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = checker_->IsMotionValid(ToJoints(s1), ToJoints(s2));
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    double s = 0.0;
    const JointVector a = ToJoints(s1);
    const JointVector b = ToJoints(s2);
    const bool ok = checker_->IsMotionValid(a, b, &s);
    if (!ok) {
      if (last_valid.first != nullptr) FromJoints(a + s * (b - a), last_valid.first);
      last_valid.second = s;
      invalid_++;
    } else {
      valid_++;
    }
    return ok;
  }

 private:
  const CollisionChecker* checker_;
};

void SilenceAndSeedOmpl(unsigned long seed) {
  static std::once_flag once;
  std::call_once(once, [seed]() {
    // OMPL logs every solve at INFO, and warns that setup() is called again on every solve (it
    // must be: a new problem definition each time); the project logs what matters itself.
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    if (seed != 0) ompl::RNG::setSeed(seed);
  });
}

// Whether every waypoint and segment of `path` is valid, the waypoints first (a configuration
// check is far cheaper than a motion check).
bool PathValid(const CollisionChecker& checker, const std::vector<JointVector>& path) {
  for (size_t k = 1; k + 1 < path.size(); ++k) {
    if (!checker.IsValid(path[k])) return false;
  }
  for (size_t k = 1; k < path.size(); ++k) {
    if (!checker.IsMotionValid(path[k - 1], path[k])) return false;
  }
  return true;
}

}  // namespace

std::vector<Detour> DetourPaths(const RobotModel& model, const JointVector& start,
                                const JointVector& goal, const Eigen::Vector2d& lift_pitch) {
  const auto with = [](double yaw, const Eigen::Vector2d& pitch) {
    return JointVector(yaw, pitch[0], pitch[1]);
  };
  Eigen::Vector2d lift = lift_pitch;
  for (int i = 0; i < 2; ++i) {
    lift[i] = std::clamp(lift[i], model.joint(i + 1).min, model.joint(i + 1).max);
  }
  const Eigen::Vector2d start_pitch = start.tail<2>();
  const Eigen::Vector2d goal_pitch = goal.tail<2>();
  std::vector<Detour> detours = {
      {DetourKind::kYawFirst, {start, with(goal[0], start_pitch), goal}},
      {DetourKind::kYawLast, {start, with(start[0], goal_pitch), goal}},
      {DetourKind::kLiftThenTurn, {start, with(start[0], lift), goal}},
      {DetourKind::kTurnAndLift, {start, with(goal[0], lift), goal}},
      {DetourKind::kLiftTurnDescend, {start, with(start[0], lift), with(goal[0], lift), goal}},
  };
  std::stable_sort(detours.begin(), detours.end(), [](const Detour& a, const Detour& b) {
    return PathLength(a.path) < PathLength(b.path);
  });
  return detours;
}

const char* ToString(OmplAlgorithm algorithm) {
  for (const auto& [a, name] : kAlgorithmNames) {
    if (a == algorithm) return name;
  }
  return "?";
}

bool OmplPlannerOptions::IsValid(std::string* why) const {
  if (!(range >= 0.0 && range <= kMaxRange)) {
    *why = fmt::format("range must be in [0, {}] rad, got {}", kMaxRange, range);
    return false;
  }
  if (!lift_pitch.allFinite()) {
    *why = fmt::format("lift_pitch must be finite, got ({}, {}) rad", lift_pitch[0], lift_pitch[1]);
    return false;
  }
  return true;
}

struct OmplPlanner::Impl {
  ob::SpaceInformationPtr si;
  ob::PlannerPtr planner;
  std::shared_ptr<og::PathSimplifier> simplifier;
};

OmplPlanner::OmplPlanner(const OmplPlannerOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("OmplPlannerOptions: " + why);
  SilenceAndSeedOmpl(options_.seed);
}

OmplPlanner::~OmplPlanner() = default;

std::string OmplPlanner::name() const {
  return fmt::format("ompl {}", ToString(options_.algorithm));
}

void OmplPlanner::Setup(std::shared_ptr<const CollisionChecker> checker) {
  if (checker == nullptr) throw Error("OmplPlanner::Setup: no collision checker");
  checker_ = std::move(checker);
  Rebuild();
  roadmap_searches_.clear();
  roadmap_unused_reason_.clear();
  for (size_t k = 0; k < roadmaps_.size(); ++k) {
    std::unique_ptr<RoadmapSearch>& search = roadmap_searches_.emplace_back();
    std::string why;
    if (roadmaps_[k] == nullptr) continue;
    if (roadmaps_[k]->Covers(*checker_, &why)) {
      search = std::make_unique<RoadmapSearch>(roadmaps_[k], checker_);
    } else if (roadmap_unused_reason_.empty()) {
      roadmap_unused_reason_ =
          roadmaps_.size() == 1 ? why : fmt::format("roadmap {}: {}", k + 1, why);
    }
  }
}

void OmplPlanner::set_roadmaps(std::vector<std::shared_ptr<const Roadmap>> roadmaps) {
  roadmaps_ = std::move(roadmaps);
  if (checker_ != nullptr) Setup(checker_);
}

void OmplPlanner::Rebuild() {
  if (checker_ == nullptr) return;
  auto impl = std::make_unique<Impl>();
  const RobotModel& model = checker_->robot();
  auto space = std::make_shared<ob::RealVectorStateSpace>(kNumJoints);
  ob::RealVectorBounds bounds(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) {
    bounds.setLow(i, model.joint(i).min);
    bounds.setHigh(i, model.joint(i).max);
  }
  space->setBounds(bounds);
  impl->si = std::make_shared<ob::SpaceInformation>(space);
  impl->si->setStateValidityChecker(std::make_shared<Validity>(impl->si, checker_.get()));
  impl->si->setMotionValidator(std::make_shared<ContinuousMotion>(impl->si, checker_.get()));
  impl->si->setup();

  switch (options_.algorithm) {
    case OmplAlgorithm::kRRTConnect:
      impl->planner = std::make_shared<og::RRTConnect>(impl->si);
      break;
    case OmplAlgorithm::kRRTstar:
      impl->planner = std::make_shared<og::RRTstar>(impl->si);
      break;
    case OmplAlgorithm::kPRM:
      impl->planner = std::make_shared<og::PRM>(impl->si);
      break;
    case OmplAlgorithm::kKPIECE1:
      impl->planner = std::make_shared<og::KPIECE1>(impl->si);
      break;
    case OmplAlgorithm::kBiEST:
      impl->planner = std::make_shared<og::BiEST>(impl->si);
      break;
  }
  if (options_.range > 0.0 && impl->planner->params().hasParam("range")) {
    impl->planner->params().setParam("range", fmt::format("{}", options_.range));
  }
  impl->simplifier = std::make_shared<og::PathSimplifier>(impl->si);
  impl_ = std::move(impl);
}

void OmplPlanner::Simplify(std::vector<JointVector>* waypoints) const {
  if (!options_.simplify) return;
  og::PathGeometric path(impl_->si);
  ob::ScopedState<> state(impl_->si->getStateSpace());
  for (const JointVector& q : *waypoints) {
    FromJoints(q, state.get());
    path.append(state.get());
  }
  impl_->simplifier->reduceVertices(path);
  impl_->simplifier->shortcutPath(path);
  waypoints->clear();
  for (size_t i = 0; i < path.getStateCount(); ++i)
    waypoints->push_back(ToJoints(path.getState(i)));
}

void OmplPlanner::Clear() {
  if (impl_ != nullptr) impl_->planner->clear();
}

PlanSummary OmplPlanner::Solve(const PlanningRequest& request, const Deadline& deadline) {
  if (impl_ == nullptr) throw Error("OmplPlanner::Solve: Setup() was not called");
  const Stopwatch total;
  std::vector<int> valid_goals;
  if (auto failure = ValidateRequest(*checker_, request, name(), &valid_goals)) return *failure;
  PlanSummary result;
  result.planner = name();
  const auto finish = [&](PlanSummary& r) {
    r.length = PathLength(r.path);
    r.total_time_s = total.ElapsedSeconds();
    return r;
  };

  const auto succeed = [&](PlanStage stage, std::vector<JointVector> path, int g) {
    result.termination = PlanTermination::kSuccess;
    result.stage = stage;
    result.path = std::move(path);
    result.goal_index = g;
    if (result.solve_time_s == 0.0) result.solve_time_s = total.ElapsedSeconds();
    return finish(result);
  };
  if (options_.try_direct) {
    for (int g : valid_goals) {
      if (checker_->IsMotionValid(request.start, request.goals[g])) {
        return succeed(PlanStage::kDirect, {request.start, request.goals[g]}, g);
      }
    }
  }
  // With a roadmap, before the detours: its simplified paths come closer to the shortest paths.
  // Several: the next where the ones before hold no path or no longer cover the checker (it
  // picked a ball up since Setup(): a roadmap built holding one may), not when time ran out.
  std::vector<JointVector> roadmap_goals;  // the valid goals, nearest first
  for (size_t k = 0; options_.try_roadmap && k < roadmap_searches_.size(); ++k) {
    RoadmapSearch* search = roadmap_searches_[k].get();
    if (search == nullptr) continue;
    if (deadline()) break;
    if (roadmap_goals.empty()) {
      for (int g : valid_goals) roadmap_goals.push_back(request.goals[g]);
    }
    RoadmapSearchSummary found = search->FindPath(request.start, roadmap_goals, deadline);
    if (found.ok()) {
      result.solve_time_s = total.ElapsedSeconds();
      const Stopwatch simplify;
      Simplify(&found.path);
      result.simplify_time_s = simplify.ElapsedSeconds();
      result.roadmap = static_cast<int>(k);
      return succeed(PlanStage::kRoadmap, std::move(found.path), valid_goals[found.goal_index]);
    }
    if (found.termination == RoadmapSearchTermination::kTerminated) break;
  }
  if (options_.try_detours) {
    for (int g : valid_goals) {
      for (Detour& detour :
           DetourPaths(checker_->robot(), request.start, request.goals[g], options_.lift_pitch)) {
        if (deadline()) break;
        if (PathValid(*checker_, detour.path)) {
          result.detour = detour.kind;
          return succeed(PlanStage::kDetour, std::move(detour.path), g);
        }
      }
    }
  }

  const ob::SpaceInformationPtr& si = impl_->si;
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> start(si->getStateSpace());
  FromJoints(request.start, start.get());
  pdef->addStartState(start);
  auto goals = std::make_shared<ob::GoalStates>(si);
  for (int g : valid_goals) {
    ob::ScopedState<> goal(si->getStateSpace());
    FromJoints(request.goals[g], goal.get());
    goals->addState(goal);
  }
  pdef->setGoal(goals);
  auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  if (!options_.optimize) {
    // The first solution is good enough: an anytime planner then stops there.
    objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
  }
  pdef->setOptimizationObjective(objective);

  ob::Planner& planner = *impl_->planner;
  planner.clear();
  planner.setProblemDefinition(pdef);
  planner.setup();
  const ob::PlannerTerminationCondition ptc([&deadline] { return deadline(); });
  const Stopwatch solve;
  const ob::PlannerStatus status = planner.solve(ptc);
  result.solve_time_s = solve.ElapsedSeconds();
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
    result.termination = PlanTermination::kNoPathWithinBudget;
    result.message = fmt::format("{} found no path in {:.1f} ms ({})", ToString(options_.algorithm),
                                 result.solve_time_s * 1e3, status.asString());
    return finish(result);
  }
  const og::PathGeometric& solution = *pdef->getSolutionPath()->as<og::PathGeometric>();
  std::vector<JointVector> path;
  for (size_t i = 0; i < solution.getStateCount(); ++i) {
    path.push_back(ToJoints(solution.getState(i)));
  }
  const Stopwatch simplify;
  Simplify(&path);
  result.simplify_time_s = simplify.ElapsedSeconds();
  // Which goal the path ends at: the nearest one.
  int reached = valid_goals.front();
  for (int g : valid_goals) {
    if ((request.goals[g] - path.back()).squaredNorm() <
        (request.goals[reached] - path.back()).squaredNorm()) {
      reached = g;
    }
  }
  return succeed(PlanStage::kSampling, std::move(path), reached);
}

}  // namespace pickplace::motion
