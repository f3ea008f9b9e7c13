#include "pickplace/camera/camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "pickplace/core/error.h"

namespace pickplace::camera {
namespace {

// CoversImage samples the lines from the principal point this far apart [px] (and at least
// kMinLineSamples times), accepts a round trip this far off [px] (the models' inverses converge
// to far less; the Scaramuzza model's fitted inverse polynomial is good to a few thousandths), and
// wants at least this angle between the axis and the farthest pixel [rad].
constexpr double kCoverageStepPx = 2.0;
constexpr int kMinLineSamples = 8;
constexpr double kRoundTripTolerancePx = 0.05;
constexpr double kMinFieldAngleRad = 1.0 * M_PI / 180.0;
constexpr double kRadToDeg = 180.0 / M_PI;

// Checks the image size and the parameters against the model; throws pickplace::Error.
Eigen::VectorXd ValidatedParams(CameraModelType type, int width_px, int height_px,
                                Eigen::VectorXd params) {
  const std::string_view name = CameraModelName(type);
  if (width_px <= 0 || height_px <= 0) {
    throw Error(fmt::format("camera ({}): image size must be positive, got {}x{}", name, width_px,
                            height_px));
  }
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType != type) return;
    if (params.size() != Model::kNumParams) {
      throw Error(fmt::format("camera ({}): needs {} parameters ({}), got {}", name,
                              Model::kNumParams, fmt::join(Model::kParamNames, ", "),
                              params.size()));
    }
    for (int i = 0; i < Model::kNumParams; ++i) {
      if (!std::isfinite(params[i])) {
        throw Error(fmt::format("camera ({}): parameter '{}' must be a finite number, got {}", name,
                                Model::kParamNames[i], params[i]));
      }
    }
    std::string why;
    if (!Model::ParamsAreValid(params, &why)) {
      throw Error(fmt::format("camera ({}): {}", name, why));
    }
  });
  return params;
}

CameraModels::Variant<double> MakeModel(CameraModelType type, const Eigen::VectorXd& params) {
  std::optional<CameraModels::Variant<double>> model;
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType == type) {
      model.emplace(std::in_place_type<Model>,
                    typename Model::Params(params.head<Model::kNumParams>()));
    }
  });
  return std::move(*model);  // ValidatedParams has checked that the type is known
}

}  // namespace

Camera::Camera(CameraModelType type, int width_px, int height_px, Eigen::VectorXd params)
    : type_(type),
      width_px_(width_px),
      height_px_(height_px),
      params_(ValidatedParams(type, width_px, height_px, std::move(params))),
      model_(MakeModel(type, params_)) {}

const char* Camera::ParamName(int i) const {
  return Visit([i](const auto& model) { return model.ParamName(i); });
}

double Camera::MaxIncidenceAngle() const {
  return Visit([](const auto& model) { return model.MaxIncidenceAngle(); });
}

bool Camera::Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const {
  return Visit([&](const auto& model) { return model.Project(p_camera, pixel); });
}

bool Camera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  return Visit([&](const auto& model) { return model.Unproject(pixel, ray); });
}

bool Camera::IsInImage(const Eigen::Vector2d& pixel, double border_px) const {
  // Pixel centres are at integers, so the image covers [-0.5, size - 0.5].
  constexpr double kHalfPixel = 0.5;
  return pixel.x() >= border_px - kHalfPixel && pixel.y() >= border_px - kHalfPixel &&
         pixel.x() <= width_px_ - kHalfPixel - border_px &&
         pixel.y() <= height_px_ - kHalfPixel - border_px;
}

std::string Camera::ToString() const {
  std::string text = fmt::format("{} {}x{}:", model_name(), width_px_, height_px_);
  for (int i = 0; i < num_params(); ++i)
    text += fmt::format(" {}={:.10g}", ParamName(i), params_[i]);
  return text;
}

bool CoversImage(const Camera& camera, std::string* why) {
  const auto fail = [&](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  const int w = camera.width(), h = camera.height();
  if (w > kMaxImageSidePx || h > kMaxImageSidePx) {
    return fail(
        fmt::format("image {}x{} px is larger than {} px on a side", w, h, kMaxImageSidePx));
  }
  Eigen::Vector2d centre;
  if (!camera.Project(Eigen::Vector3d::UnitZ(), &centre) || !centre.allFinite() ||
      !camera.IsInImage(centre)) {
    return fail(
        fmt::format("the optical axis meets the image at ({:.6g}, {:.6g}) px, outside "
                    "the {}x{} image (check the principal point)",
                    centre.x(), centre.y(), w, h));
  }
  const double x0 = -0.5, y0 = -0.5, x1 = w - 0.5, y1 = h - 0.5;
  const std::array<Eigen::Vector2d, 8> targets = {
      Eigen::Vector2d(x0, y0),         Eigen::Vector2d(x1, y0),
      Eigen::Vector2d(x0, y1),         Eigen::Vector2d(x1, y1),
      Eigen::Vector2d(centre.x(), y0), Eigen::Vector2d(centre.x(), y1),
      Eigen::Vector2d(x0, centre.y()), Eigen::Vector2d(x1, centre.y())};
  double max_angle = 0.0;
  for (const Eigen::Vector2d& target : targets) {
    const double length = (target - centre).norm();
    const int n = std::max(kMinLineSamples, static_cast<int>(std::ceil(length / kCoverageStepPx)));
    double previous = 0.0;
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector2d p = centre + (target - centre) * (static_cast<double>(k) / n);
      Eigen::Vector3d ray;
      if (!camera.Unproject(p, &ray) || !ray.allFinite()) {
        return fail(
            fmt::format("pixel ({:.1f}, {:.1f}) has no ray: the lens parameters do not "
                        "cover the image",
                        p.x(), p.y()));
      }
      const double angle = std::atan2(ray.head<2>().norm(), ray.z());
      if (!(angle > previous)) {
        return fail(fmt::format(
            "the projection folds back: pixel ({:.1f}, {:.1f}) sees {:.4g} deg from the axis, "
            "nearer the centre {:.4g} deg (check the distortion parameters)",
            p.x(), p.y(), angle * kRadToDeg, previous * kRadToDeg));
      }
      Eigen::Vector2d back;
      if (!camera.Project(ray, &back) || !((back - p).norm() <= kRoundTripTolerancePx)) {
        return fail(
            fmt::format("pixel ({:.1f}, {:.1f}) does not project back onto itself "
                        "(got ({:.6g}, {:.6g})): the lens parameters are inconsistent",
                        p.x(), p.y(), back.x(), back.y()));
      }
      previous = angle;
    }
    max_angle = std::max(max_angle, previous);
  }
  if (max_angle < kMinFieldAngleRad) {
    return fail(
        fmt::format("the image spans only {:.3g} deg from the axis (check the focal "
                    "length and distortion)",
                    max_angle * kRadToDeg));
  }
  return true;
}

}  // namespace pickplace::camera
