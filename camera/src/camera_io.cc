#include "pickplace/camera/camera_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"

namespace pickplace::camera {
namespace {

constexpr const char* kModelKey = "model";
constexpr const char* kWidthKey = "image_width_px";
constexpr const char* kHeightKey = "image_height_px";
constexpr const char* kParamsKey = "params";

// Names OpenCV-side tools use for the two models OpenCV has; the first is the one we write.
constexpr std::array<std::string_view, 4> kOpenCvPinholeNames = {"plumb_bob", "radtan", "pinhole",
                                                                 "radial-tangential"};
constexpr std::array<std::string_view, 4> kOpenCvFisheyeNames = {"equidistant", "fisheye", "kb4",
                                                                 "kannala_brandt"};

// The names of `type`'s parameters.
std::vector<std::string> ParamNames(CameraModelType type) {
  std::vector<std::string> names;
  CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType == type) names.assign(Model::kParamNames.begin(), Model::kParamNames.end());
  });
  return names;
}

// Builds the camera, turning the model's complaint into an error on `node`.
Camera MakeCamera(const YamlNode& node, CameraModelType type, int width_px, int height_px,
                  const Eigen::VectorXd& params) {
  try {
    return Camera(type, width_px, height_px, params);
  } catch (const Error& e) {
    node.Fail(e.what());
  }
}

}  // namespace

Camera ReadCamera(const YamlNode& node) {
  const YamlNode model_node = node[kModelKey];
  CameraModelType type;
  try {
    type = ParseCameraModelType(model_node.AsString());
  } catch (const Error& e) {
    model_node.Fail(e.what());
  }
  const YamlNode width_node = node[kWidthKey];
  const YamlNode height_node = node[kHeightKey];
  const int width_px = width_node.AsInt();
  const int height_px = height_node.AsInt();
  if (width_px <= 0) width_node.Fail(fmt::format("must be a positive integer, got {}", width_px));
  if (height_px <= 0) {
    height_node.Fail(fmt::format("must be a positive integer, got {}", height_px));
  }

  const YamlNode params_node = node[kParamsKey];
  const std::vector<std::string> names = ParamNames(type);
  const std::string expected = fmt::format("{}", fmt::join(names, ", "));
  for (const std::string& key : params_node.Keys()) {
    if (std::find(names.begin(), names.end(), key) == names.end()) {
      params_node.Fail(fmt::format("unknown parameter '{}' for model {} (expects {})", key,
                                   CameraModelName(type), expected));
    }
  }
  Eigen::VectorXd params(static_cast<int>(names.size()));
  for (size_t i = 0; i < names.size(); ++i) {
    if (!params_node.Has(names[i])) {
      params_node.Fail(fmt::format("missing parameter '{}' (model {} has {} parameters: {})",
                                   names[i], CameraModelName(type), names.size(), expected));
    }
    params[static_cast<int>(i)] = params_node[names[i]].AsDouble();
  }
  if (width_px > kMaxImageSidePx) {
    width_node.Fail(fmt::format("must be at most {} px, got {}", kMaxImageSidePx, width_px));
  }
  if (height_px > kMaxImageSidePx) {
    height_node.Fail(fmt::format("must be at most {} px, got {}", kMaxImageSidePx, height_px));
  }
  Camera camera = MakeCamera(params_node, type, width_px, height_px, params);
  std::string why;
  if (!CoversImage(camera, &why)) params_node.Fail(why);
  return camera;
}

Camera ReadCameraFile(const std::filesystem::path& path) {
  return ReadCamera(YamlNode::LoadFile(path));
}

Camera LoadCamera(const std::string& user_path, std::string_view builtin_name) {
  const ConfigText config = LoadConfigText(user_path, builtin_name);
  return ReadCamera(YamlNode::LoadString(config.text, config.source));
}

void EmitCamera(YAML::Emitter& out, const Camera& camera) {
  out << YAML::BeginMap;
  out << YAML::Key << kModelKey << YAML::Value << std::string(camera.model_name());
  out << YAML::Key << kWidthKey << YAML::Value << camera.width();
  out << YAML::Key << kHeightKey << YAML::Value << camera.height();
  out << YAML::Key << kParamsKey << YAML::Value << YAML::BeginMap;
  for (int i = 0; i < camera.num_params(); ++i) {
    out << YAML::Key << camera.ParamName(i) << YAML::Value << camera.params()[i];
  }
  out << YAML::EndMap << YAML::EndMap;
}

std::string CameraToYaml(const Camera& camera, std::string_view header_comment) {
  std::string text;
  size_t start = 0;
  while (start < header_comment.size()) {
    size_t end = header_comment.find('\n', start);
    if (end == std::string_view::npos) end = header_comment.size();
    const std::string_view line = header_comment.substr(start, end - start);
    text += line.empty() ? "#\n" : fmt::format("# {}\n", line);
    start = end + 1;
  }
  YAML::Emitter out;
  out.SetDoublePrecision(17);  // max_digits10: doubles survive the round trip exactly
  EmitCamera(out, camera);
  text += out.c_str();
  text += "\n";
  return text;
}

void WriteCameraFile(const std::filesystem::path& path, const Camera& camera,
                     std::string_view header_comment) {
  WriteFileAtomically(path, CameraToYaml(camera, header_comment));
}

namespace {

// Reading OpenCV FileStorage, with errors that name the source and the field.
class OpenCvReader {
 public:
  OpenCvReader(const std::string& text, std::string source) : source_(std::move(source)) {
    try {
      storage_.open(text,
                    cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
      throw Error(
          fmt::format("{}: not a valid OpenCV FileStorage YAML file: {}", source_, e.what()));
    }
    if (!storage_.isOpened()) {
      throw Error(fmt::format("{}: not a valid OpenCV FileStorage YAML file", source_));
    }
  }

  [[noreturn]] void Fail(std::string_view field, std::string_view what) const {
    throw Error(fmt::format("{}: field '{}': {}", source_, field, what));
  }

  cv::FileNode Required(const char* field) const {
    const cv::FileNode node = storage_[field];
    if (node.empty() || node.isNone()) Fail(field, "missing");
    return node;
  }

  bool Has(const char* field) const {
    const cv::FileNode node = storage_[field];
    return !node.empty() && !node.isNone();
  }

  int PositiveInt(const char* field) const {
    const cv::FileNode node = Required(field);
    if (!node.isInt()) Fail(field, "must be an integer");
    const int value = static_cast<int>(node);
    if (value <= 0) Fail(field, fmt::format("must be a positive integer, got {}", value));
    return value;
  }

  // A matrix as an opencv-matrix or as a ROS-style map {rows, cols, data}; entries must be finite.
  cv::Mat Matrix(const char* field) const {
    const cv::FileNode node = Required(field);
    cv::Mat mat;
    try {
      if (node.isMap() && node["dt"].empty()) {
        // ROS layout: no element type tag, plain rows / cols / data.
        if (!node["rows"].isInt() || !node["cols"].isInt() || !node["data"].isSeq()) {
          Fail(field, "must be an opencv-matrix or a map of rows, cols and data");
        }
        const int rows = static_cast<int>(node["rows"]);
        const int cols = static_cast<int>(node["cols"]);
        std::vector<double> data;
        node["data"] >> data;
        if (rows <= 0 || cols <= 0 || static_cast<size_t>(rows * cols) != data.size()) {
          Fail(field, fmt::format("rows x cols = {} x {} does not match {} data values", rows, cols,
                                  data.size()));
        }
        mat = cv::Mat(data, true).reshape(1, rows);
      } else {
        node >> mat;
      }
    } catch (const cv::Exception& e) {
      Fail(field, fmt::format("is not a matrix: {}", e.what()));
    }
    if (mat.empty()) Fail(field, "must be a matrix");
    mat.convertTo(mat, CV_64F);
    for (int i = 0; i < static_cast<int>(mat.total()); ++i) {
      const double value = mat.at<double>(i);
      if (!std::isfinite(value)) {
        Fail(fmt::format("{}[{}]", field, i),
             fmt::format("must be a finite number, got {}", value));
      }
    }
    return mat;
  }

  std::string String(const char* field) const {
    const cv::FileNode node = Required(field);
    if (!node.isString()) Fail(field, "must be a string");
    return static_cast<std::string>(node);
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
  cv::FileStorage storage_;
};

template <size_t N>
bool Contains(const std::array<std::string_view, N>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

Camera ReadOpenCvCamera(const std::string& text, const std::string& source) {
  const OpenCvReader reader(text, source);
  const int width_px = reader.PositiveInt("image_width");
  const int height_px = reader.PositiveInt("image_height");
  const cv::Mat k = reader.Matrix("camera_matrix");
  if (k.rows != 3 || k.cols != 3) {
    reader.Fail("camera_matrix", fmt::format("must be 3x3, got {}x{}", k.rows, k.cols));
  }
  if (k.at<double>(0, 1) != 0.0 || k.at<double>(1, 0) != 0.0 || k.at<double>(2, 0) != 0.0 ||
      k.at<double>(2, 1) != 0.0 || k.at<double>(2, 2) != 1.0) {
    reader.Fail("camera_matrix", "must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)");
  }
  const cv::Mat dist = reader.Matrix("distortion_coefficients");
  if (dist.rows != 1 && dist.cols != 1) {
    reader.Fail("distortion_coefficients",
                fmt::format("must be a row or a column, got {}x{}", dist.rows, dist.cols));
  }
  const int num_dist = static_cast<int>(dist.total());

  // distortion_model is optional for 5 coefficients (only the pinhole model has 5).
  std::string model_name;
  if (reader.Has("distortion_model")) {
    model_name = reader.String("distortion_model");
  } else if (num_dist == 4) {
    reader.Fail("distortion_model",
                "missing, and 4 distortion coefficients could be pinhole or fisheye");
  } else {
    model_name = std::string(kOpenCvPinholeNames[0]);
  }

  const double fx = k.at<double>(0, 0);
  const double fy = k.at<double>(1, 1);
  const double cx = k.at<double>(0, 2);
  const double cy = k.at<double>(1, 2);
  Eigen::VectorXd params;
  CameraModelType type;
  if (Contains(kOpenCvFisheyeNames, model_name)) {
    type = CameraModelType::kKannalaBrandt4;
    if (num_dist != 4) {
      reader.Fail("distortion_coefficients",
                  fmt::format("the fisheye model has 4 coefficients (k1..k4), got {}", num_dist));
    }
    params.resize(8);
    params << fx, fy, cx, cy, dist.at<double>(0), dist.at<double>(1), dist.at<double>(2),
        dist.at<double>(3);
  } else if (Contains(kOpenCvPinholeNames, model_name)) {
    type = CameraModelType::kPinholeRadtan;
    // OpenCV's longer vectors (8, 12, 14) extend these five; accept them only when the extra
    // terms are zero, since the model here has none of them.
    if (num_dist < 4) {
      reader.Fail(
          "distortion_coefficients",
          fmt::format("needs 4 or 5 coefficients (k1, k2, p1, p2[, k3]), got {}", num_dist));
    }
    for (int i = 5; i < num_dist; ++i) {
      if (dist.at<double>(i) != 0.0) {
        reader.Fail(fmt::format("distortion_coefficients[{}]", i),
                    fmt::format("is {}, but only OpenCV's first 5 coefficients are supported",
                                dist.at<double>(i)));
      }
    }
    params.resize(9);
    params << fx, fy, cx, cy, dist.at<double>(0), dist.at<double>(1), dist.at<double>(2),
        dist.at<double>(3), num_dist >= 5 ? dist.at<double>(4) : 0.0;
  } else {
    reader.Fail("distortion_model", fmt::format("unknown model '{}' (valid: {}, {})", model_name,
                                                fmt::join(kOpenCvPinholeNames, ", "),
                                                fmt::join(kOpenCvFisheyeNames, ", ")));
  }
  if (width_px > kMaxImageSidePx || height_px > kMaxImageSidePx) {
    throw Error(fmt::format("{}: image {}x{} px is larger than {} px on a side", source, width_px,
                            height_px, kMaxImageSidePx));
  }
  std::optional<Camera> camera;
  try {
    camera.emplace(type, width_px, height_px, params);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", source, e.what()));
  }
  std::string why;
  if (!CoversImage(*camera, &why)) throw Error(fmt::format("{}: {}", source, why));
  return *camera;
}

Camera ReadOpenCvCameraFile(const std::filesystem::path& path) {
  return ReadOpenCvCamera(ReadFileToString(path), path.string());
}

std::string CameraToOpenCvYaml(const Camera& camera) {
  const Eigen::VectorXd& p = camera.params();
  cv::Mat dist;
  std::string_view model_name;
  switch (camera.type()) {
    case CameraModelType::kKannalaBrandt4:
      dist = (cv::Mat_<double>(1, 4) << p[4], p[5], p[6], p[7]);
      model_name = kOpenCvFisheyeNames[0];
      break;
    case CameraModelType::kPinholeRadtan:
      dist = (cv::Mat_<double>(1, 5) << p[4], p[5], p[6], p[7], p[8]);
      model_name = kOpenCvPinholeNames[0];
      break;
    default:
      throw Error(
          fmt::format("OpenCV has no {} camera model; fit a kb4 or pinhole model to it first",
                      camera.model_name()));
  }
  const cv::Mat k = (cv::Mat_<double>(3, 3) << p[0], 0.0, p[2], 0.0, p[1], p[3], 0.0, 0.0, 1.0);
  cv::FileStorage storage(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  storage << "image_width" << camera.width();
  storage << "image_height" << camera.height();
  storage << "camera_matrix" << k;
  storage << "distortion_coefficients" << dist;
  storage << "distortion_model" << std::string(model_name);
  return storage.releaseAndGetString();
}

void WriteOpenCvCameraFile(const std::filesystem::path& path, const Camera& camera) {
  WriteFileAtomically(path, CameraToOpenCvYaml(camera));
}

}  // namespace pickplace::camera
