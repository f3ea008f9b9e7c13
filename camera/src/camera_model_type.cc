#include "pickplace/camera/camera_model_type.h"

#include <fmt/format.h>

#include <optional>

#include "pickplace/camera/camera_models.h"
#include "pickplace/camera/internal/camera_math.h"
#include "pickplace/core/error.h"

namespace pickplace::camera {

std::string_view CameraModelName(CameraModelType type) {
  std::string_view name;
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType == type) name = Model::kName;
  });
  if (name.empty())
    throw Error(fmt::format("unknown camera model type {}", static_cast<int>(type)));
  return name;
}

CameraModelType ParseCameraModelType(std::string_view name) {
  std::optional<CameraModelType> type;
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kName == name) type = Model::kType;
  });
  if (!type) {
    throw Error(fmt::format("unknown camera model '{}' (valid: {})", name, CameraModelNamesList()));
  }
  return *type;
}

std::vector<CameraModelType> AllCameraModelTypes() {
  std::vector<CameraModelType> types;
  CameraModels::ForEach<double>([&]<typename Model>() { types.push_back(Model::kType); });
  return types;
}

std::string CameraModelNamesList() {
  std::string names;
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (!names.empty()) names += ", ";
    names += Model::kName;
  });
  return names;
}

namespace internal {

std::string BadParamMessage(const char* name, const char* requirement, double value) {
  return fmt::format("parameter '{}' must be {}, got {}", name, requirement, value);
}

}  // namespace internal
}  // namespace pickplace::camera
