#include "pickplace/motion/smooth_planner.h"

#include <fmt/format.h>

#include "pickplace/core/stopwatch.h"

namespace pickplace::motion {

SmoothPlanner::SmoothPlanner(const SmoothPlannerOptions& options)
    : ompl_(options.ompl), nlopt_(options.nlopt) {}

void SmoothPlanner::Setup(std::shared_ptr<const CollisionChecker> checker) {
  ompl_.Setup(checker);
  nlopt_.Setup(std::move(checker));
}

void SmoothPlanner::Clear() {
  ompl_.Clear();
  nlopt_.Clear();
}

PlanSummary SmoothPlanner::Solve(const PlanningRequest& request, const Deadline& deadline) {
  const Stopwatch total;
  PlanSummary feasible = ompl_.Solve(request, deadline);
  feasible.planner = name();
  if (!feasible.ok() || feasible.path.size() <= 2) {
    // A failure, or the straight segment: nothing to smooth.
    feasible.total_time_s = total.ElapsedSeconds();
    return feasible;
  }
  PlanningRequest refine;
  refine.start = request.start;
  refine.goals = {feasible.path.back()};
  refine.initial_path = feasible.path;
  PlanSummary smooth = nlopt_.Solve(refine, deadline);
  if (!smooth.ok()) {
    feasible.message =
        fmt::format("NLopt smoothing failed ({}); the OMPL path is kept", smooth.message);
    feasible.total_time_s = total.ElapsedSeconds();
    return feasible;
  }
  // The smoothed spline, credited to the stage that found the feasible path.
  feasible.path = std::move(smooth.path);
  feasible.curve = smooth.curve;
  feasible.length = smooth.length;
  feasible.simplify_time_s += smooth.total_time_s;
  feasible.total_time_s = total.ElapsedSeconds();
  return feasible;
}

const char* ToString(PlannerKind kind) {
  switch (kind) {
    case PlannerKind::kOmpl:
      return "ompl";
    case PlannerKind::kNlopt:
      return "nlopt";
    case PlannerKind::kBoth:
      return "both";
  }
  return "?";
}

std::optional<PlannerKind> PlannerKindFromString(std::string_view name) {
  for (PlannerKind k : {PlannerKind::kOmpl, PlannerKind::kNlopt, PlannerKind::kBoth}) {
    if (name == ToString(k)) return k;
  }
  return std::nullopt;
}

std::unique_ptr<Planner> MakePlanner(PlannerKind kind, const SmoothPlannerOptions& options) {
  switch (kind) {
    case PlannerKind::kOmpl:
      return std::make_unique<OmplPlanner>(options.ompl);
    case PlannerKind::kNlopt:
      return std::make_unique<NloptPlanner>(options.nlopt);
    case PlannerKind::kBoth:
      break;
  }
  return std::make_unique<SmoothPlanner>(options);
}

}  // namespace pickplace::motion
