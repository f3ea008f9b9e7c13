#include "pickplace/motion/nlopt_planner.h"

#include <fmt/format.h>
#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::motion {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Constraint tolerance handed to NLopt [mm for clearance, rad for limits].
constexpr double kConstraintTolerance = 1e-6;
// Bounds on the option values a user may set.
constexpr int kMaxInteriorKnots = 32;
constexpr int kMaxSamplesPerInterval = 64;

// The linear maps of the uniform clamped C2 spline with n intervals (parameter step 1): knot
// velocities V = S Q, sample positions P = W Q, cost sum_j Q_j^T H Q_j (Q: knots x joints).
struct SplineMaps {
  int n = 0;
  MatrixXd S, W, H;
};

SplineMaps MakeMaps(int n, int samples_per_interval) {
  SplineMaps m;
  m.n = n;
  const int knots = n + 1;
  // v_(k-1) + 4 v_k + v_(k+1) = 3 (q_(k+1) - q_(k-1)) for interior k, v_0 = v_n = 0.
  m.S = MatrixXd::Zero(knots, knots);
  if (n >= 2) {
    MatrixXd T = MatrixXd::Zero(n - 1, n - 1);
    MatrixXd R = MatrixXd::Zero(n - 1, knots);
    for (int k = 1; k < n; ++k) {
      T(k - 1, k - 1) = 4.0;
      if (k > 1) T(k - 1, k - 2) = 1.0;
      if (k < n - 1) T(k - 1, k) = 1.0;
      R(k - 1, k + 1) = 3.0;
      R(k - 1, k - 1) = -3.0;
    }
    m.S.middleRows(1, n - 1) = T.partialPivLu().solve(R);
  }
  const auto unit = [&](int k) {
    VectorXd e = VectorXd::Zero(knots);
    e[k] = 1.0;
    return e;
  };
  // Sample rows: every (interval, step) but the start itself.
  const int samples = n * samples_per_interval - 1;
  m.W = MatrixXd::Zero(samples, knots);
  int row = 0;
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < samples_per_interval; ++i) {
      if (k == 0 && i == 0) continue;
      const double t = static_cast<double>(i) / samples_per_interval;
      const double t2 = t * t, t3 = t2 * t;
      const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
      const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
      m.W.row(row++) =
          (h00 * unit(k) + h01 * unit(k + 1)).transpose() + h10 * m.S.row(k) + h11 * m.S.row(k + 1);
    }
  }
  // Accelerations at the knots: the start of each segment, and the end of the last.
  std::vector<VectorXd> A(knots);
  for (int k = 0; k < n; ++k) {
    A[k] = 6.0 * (unit(k + 1) - unit(k)) - 4.0 * m.S.row(k).transpose() -
           2.0 * m.S.row(k + 1).transpose();
  }
  A[n] = -6.0 * (unit(n) - unit(n - 1)) + 2.0 * m.S.row(n - 1).transpose() +
         4.0 * m.S.row(n).transpose();
  m.H = MatrixXd::Zero(knots, knots);
  for (int k = 0; k < n; ++k) {
    // q'' is linear over the segment: integral = (a0^2 + a0 a1 + a1^2) / 3.
    m.H += (A[k] * A[k].transpose() + A[k + 1] * A[k + 1].transpose()) / 3.0 +
           (A[k] * A[k + 1].transpose() + A[k + 1] * A[k].transpose()) / 6.0;
  }
  return m;
}

struct Problem {
  const SplineMaps* maps;
  const CollisionChecker* checker;
  double target;
  MatrixXd Q;  // knots x joints; rows 0 and n fixed
  const Deadline* deadline;
  nlopt_opt opt;
  JointVector lo, hi;
};

void SetKnots(Problem* p, const double* x) {
  for (int i = 1; i < p->maps->n; ++i) {
    for (int j = 0; j < kNumJoints; ++j) p->Q(i, j) = x[(i - 1) * kNumJoints + j];
  }
}

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  if ((*p->deadline)()) nlopt_force_stop(p->opt);
  SetKnots(p, x);
  const MatrixXd HQ = p->maps->H * p->Q;
  if (grad != nullptr) {
    for (int i = 1; i < p->maps->n; ++i) {
      for (int j = 0; j < kNumJoints; ++j) grad[(i - 1) * kNumJoints + j] = 2.0 * HQ(i, j);
    }
  }
  (void)n;
  return (p->Q.transpose() * HQ).trace();
}

// Clearance: target - clearance(q_m) <= 0 at every sample.
void ClearanceConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                          void* data) {
  auto* p = static_cast<Problem*>(data);
  SetKnots(p, x);
  const MatrixXd P = p->maps->W * p->Q;
  for (unsigned s = 0; s < m; ++s) {
    JointVector g;
    const JointVector q = P.row(s).transpose();
    result[s] = p->target - p->checker->ClearanceWithGradient(q, grad != nullptr ? &g : nullptr);
    if (grad == nullptr) continue;
    for (int i = 1; i < p->maps->n; ++i) {
      for (int j = 0; j < kNumJoints; ++j) {
        grad[s * n + (i - 1) * kNumJoints + j] = -g[j] * p->maps->W(s, i);
      }
    }
  }
}

// Joint limits at every sample: q - hi <= 0 and lo - q <= 0.
void LimitConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                      void* data) {
  auto* p = static_cast<Problem*>(data);
  SetKnots(p, x);
  const MatrixXd P = p->maps->W * p->Q;
  const int samples = static_cast<int>(m) / (2 * kNumJoints);
  if (grad != nullptr) std::fill(grad, grad + m * n, 0.0);
  for (int s = 0; s < samples; ++s) {
    for (int j = 0; j < kNumJoints; ++j) {
      const int upper = (s * kNumJoints + j) * 2;
      result[upper] = P(s, j) - p->hi[j];
      result[upper + 1] = p->lo[j] - P(s, j);
      if (grad == nullptr) continue;
      for (int i = 1; i < p->maps->n; ++i) {
        grad[upper * n + (i - 1) * kNumJoints + j] = p->maps->W(s, i);
        grad[(upper + 1) * n + (i - 1) * kNumJoints + j] = -p->maps->W(s, i);
      }
    }
  }
}

// The spline through `knots` checked continuously, and within the joint limits.
bool SplineValid(const CollisionChecker& checker, const std::vector<JointVector>& knots) {
  const JointTrajectory curve = UniformSplineCurve(knots);
  if (curve.empty()) return true;
  JointVector lo, hi;
  curve.PositionRange(&lo, &hi);
  if (!checker.robot().WithinLimits(lo, kJointLimitTolerance) ||
      !checker.robot().WithinLimits(hi, kJointLimitTolerance)) {
    return false;
  }
  return checker.IsCurveValid([&](double t) { return curve.Position(t); },
                              [&](double a, double b) { return curve.MaxSpeed(a, b); }, 0.0,
                              curve.duration());
}

}  // namespace

bool NloptPlannerOptions::IsValid(std::string* why) const {
  if (interior_knots < 1 || interior_knots > kMaxInteriorKnots) {
    *why =
        fmt::format("interior_knots must be in [1, {}], got {}", kMaxInteriorKnots, interior_knots);
    return false;
  }
  if (samples_per_interval < 1 || samples_per_interval > kMaxSamplesPerInterval) {
    *why = fmt::format("samples_per_interval must be in [1, {}], got {}", kMaxSamplesPerInterval,
                       samples_per_interval);
    return false;
  }
  if (!(clearance_target_mm >= 0.0) || !(relative_tolerance > 0.0) || max_evaluations < 1 ||
      max_attempts < 1 || !(perturbation_rad >= 0.0)) {
    *why =
        "clearance_target_mm and perturbation_rad must be >= 0, relative_tolerance > 0, "
        "max_evaluations and max_attempts >= 1";
    return false;
  }
  return true;
}

std::vector<JointVector> ResamplePath(const std::vector<JointVector>& path, int intervals) {
  if (path.empty()) throw Error("ResamplePath: empty path");
  if (path.size() == 1) return std::vector<JointVector>(intervals + 1, path[0]);
  const double total = PathLength(path);
  std::vector<JointVector> out;
  out.push_back(path.front());
  size_t seg = 0;
  double seg_start = 0.0;  // length up to path[seg]
  for (int k = 1; k < intervals; ++k) {
    const double at = total * k / intervals;
    while (seg + 2 < path.size() && seg_start + (path[seg + 1] - path[seg]).norm() < at) {
      seg_start += (path[seg + 1] - path[seg]).norm();
      ++seg;
    }
    const double len = (path[seg + 1] - path[seg]).norm();
    const double t = len > 0.0 ? std::clamp((at - seg_start) / len, 0.0, 1.0) : 0.0;
    out.push_back(path[seg] + t * (path[seg + 1] - path[seg]));
  }
  out.push_back(path.back());
  return out;
}

NloptPlanner::NloptPlanner(const NloptPlannerOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("NloptPlannerOptions: " + why);
}

NloptPlanner::~NloptPlanner() = default;

std::string NloptPlanner::name() const { return "nlopt SLSQP"; }

void NloptPlanner::Setup(std::shared_ptr<const CollisionChecker> checker) {
  if (checker == nullptr) throw Error("NloptPlanner::Setup: no collision checker");
  checker_ = std::move(checker);
}

PlanSummary NloptPlanner::Solve(const PlanningRequest& request, const Deadline& deadline) {
  if (checker_ == nullptr) throw Error("NloptPlanner::Solve: Setup() was not called");
  const Stopwatch total;
  std::vector<int> valid_goals;
  if (auto failure = ValidateRequest(*checker_, request, name(), &valid_goals)) return *failure;
  PlanSummary result;
  result.planner = name();
  result.curve = PathCurve::kUniformCubicSpline;
  const RobotModel& model = checker_->robot();
  const int n = options_.interior_knots + 1;
  std::mt19937_64 rng(options_.seed);
  std::normal_distribution<double> noise(0.0, options_.perturbation_rad);
  int attempts = 0;
  std::string last_reason = "no attempt";

  for (int g : valid_goals) {
    const JointVector& goal = request.goals[g];
    std::vector<JointVector> guess;
    if (!request.initial_path.empty() && (request.initial_path.back() - goal).norm() < 1e-9 &&
        (request.initial_path.front() - request.start).norm() < 1e-9) {
      guess = ResamplePath(request.initial_path, n);
    } else {
      guess = ResamplePath({request.start, goal}, n);
    }
    int samples_per_interval = options_.samples_per_interval;
    for (int attempt = 0; attempt < options_.max_attempts && !deadline(); ++attempt) {
      ++attempts;
      const SplineMaps maps = MakeMaps(n, samples_per_interval);
      Problem problem{&maps,
                      checker_.get(),
                      options_.clearance_target_mm,
                      MatrixXd::Zero(n + 1, kNumJoints),
                      &deadline,
                      nullptr,
                      model.LowerLimits(),
                      model.UpperLimits()};
      std::vector<double> x(kNumJoints * (n - 1));
      for (int k = 0; k <= n; ++k) problem.Q.row(k) = guess[k].transpose();
      for (int i = 1; i < n; ++i) {
        for (int j = 0; j < kNumJoints; ++j) {
          double v = guess[i][j] + (attempt > 0 ? noise(rng) : 0.0);
          x[(i - 1) * kNumJoints + j] = std::clamp(v, problem.lo[j], problem.hi[j]);
        }
      }
      nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(x.size()));
      problem.opt = opt;
      std::vector<double> lower, upper;
      for (int i = 1; i < n; ++i) {
        for (int j = 0; j < kNumJoints; ++j) {
          lower.push_back(problem.lo[j]);
          upper.push_back(problem.hi[j]);
        }
      }
      nlopt_set_lower_bounds(opt, lower.data());
      nlopt_set_upper_bounds(opt, upper.data());
      nlopt_set_min_objective(opt, Objective, &problem);
      const unsigned samples = static_cast<unsigned>(maps.W.rows());
      const std::vector<double> tol_c(samples, kConstraintTolerance);
      const std::vector<double> tol_l(samples * 2 * kNumJoints, kConstraintTolerance);
      nlopt_add_inequality_mconstraint(opt, samples, ClearanceConstraints, &problem, tol_c.data());
      nlopt_add_inequality_mconstraint(opt, samples * 2 * kNumJoints, LimitConstraints, &problem,
                                       tol_l.data());
      nlopt_set_xtol_rel(opt, options_.relative_tolerance);
      nlopt_set_maxeval(opt, options_.max_evaluations);
      nlopt_set_maxtime(opt, deadline.RemainingSeconds());
      double cost = 0.0;
      const nlopt_result code = nlopt_optimize(opt, x.data(), &cost);
      nlopt_destroy(opt);
      SetKnots(&problem, x.data());
      std::vector<JointVector> knots(n + 1);
      for (int k = 0; k <= n; ++k) knots[k] = problem.Q.row(k).transpose();
      knots.front() = request.start;
      knots.back() = goal;
      if (code < 0 && code != NLOPT_ROUNDOFF_LIMITED && code != NLOPT_FORCED_STOP) {
        last_reason = fmt::format("NLopt returned {}", nlopt_result_to_string(code));
        continue;
      }
      if (SplineValid(*checker_, knots)) {
        result.termination = PlanTermination::kSuccess;
        result.stage = PlanStage::kOptimization;
        result.path = std::move(knots);
        result.goal_index = g;
        result.solve_time_s = total.ElapsedSeconds();
        result.length = PathLength(result.path);
        result.total_time_s = total.ElapsedSeconds();
        return result;
      }
      last_reason = fmt::format("the optimised spline failed the continuous check ({})",
                                nlopt_result_to_string(code));
      // Denser samples leave less room between them; the next start is perturbed.
      samples_per_interval = std::min(2 * samples_per_interval, kMaxSamplesPerInterval);
    }
  }
  result.termination = PlanTermination::kNoPathWithinBudget;
  result.message = fmt::format("no valid spline after {} attempt(s) in {:.1f} ms: {}", attempts,
                               total.ElapsedSeconds() * 1e3, last_reason);
  result.total_time_s = total.ElapsedSeconds();
  return result;
}

}  // namespace pickplace::motion
