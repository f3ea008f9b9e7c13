#include "pickplace/calib/camera_fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "internal/option_checks.h"
#include "internal/robust_solve.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::calib {
namespace {

// Angle off the optical axis at which the initial focal length is measured: small enough that
// distortion does not matter, large enough that the pixel offset is far above rounding [rad].
constexpr double kFocalProbeAngle = 0.01;

// target(ray) - pixel, with the model's analytic Jacobian.
template <typename Model>
class ReprojectionResidual final : public ceres::SizedCostFunction<2, Model::kNumParams> {
 public:
  static ceres::CostFunction* Create(const Eigen::Vector3d& ray, const Eigen::Vector2d& pixel) {
    return new ReprojectionResidual(ray, pixel);
  }
  ReprojectionResidual(const Eigen::Vector3d& ray, const Eigen::Vector2d& pixel)
      : ray_(ray), pixel_(pixel) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const typename Model::Params> params(parameters[0]);
    const Model model{typename Model::Params(params)};
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, Model::kNumParams> J_params;
    const bool need_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    if (!model.Project(ray_, &uv, nullptr, need_jacobian ? &J_params : nullptr)) return false;
    Eigen::Map<Eigen::Vector2d> residual(residuals);
    residual = uv - pixel_;
    if (need_jacobian) {
      Eigen::Map<Eigen::Matrix<double, 2, Model::kNumParams, Eigen::RowMajor>> jacobian(
          jacobians[0]);
      jacobian = J_params;
    }
    return true;
  }

 private:
  Eigen::Vector3d ray_;
  Eigen::Vector2d pixel_;
};

// A distortion-free start for each model: focal length f and centre (cx, cy) in pixels.
template <typename Model>
typename Model::Params InitialParams(double f, double cx, double cy);
template <>
camera::KannalaBrandt4<double>::Params InitialParams<camera::KannalaBrandt4<double>>(double f,
                                                                                     double cx,
                                                                                     double cy) {
  camera::KannalaBrandt4<double>::Params p;
  p << f, f, cx, cy, 0.0, 0.0, 0.0, 0.0;
  return p;
}
template <>
camera::Scaramuzza<double>::Params InitialParams<camera::Scaramuzza<double>>(double f, double cx,
                                                                             double cy) {
  camera::Scaramuzza<double>::Params p;
  p << f, 0.0, 0.0, 0.0, cx, cy, 1.0, 0.0, 0.0;
  return p;
}
template <>
camera::PinholeRadtan<double>::Params InitialParams<camera::PinholeRadtan<double>>(double f,
                                                                                   double cx,
                                                                                   double cy) {
  camera::PinholeRadtan<double>::Params p;
  p << f, f, cx, cy, 0.0, 0.0, 0.0, 0.0, 0.0;
  return p;
}

struct Sample {
  Eigen::Vector3d ray;
  Eigen::Vector2d pixel;
};

// Rays of the source camera through a grid of pixels covering the image edge to edge.
std::vector<Sample> GridSamples(const camera::Camera& source, double step_px) {
  std::vector<Sample> samples;
  const double x_max = source.width() - 0.5;
  const double y_max = source.height() - 0.5;
  const int nx = static_cast<int>(std::ceil(source.width() / step_px));
  const int ny = static_cast<int>(std::ceil(source.height() / step_px));
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const Eigen::Vector2d pixel(std::min(-0.5 + i * step_px, x_max),
                                  std::min(-0.5 + j * step_px, y_max));
      Sample sample;
      sample.pixel = pixel;
      if (source.Unproject(pixel, &sample.ray)) samples.push_back(sample);
    }
  }
  return samples;
}

template <typename Model>
camera::Camera Fit(const camera::Camera& source, const CameraFitOptions& options,
                   CameraFitSummary* summary) {
  const Stopwatch stopwatch;
  *summary = CameraFitSummary();
  // Start: the source's optical axis and its focal length near the axis.
  Eigen::Vector2d centre;
  Eigen::Vector2d off_axis;
  source.Project(Eigen::Vector3d::UnitZ(), &centre);
  source.Project(Eigen::Vector3d(std::tan(kFocalProbeAngle), 0.0, 1.0), &off_axis);
  const double f = (off_axis - centre).norm() / std::tan(kFocalProbeAngle);
  typename Model::Params params = InitialParams<Model>(f, centre.x(), centre.y());
  const camera::Camera initial(Model(params), source.width(), source.height());

  const std::vector<Sample> samples = GridSamples(source, options.grid_step_px);
  summary->num_samples = static_cast<int>(samples.size());
  if (samples.empty()) {
    summary->message = "the source camera has no valid pixel on the grid";
    return initial;
  }
  // The distortion-free start must see every ray, or the solver cannot even begin (a pinhole
  // cannot see a fisheye's rays beyond 84 degrees).
  const Model initial_model(params);
  for (const Sample& sample : samples) {
    Eigen::Vector2d uv;
    if (!initial_model.Project(sample.ray, &uv)) {
      const double theta = std::atan2(sample.ray.head<2>().norm(), sample.ray.z());
      summary->message = fmt::format(
          "a {} model cannot see pixel ({}, {}), {:.1f} degrees off the optical axis (its limit "
          "without distortion is {:.1f} degrees)",
          Model::kName, sample.pixel.x(), sample.pixel.y(), theta * 180.0 / std::numbers::pi,
          initial_model.MaxIncidenceAngle() * 180.0 / std::numbers::pi);
      return initial;
    }
  }
  internal::SolveSettings settings;
  settings.name = "camera fit";
  settings.robust_loss = RobustLoss::kNone;  // a model's own pixels have no outliers
  settings.max_iterations = options.max_iterations;
  settings.function_tolerance = options.function_tolerance;
  settings.parameter_tolerance = 0.0;  // converge to rounding: function_tolerance alone decides
  settings.gradient_tolerance = 0.0;
  internal::RobustSolver solver(settings, [&](ceres::Problem* problem, ceres::LossFunction* loss) {
    for (const Sample& sample : samples) {
      problem->AddResidualBlock(ReprojectionResidual<Model>::Create(sample.ray, sample.pixel), loss,
                                params.data());
    }
  });
  solver.ScaleBlock(params.data(), Model::kNumParams);
  const bool solved = solver.Run(0);
  summary->iterations = solver.iterations();

  std::string why;
  if (!solved || !Model::ParamsAreValid(params, &why)) {
    summary->message = fmt::format("the solver found no usable {} parameters: {}{}", Model::kName,
                                   solver.failure(), why.empty() ? "" : "; " + why);
    return initial;
  }
  const Model model(params);
  // Errors on the evaluation grid; every pixel's ray must be valid for the fitted model.
  double sum_squared = 0.0;
  for (const Sample& sample : GridSamples(source, options.evaluation_step_px)) {
    Eigen::Vector2d uv;
    if (!model.Project(sample.ray, &uv)) {
      summary->message = fmt::format("the fitted {} model cannot see pixel ({}, {}) of the image",
                                     Model::kName, sample.pixel.x(), sample.pixel.y());
      return initial;
    }
    const double error = (uv - sample.pixel).norm();
    sum_squared += error * error;
    summary->max_error_px = std::max(summary->max_error_px, error);
    ++summary->num_evaluated;
  }
  summary->rms_error_px = std::sqrt(sum_squared / std::max(summary->num_evaluated, 1));
  summary->termination = solver.converged() ? CameraFitSummary::Termination::kConverged
                                            : CameraFitSummary::Termination::kNoConvergence;
  summary->message =
      fmt::format("{} fit to {}: {}", Model::kName, source.model_name(), solver.summary().message);
  summary->time_s = stopwatch.ElapsedSeconds();
  return camera::Camera(model, source.width(), source.height());
}

}  // namespace

bool CameraFitOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.Positive("grid_step_px", grid_step_px) &&
         check.Positive("evaluation_step_px", evaluation_step_px) &&
         check.Solve(max_iterations, function_tolerance, 0.0);
}

std::string CameraFitSummary::BriefReport() const {
  if (termination == Termination::kFailed) return "camera fit failed: " + message;
  return fmt::format("{} ({} iterations): RMS {:.4f} px, max {:.4f} px over {} pixels ({:.2f} s)",
                     message, iterations, rms_error_px, max_error_px, num_evaluated, time_s);
}

camera::Camera FitCameraModel(const camera::Camera& source, camera::CameraModelType target,
                              const CameraFitOptions& options, CameraFitSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("camera fit options: " + why);
  std::optional<camera::Camera> result;
  camera::CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType == target) result.emplace(Fit<Model>(source, options, summary));
  });
  return std::move(*result);
}

}  // namespace pickplace::calib
