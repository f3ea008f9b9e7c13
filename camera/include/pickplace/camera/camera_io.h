// Camera files: the project's own YAML camera file, and OpenCV's FileStorage YAML.
//
// The project's camera file (named parameters, so a file says what each number is):
//
//   model: kb4                  # kb4 | scaramuzza | pinhole (camera_model_type.h)
//   image_width_px: 800
//   image_height_px: 600
//   params: {fx: 270.9, fy: 270.8, cx: 399.1, cy: 301.2, k1: 0.05, k2: -0.01, k3: 0.002, k4: 0}
//
// Pixels are 0-based (OpenCV's convention). The same map can sit inside another file (the work
// cell, a dataset manifest): read it with ReadCamera(node["camera"]), write it with EmitCamera.
// Every error names the file, the field and the value: an unknown model, a missing or unknown
// parameter, a non-finite number, a non-positive image size, parameters the model rejects.
//
// OpenCV FileStorage YAML ("%YAML:1.0", as written by OpenCV's calibration sample and read by
// cv::FileStorage): camera_matrix (3x3), distortion_coefficients (1xN), image_width,
// image_height, distortion_model ("plumb_bob" for pinhole, "equidistant" for kb4; ROS's names).
// Only kb4 and pinhole exist in OpenCV; fit a kb4 model to a Scaramuzza camera first
// (camera_fit.h).
#pragma once

#include <yaml-cpp/yaml.h>
#include <filesystem>
#include <string>
#include <string_view>

#include "pickplace/camera/camera.h"
#include "pickplace/core/yaml.h"

namespace pickplace::camera {

// Reads a camera from its map (the whole camera file, or a "camera:" field of another file).
Camera ReadCamera(const YamlNode& node);
Camera ReadCameraFile(const std::filesystem::path& path);
// The user's camera file when `user_path` is non-empty, else the built-in config file
// `builtin_name` (e.g. "lab_camera.yaml").
Camera LoadCamera(const std::string& user_path, std::string_view builtin_name);

// Emits the camera as a YAML map (the format ReadCamera reads), full double precision.
void EmitCamera(YAML::Emitter& out, const Camera& camera);
// The whole camera file; `header_comment` (may be several lines) goes first as '#' comments.
std::string CameraToYaml(const Camera& camera, std::string_view header_comment = {});
// Writes CameraToYaml atomically; throws pickplace::Error naming the path on failure.
void WriteCameraFile(const std::filesystem::path& path, const Camera& camera,
                     std::string_view header_comment = {});

// OpenCV FileStorage YAML. Also reads the ROS camera_info layout, where the matrices are maps of
// rows, cols and data. Throws pickplace::Error naming the source and field.
Camera ReadOpenCvCamera(const std::string& text, const std::string& source);
Camera ReadOpenCvCameraFile(const std::filesystem::path& path);
// Throws pickplace::Error for models OpenCV does not have (Scaramuzza).
std::string CameraToOpenCvYaml(const Camera& camera);
void WriteOpenCvCameraFile(const std::filesystem::path& path, const Camera& camera);

}  // namespace pickplace::camera
