// Reading YAML files with errors that name the file, the field and the value.
//
//   YamlNode root = YamlNode::LoadFile("config/rbe3001.yaml");
//   double d_mm = root["dh"].At(0)["d_mm"].AsDouble();   // throws on missing / non-finite
//
// Every accessor validates: a missing field, a wrong type, a NaN or an infinity throws
// pickplace::Error("config/rbe3001.yaml: field 'dh[0].d_mm': must be a finite number, got 'nan'").
#pragma once

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pickplace {

class YamlNode {
 public:
  // Parses a file; throws pickplace::Error naming the file if it is missing or not valid YAML.
  static YamlNode LoadFile(const std::filesystem::path& path);
  // Parses text; `source` names it in messages (a path, or "<builtin>/name").
  static YamlNode LoadString(const std::string& text, const std::string& source);

  // Required child of a map. Throws if this is not a map or the key is absent.
  YamlNode operator[](std::string_view key) const;
  // Optional child of a map: nullopt when absent (or null).
  std::optional<YamlNode> Find(std::string_view key) const;
  bool Has(std::string_view key) const { return Find(key).has_value(); }
  // Element i of a sequence. Throws if this is not a sequence or i is out of range.
  YamlNode At(size_t i) const;
  // Number of elements of a sequence (throws if this is not a sequence).
  size_t SequenceSize() const;
  // Keys of a map, in file order.
  std::vector<std::string> Keys() const;
  bool IsMap() const { return node_.IsMap(); }
  bool IsSequence() const { return node_.IsSequence(); }

  double AsDouble() const;                               // finite numbers only
  double AsDoubleInRange(double min, double max) const;  // finite and within [min, max]
  int AsInt() const;
  bool AsBool() const;
  std::string AsString() const;
  // A sequence of finite numbers; `expected_size` < 0 accepts any length.
  std::vector<double> AsDoubles(int expected_size = -1) const;
  template <int N>
  Eigen::Matrix<double, N, 1> AsVector() const {
    const std::vector<double> v = AsDoubles(N);
    return Eigen::Map<const Eigen::Matrix<double, N, 1>>(v.data());
  }
  // A 4x4 homogeneous transform as four rows of four numbers; the rotation must be orthonormal
  // with determinant +1 and the last row (0, 0, 0, 1). Translation units are the caller's (mm).
  Eigen::Isometry3d AsPose() const;

  // Throws pickplace::Error("<source>: field '<path>': <what>").
  [[noreturn]] void Fail(std::string_view what) const;

  const std::string& source() const { return *source_; }
  const std::string& path() const { return path_; }  // e.g. "joints[1].limits_deg"
  const YAML::Node& raw() const { return node_; }

 private:
  YamlNode(YAML::Node node, std::shared_ptr<const std::string> source, std::string path)
      : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {}
  std::string ValueText() const;

  YAML::Node node_;
  std::shared_ptr<const std::string> source_;
  std::string path_;
};

// Emits a pose as four flow-style rows, the format YamlNode::AsPose reads.
void EmitPose(YAML::Emitter& out, const Eigen::Isometry3d& pose);
// Emits a flow-style sequence of numbers with full double precision.
void EmitDoubles(YAML::Emitter& out, const double* values, int n);

}  // namespace pickplace
