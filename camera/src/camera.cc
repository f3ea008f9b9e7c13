#include "pickplace/camera/camera.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "pickplace/core/error.h"

namespace pickplace::camera {
namespace {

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

}  // namespace pickplace::camera
