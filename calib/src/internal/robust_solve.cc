#include "robust_solve.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pickplace/core/error.h"
#include "pickplace/core/statistics.h"

namespace pickplace::calib::internal {
namespace {

// Median absolute deviation -> standard deviation, for Gaussian residuals (1 / 0.6745).
constexpr double kMadToSigma = 1.4826;
// Covariance: relative eigenvalues below this make the covariance singular (unobservable).
constexpr double kMinReciprocalCondition = 1e-14;

}  // namespace

std::unique_ptr<ceres::LossFunction> MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

ScaledManifold::ScaledManifold(std::vector<double> scale, const std::vector<int>& fixed)
    : scale_(std::move(scale)) {
  for (int i = 0; i < static_cast<int>(scale_.size()); ++i) {
    if (std::find(fixed.begin(), fixed.end(), i) == fixed.end()) free_.push_back(i);
  }
}

bool ScaledManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  std::copy(x, x + scale_.size(), x_plus_delta);
  for (size_t k = 0; k < free_.size(); ++k) x_plus_delta[free_[k]] += scale_[free_[k]] * delta[k];
  return true;
}

bool ScaledManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  const size_t m = free_.size();
  std::fill(jacobian, jacobian + scale_.size() * m, 0.0);
  for (size_t k = 0; k < m; ++k) jacobian[free_[k] * m + k] = scale_[free_[k]];
  return true;
}

bool ScaledManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  for (size_t k = 0; k < free_.size(); ++k) {
    y_minus_x[k] = (y[free_[k]] - x[free_[k]]) / scale_[free_[k]];
  }
  return true;
}

bool ScaledManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  const size_t n = scale_.size();
  std::fill(jacobian, jacobian + free_.size() * n, 0.0);
  for (size_t k = 0; k < free_.size(); ++k) jacobian[k * n + free_[k]] = 1.0 / scale_[free_[k]];
  return true;
}

OutlierTest::OutlierTest(std::span<const Eigen::Vector2d> residuals, double k_sigma,
                         double min_threshold)
    : k_sigma_(k_sigma) {
  std::vector<double> norms;
  norms.reserve(residuals.size());
  for (const Eigen::Vector2d& r : residuals) {
    if (r.allFinite()) norms.push_back(r.norm());
  }
  sigma_ = norms.empty() ? 0.0 : kMadToSigma * Median(std::move(norms)) / std::numbers::sqrt2;
  threshold_ = std::max(k_sigma_ * sigma_, min_threshold);
}

std::optional<std::string> OutlierTest::Reason(const Eigen::Vector2d& residual) const {
  const double error = residual.norm();
  if (error <= threshold_) return std::nullopt;
  if (!std::isfinite(error)) return std::string("no finite projection");
  return fmt::format("error {:.3f} px > {:.1f} sigma ({:.3f} px)", error, k_sigma_, threshold_);
}

RobustSolver::RobustSolver(const SolveSettings& settings, AddObservations add_observations,
                           AddPriors add_priors)
    : settings_(settings),
      add_observations_(std::move(add_observations)),
      add_priors_(std::move(add_priors)) {}

ceres::Problem::Options RobustSolver::ProblemOptions() {
  ceres::Problem::Options options;
  // The solvers own their manifolds (one pose manifold serves many blocks) and the loop its loss.
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

void RobustSolver::ScaleBlock(double* block, int size, const std::vector<int>& fixed) {
  ceres::Problem problem(ProblemOptions());
  add_observations_(&problem, nullptr);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(size);
  int n = 0;
  std::vector<ceres::ResidualBlockId> residual_blocks;
  problem.GetResidualBlocks(&residual_blocks);
  std::vector<double*> blocks;
  std::vector<double> residuals, jacobian;
  for (const ceres::ResidualBlockId id : residual_blocks) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    const auto it = std::find(blocks.begin(), blocks.end(), block);
    if (it == blocks.end()) continue;
    const ceres::CostFunction* cost = problem.GetCostFunctionForResidualBlock(id);
    const int rows = cost->num_residuals();
    residuals.resize(rows);
    jacobian.resize(static_cast<size_t>(rows) * size);
    std::vector<double*> jacobians(blocks.size(), nullptr);
    jacobians[it - blocks.begin()] = jacobian.data();
    // The cost function itself: the Jacobian in the block's own coordinates.
    if (!cost->Evaluate(blocks.data(), residuals.data(), jacobians.data())) continue;
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        J(jacobian.data(), rows, size);
    if (!J.allFinite()) continue;
    sum += J.colwise().squaredNorm().transpose();
    ++n;
  }
  std::vector<double> scale(size, 1.0);
  for (int i = 0; i < size; ++i) {
    const double rms = n > 0 ? std::sqrt(sum[i] / n) : 0.0;
    if (rms > 0.0 && std::isfinite(rms)) scale[i] = 1.0 / rms;
  }
  scaled_.erase(std::remove_if(scaled_.begin(), scaled_.end(),
                               [block](const ScaledBlock& s) { return s.block == block; }),
                scaled_.end());
  problem_.reset();  // it may refer to a manifold replaced here
  scaled_.push_back({block, std::make_unique<ScaledManifold>(std::move(scale), fixed)});
}

const std::vector<double>& RobustSolver::Scale(const double* block) const {
  for (const ScaledBlock& s : scaled_) {
    if (s.block == block) return s.manifold->scale();
  }
  throw Error(fmt::format("{}: no scale for this parameter block", settings_.name));
}

bool RobustSolver::Solve(bool robust) {
  problem_.reset();  // it refers to the loss
  loss_ = robust ? MakeLoss(settings_.robust_loss, settings_.robust_loss_scale) : nullptr;
  problem_ = std::make_unique<ceres::Problem>(ProblemOptions());
  add_observations_(problem_.get(), loss_.get());
  for (const ScaledBlock& s : scaled_) {
    if (problem_->HasParameterBlock(s.block)) problem_->SetManifold(s.block, s.manifold.get());
  }
  if (add_priors_) add_priors_(problem_.get());

  ceres::Solver::Options options;
  options.linear_solver_type = settings_.linear_solver;
  options.max_num_iterations = settings_.max_iterations;
  options.function_tolerance = settings_.function_tolerance;
  options.parameter_tolerance = settings_.parameter_tolerance;
  options.gradient_tolerance = settings_.gradient_tolerance;
  options.num_threads = settings_.num_threads;
  options.logging_type = ceres::SILENT;
  ceres::Solve(options, problem_.get(), &last_);
  const int iterations = std::max(0, static_cast<int>(last_.iterations.size()) - 1);
  solves_.push_back({robust && loss_ != nullptr, last_.initial_cost, last_.final_cost, iterations});
  spdlog::debug("{}: solve {} ({}): {} iterations, cost {:.6g} -> {:.6g}", settings_.name,
                solves_.size(), solves_.back().robust ? "robust" : "squared", iterations,
                last_.initial_cost, last_.final_cost);
  if (last_.termination_type == ceres::FAILURE || !std::isfinite(last_.final_cost)) {
    failure_ = "solver failed: " + last_.message;
    return false;
  }
  converged_ = last_.termination_type == ceres::CONVERGENCE;
  return true;
}

bool RobustSolver::Run(int max_rounds, const std::function<Round()>& update,
                       const std::function<bool()>& prepare) {
  const bool robust = settings_.robust_loss != RobustLoss::kNone;
  for (int round = 0;; ++round) {
    if (prepare && !prepare()) return false;
    if (!Solve(robust)) return false;
    if (round >= max_rounds || !update) break;
    const Round r = update();
    if (r == Round::kStop) return false;
    if (r == Round::kUnchanged) break;
  }
  if (!robust && !prepare) return true;  // the last solve was already the final one
  if (prepare && !prepare()) return false;
  return Solve(false);
}

int RobustSolver::iterations() const {
  int n = 0;
  for (const SolveRecord& s : solves_) n += s.iterations;
  return n;
}

double RobustSolver::ResidualVariance() const {
  const int dof = std::max(1, last_.num_residuals_reduced - last_.num_effective_parameters_reduced);
  return 2.0 * last_.final_cost / dof;
}

std::unique_ptr<ceres::Covariance> RobustSolver::Covariance(
    const std::vector<const double*>& blocks, ceres::CovarianceAlgorithmType algorithm) const {
  ceres::Covariance::Options options;
  options.algorithm_type = algorithm;
  options.min_reciprocal_condition_number = kMinReciprocalCondition;
  options.null_space_rank = 0;
  options.num_threads = settings_.num_threads;
  auto covariance = std::make_unique<ceres::Covariance>(options);
  if (problem_ == nullptr || !covariance->Compute(blocks, problem_.get())) return nullptr;
  return covariance;
}

}  // namespace pickplace::calib::internal
