// The least-squares loop every calib solver shares (the intrinsic calibration, the registration,
// the joint refinement, the camera-model fit). A solver brings its residuals, its parameter blocks
// and its rejection unit (an image, a corner); the loop brings the rest:
//   - the tangent of chosen blocks scaled by the inverse RMS of their Jacobian columns
//     (ScaledManifold), so that coefficients of very different size (Scaramuzza's a4 ~ 1e-9 beside
//     a focal length of ~300 px) take unit-sized steps and their covariance is well conditioned;
//   - Levenberg-Marquardt solves with a robust loss, a rejection round between them (OutlierTest:
//     k times a robust sigma, with the reason);
//   - a final solve with the squared loss, so that the errors and the covariance mean what they
//   say;
//   - the covariance of chosen blocks (ceres::Covariance), and the residual variance that scales it
//     when the residuals are not whitened.
//
//   RobustSolver solver(settings, [&](ceres::Problem* p, ceres::LossFunction* loss) {
//     for (const Corner& c : corners_) p->AddResidualBlock(CornerResidual::Create(c), loss, ...);
//   });
//   solver.ScaleBlock(intrinsics.data(), kN, fixed);
//   if (!solver.Run(max_rounds, [&] { return RejectOutliers(); })) ...
//   std::unique_ptr<ceres::Covariance> c = solver.Covariance({intrinsics.data()},
//   ceres::DENSE_SVD);
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/calib/calibration.h"

namespace pickplace::calib::internal {

// Corners are never rejected below this error [px], however small the noise: refinement and
// model errors of a few hundredths of a pixel are not outliers.
constexpr double kMinCornerOutlierPx = 0.25;

// The Ceres settings of each solve.
struct SolveSettings {
  std::string_view name = "solver";  // for log lines
  RobustLoss robust_loss = RobustLoss::kHuber;
  double robust_loss_scale = 1.0;  // in the residuals' units
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  double gradient_tolerance = 1e-14;
  // DENSE_SCHUR lets Ceres eliminate the blocks its ordering finds independent (the board poses).
  ceres::LinearSolverType linear_solver = ceres::DENSE_QR;
  int num_threads = 1;
};

// The settings from a solver's Options, whose fields robust_loss, max_iterations,
// function_tolerance and parameter_tolerance every calib solver names alike.
template <typename Options>
SolveSettings SettingsFrom(std::string_view name, const Options& options, double robust_loss_scale,
                           double gradient_tolerance) {
  SolveSettings settings;
  settings.name = name;
  settings.robust_loss = options.robust_loss;
  settings.robust_loss_scale = robust_loss_scale;
  settings.max_iterations = options.max_iterations;
  settings.function_tolerance = options.function_tolerance;
  settings.parameter_tolerance = options.parameter_tolerance;
  settings.gradient_tolerance = gradient_tolerance;
  return settings;
}

// nullptr for RobustLoss::kNone (the squared loss).
std::unique_ptr<ceres::LossFunction> MakeLoss(RobustLoss loss, double scale);

// x + S delta on R^n: coordinate i moves by scale[i] per unit of its tangent coordinate; fixed
// coordinates have none (the tangent has n - |fixed| coordinates, in increasing index order).
class ScaledManifold final : public ceres::Manifold {
 public:
  ScaledManifold(std::vector<double> scale, const std::vector<int>& fixed);
  int AmbientSize() const override { return static_cast<int>(scale_.size()); }
  int TangentSize() const override { return static_cast<int>(free_.size()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
  const std::vector<double>& scale() const { return scale_; }

 private:
  std::vector<double> scale_;
  std::vector<int> free_;
};

// The k-sigma test of a rejection round on 2D residuals [px]. sigma is a robust per-coordinate
// spread: 1.4826 x the median residual norm / sqrt(2), as if norm / sqrt(2) were one coordinate's
// absolute value; for Gaussian residuals that is 1.23 times the true sigma, so k = 4 rejects
// beyond ~4.9 true sigmas (gross errors: a mislabelled corner, not the tail). A residual is an
// outlier when its norm exceeds max(k sigma, min_threshold) or is not finite.
class OutlierTest {
 public:
  OutlierTest(std::span<const Eigen::Vector2d> residuals, double k_sigma, double min_threshold);
  double sigma() const { return sigma_; }
  double threshold() const { return threshold_; }
  // Why `residual` is an outlier; nullopt when it is not.
  std::optional<std::string> Reason(const Eigen::Vector2d& residual) const;

 private:
  double k_sigma_;
  double sigma_;
  double threshold_;
};

// One Ceres solve, as the summaries report it.
struct SolveRecord {
  bool robust = false;  // with the robust loss (else the squared loss)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;  // Levenberg-Marquardt steps (successful or not)
};

class RobustSolver {
 public:
  // Adds the observations' residual blocks to a new problem, each with `loss` (nullptr: the
  // squared loss), with the manifolds of their pose blocks and the blocks held constant.
  using AddObservations = std::function<void(ceres::Problem* problem, ceres::LossFunction* loss)>;
  // Adds the priors (never robust), after the observations.
  using AddPriors = std::function<void(ceres::Problem* problem)>;
  // After a robust solve, a solver's round: drops outliers (its unit) or re-evaluates what depends
  // on the parameters. kStop ends the loop with a failure the solver has recorded.
  enum class Round { kUnchanged, kChanged, kStop };

  RobustSolver(const SolveSettings& settings, AddObservations add_observations,
               AddPriors add_priors = {});
  RobustSolver(const RobustSolver&) = delete;
  RobustSolver& operator=(const RobustSolver&) = delete;

  // Scales `block`'s (size values) tangent by the inverse RMS of its Jacobian columns over the
  // observations at the current values (1 where a column is zero); `fixed` coordinates stay at
  // their values. Call before the solves, at the values the scale should describe.
  void ScaleBlock(double* block, int size, const std::vector<int>& fixed = {});
  const std::vector<double>& Scale(const double* block) const;

  // The loop: a robust solve; up to max_rounds times, `update` and, when it changed something,
  // another robust solve; then a solve with the squared loss (when the loss is robust or a
  // `prepare` step re-evaluates data). `prepare` runs before every solve (false stops the loop).
  // With RobustLoss::kNone every solve uses the squared loss. False when a solve or a step failed
  // (failure() says why for the solves).
  bool Run(int max_rounds, const std::function<Round()>& update = {},
           const std::function<bool()>& prepare = {});
  // One solve on a problem built anew; false when Ceres failed.
  bool Solve(bool robust);

  bool converged() const { return converged_; }  // the last solve converged (not the limit)
  const std::string& failure() const { return failure_; }
  const ceres::Solver::Summary& summary() const { return last_; }  // of the last solve
  const std::vector<SolveRecord>& solves() const { return solves_; }
  int iterations() const;
  // The problem of the last solve (for covariances and evaluations), nullptr before one.
  ceres::Problem* problem() const { return problem_.get(); }
  // Per residual of the last solve: 2 cost / (residuals - free parameters), the estimate of the
  // residuals' variance with the fit's degrees of freedom.
  double ResidualVariance() const;
  // ceres::Covariance of `blocks` (each with itself and every other) at the last solve's values,
  // for unit residual variance; nullptr when the problem does not determine them (rank-deficient
  // Jacobian). Blocks from ScaleBlock lift to their ambient coordinates with the scale.
  std::unique_ptr<ceres::Covariance> Covariance(const std::vector<const double*>& blocks,
                                                ceres::CovarianceAlgorithmType algorithm) const;

 private:
  struct ScaledBlock {
    double* block;
    std::unique_ptr<ScaledManifold> manifold;
  };
  static ceres::Problem::Options ProblemOptions();

  SolveSettings settings_;
  AddObservations add_observations_;
  AddPriors add_priors_;
  std::vector<ScaledBlock> scaled_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Summary last_;
  std::vector<SolveRecord> solves_;
  bool converged_ = false;
  std::string failure_;
};

}  // namespace pickplace::calib::internal
