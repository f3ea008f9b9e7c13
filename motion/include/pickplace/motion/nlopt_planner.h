// Trajectory optimisation with NLopt: a few free knots of a C2 cubic spline (uniform parameter,
// zero velocity at both ends, start and goal fixed) are moved by SLSQP (NLOPT_LD_SLSQP) to
// minimise the integrated squared acceleration of the curve, subject to clearance and joint
// limits at samples along it. Started from the straight line or from a given path
// (PlanningRequest::initial_path).
//
//   NloptPlanner planner;                 // SLSQP, 5 free knots
//   planner.Setup(checker);
//   const PlanSummary r = planner.Solve({q_start, {q_goal}, ompl_path}, Deadline(0.05));
//   // r.path are the knots; r.curve == kUniformCubicSpline
//
// The objective is a quadratic form in the knots (the exact integral of the spline's piecewise
// linear acceleration); the clearance constraints use the gradient
// of CollisionChecker::ClearanceWithGradient through the spline's linear dependence on the
// knots. A result is accepted only when the continuous check of the whole spline passes; else
// the next attempt starts from a perturbed guess with denser samples. Local: it can fail where a
// sampling planner would not, which the default SmoothPlanner covers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "pickplace/motion/planner.h"

namespace pickplace::motion {

struct NloptPlannerOptions {
  int interior_knots = 5;        // free knots between the start and the goal
  int samples_per_interval = 6;  // constraint samples per knot interval (more on later attempts)
  // Clearance asked at the samples beyond the margins [mm], so that the curve between samples
  // passes the continuous check too.
  double clearance_target_mm = 1.0;
  double relative_tolerance = 1e-4;  // NLopt's xtol_rel on the knots
  int max_evaluations = 400;         // per attempt
  int max_attempts = 4;              // attempts after the first start from perturbed knots
  double perturbation_rad = 0.3;     // standard deviation of those perturbations [rad]
  uint64_t seed = 20261213;          // of the perturbations (each Solve() restarts it)

  bool IsValid(std::string* why) const;
};

class NloptPlanner : public Planner {
 public:
  explicit NloptPlanner(const NloptPlannerOptions& options = NloptPlannerOptions());
  ~NloptPlanner() override;

  std::string name() const override;
  void Setup(std::shared_ptr<const CollisionChecker> checker) override;
  PlanSummary Solve(const PlanningRequest& request, const Deadline& deadline) override;
  void Clear() override {}

  const NloptPlannerOptions& options() const { return options_; }

 private:
  NloptPlannerOptions options_;
  std::shared_ptr<const CollisionChecker> checker_;
};

// Resamples a polyline at `intervals` + 1 points equally spaced along its joint-space length
// (the first and last points kept exactly).
std::vector<JointVector> ResamplePath(const std::vector<JointVector>& path, int intervals);

}  // namespace pickplace::motion
