// The default planner: OMPL for a feasible path, NLopt to smooth it. When the straight segment is
// free (OMPL's direct check) there is nothing to smooth; when the optimiser fails, the OMPL path
// is returned with the reason in the message. Either way the result is valid as its curve says.
//
//   SmoothPlanner planner;
//   planner.Setup(checker);
//   const PlanSummary r = planner.Solve(request, Deadline(0.05));
//
// The result's stage is the OMPL stage that found the path (direct, roadmap, detour, sampling);
// its curve is PathCurve::kUniformCubicSpline where NLopt smoothed it. MakePlanner() builds any
// of the three by kind, as the plan command's --planner selects them.
#pragma once

#include <memory>
#include <optional>
#include <string_view>

#include "pickplace/motion/nlopt_planner.h"
#include "pickplace/motion/ompl_planner.h"
#include "pickplace/motion/planner.h"

namespace pickplace::motion {

struct SmoothPlannerOptions {
  OmplPlannerOptions ompl;
  NloptPlannerOptions nlopt;
};

class SmoothPlanner : public Planner {
 public:
  explicit SmoothPlanner(const SmoothPlannerOptions& options = SmoothPlannerOptions());

  std::string name() const override { return "ompl+nlopt"; }
  void Setup(std::shared_ptr<const CollisionChecker> checker) override;
  PlanSummary Solve(const PlanningRequest& request, const Deadline& deadline) override;
  void Clear() override;
  // A roadmap of the static cell for the OMPL stage (OmplPlanner::set_roadmap); call before
  // Setup(), or Setup() again after.
  void set_roadmap(std::shared_ptr<const Roadmap> roadmap) {
    ompl_.set_roadmap(std::move(roadmap));
  }
  // Coarse to fine (OmplPlanner::set_roadmaps).
  void set_roadmaps(std::vector<std::shared_ptr<const Roadmap>> roadmaps) {
    ompl_.set_roadmaps(std::move(roadmaps));
  }

 private:
  OmplPlanner ompl_;
  NloptPlanner nlopt_;
};

enum class PlannerKind { kOmpl, kNlopt, kBoth };
const char* ToString(PlannerKind kind);  // "ompl", "nlopt", "both"
std::optional<PlannerKind> PlannerKindFromString(std::string_view name);

std::unique_ptr<Planner> MakePlanner(PlannerKind kind,
                                     const SmoothPlannerOptions& options = SmoothPlannerOptions());

}  // namespace pickplace::motion
