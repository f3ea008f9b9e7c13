#include "pickplace/core/yaml.h"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <vector>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"

namespace pickplace {
namespace {

// Tolerance for accepting a 3x3 block as a rotation: files carry about 15 significant digits, and
// poses written by hand to 6 digits must still load.
constexpr double kRotationTolerance = 1e-5;
// Deeper nesting than this, or more nodes (aliases repeat a subtree without copying it, so a
// short file can stand for billions of nodes), is not a file of ours.
constexpr int kMaxDepth = 64;
constexpr long kMaxNodes = 1'000'000;

// yaml-cpp keeps every copy of a repeated key and answers lookups with the first, so a typo'd
// duplicate would silently lose; this refuses them, naming the line (1-based) of the repeat.
void RejectDuplicateKeys(const YAML::Node& node, const std::string& source, int depth,
                         long* nodes) {
  if (depth > kMaxDepth) {
    throw Error(fmt::format("{}: nested deeper than {} levels", source, kMaxDepth));
  }
  if (++*nodes > kMaxNodes) {
    throw Error(fmt::format("{}: more than {} values (aliases included)", source, kMaxNodes));
  }
  if (node.IsMap()) {
    std::vector<std::string> seen;
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("<complex>");
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
        throw Error(
            fmt::format("{}:{}: duplicate key '{}'", source, kv.first.Mark().line + 1, key));
      }
      seen.push_back(key);
      RejectDuplicateKeys(kv.second, source, depth + 1, nodes);
    }
  } else if (node.IsSequence()) {
    for (const auto& child : node) RejectDuplicateKeys(child, source, depth + 1, nodes);
  }
}

}  // namespace

YamlNode YamlNode::LoadFile(const std::filesystem::path& path) {
  return LoadString(ReadFileToString(path), path.string());
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& source) {
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}: not valid YAML: {}", source, e.what()));
  }
  if (!node.IsDefined() || node.IsNull()) throw Error(fmt::format("{}: file is empty", source));
  long nodes = 0;
  RejectDuplicateKeys(node, source, 0, &nodes);
  return YamlNode(node, std::make_shared<const std::string>(source), "");
}

void YamlNode::Fail(std::string_view what) const {
  if (path_.empty()) throw Error(fmt::format("{}: {}", *source_, what));
  throw Error(fmt::format("{}: field '{}': {}", *source_, path_, what));
}

std::string YamlNode::ValueText() const {
  if (node_.IsScalar()) return node_.Scalar();
  if (node_.IsSequence()) return "a sequence";
  if (node_.IsMap()) return "a map";
  return "null";
}

YamlNode YamlNode::operator[](std::string_view key) const {
  std::optional<YamlNode> child = Find(key);
  if (!child) {
    const std::string child_path =
        path_.empty() ? std::string(key) : path_ + "." + std::string(key);
    YamlNode(node_, source_, child_path).Fail("missing");
  }
  return *child;
}

std::optional<YamlNode> YamlNode::Find(std::string_view key) const {
  if (!node_.IsMap()) Fail(fmt::format("expected a map, got {}", ValueText()));
  const std::string k(key);
  YAML::Node child = node_[k];
  if (!child.IsDefined() || child.IsNull()) return std::nullopt;
  return YamlNode(child, source_, path_.empty() ? k : path_ + "." + k);
}

YamlNode YamlNode::At(size_t i) const {
  if (!node_.IsSequence()) Fail(fmt::format("expected a sequence, got {}", ValueText()));
  if (i >= node_.size()) Fail(fmt::format("has {} elements, index {} requested", node_.size(), i));
  return YamlNode(node_[i], source_, fmt::format("{}[{}]", path_, i));
}

size_t YamlNode::SequenceSize() const {
  if (!node_.IsSequence()) Fail(fmt::format("expected a sequence, got {}", ValueText()));
  return node_.size();
}

std::vector<std::string> YamlNode::Keys() const {
  if (!node_.IsMap()) Fail(fmt::format("expected a map, got {}", ValueText()));
  std::vector<std::string> keys;
  for (const auto& kv : node_) keys.push_back(kv.first.as<std::string>());
  return keys;
}

double YamlNode::AsDouble() const {
  if (!node_.IsScalar()) Fail(fmt::format("must be a finite number, got {}", ValueText()));
  double value = 0.0;
  try {
    value = node_.as<double>();
  } catch (const YAML::Exception&) {
    Fail(fmt::format("must be a finite number, got '{}'", node_.Scalar()));
  }
  if (!std::isfinite(value)) Fail(fmt::format("must be a finite number, got '{}'", node_.Scalar()));
  return value;
}

double YamlNode::AsDoubleInRange(double min, double max) const {
  const double value = AsDouble();
  if (value < min || value > max) {
    Fail(fmt::format("must be within [{}, {}], got {}", min, max, value));
  }
  return value;
}

int YamlNode::AsInt() const {
  if (!node_.IsScalar()) Fail(fmt::format("must be an integer, got {}", ValueText()));
  try {
    return node_.as<int>();
  } catch (const YAML::Exception&) {
    Fail(fmt::format("must be an integer, got '{}'", node_.Scalar()));
  }
}

bool YamlNode::AsBool() const {
  if (!node_.IsScalar()) Fail(fmt::format("must be true or false, got {}", ValueText()));
  try {
    return node_.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(fmt::format("must be true or false, got '{}'", node_.Scalar()));
  }
}

std::string YamlNode::AsString() const {
  if (!node_.IsScalar()) Fail(fmt::format("must be a string, got {}", ValueText()));
  return node_.Scalar();
}

std::vector<double> YamlNode::AsDoubles(int expected_size) const {
  if (!node_.IsSequence()) Fail(fmt::format("must be a sequence of numbers, got {}", ValueText()));
  if (expected_size >= 0 && node_.size() != static_cast<size_t>(expected_size)) {
    Fail(fmt::format("must have {} numbers, has {}", expected_size, node_.size()));
  }
  std::vector<double> values;
  values.reserve(node_.size());
  for (size_t i = 0; i < node_.size(); ++i) values.push_back(At(i).AsDouble());
  return values;
}

Eigen::Isometry3d YamlNode::AsPose() const {
  if (!node_.IsSequence() || node_.size() != 4) Fail("must be a 4x4 matrix given as 4 rows");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) m.row(r) = At(r).AsVector<4>().transpose();
  if (m.row(3).cwiseAbs().head<3>().maxCoeff() > kRotationTolerance ||
      std::abs(m(3, 3) - 1.0) > kRotationTolerance) {
    Fail("last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthonormality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormality > kRotationTolerance || r.determinant() < 0.0) {
    Fail(fmt::format("rotation part is not a rotation (|R^T R - I| = {:.3g}, det = {:.6f})",
                     orthonormality, r.determinant()));
  }
  // Re-orthonormalise so that 6-digit files give an exact rotation.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  pose.translation() = m.block<3, 1>(0, 3);
  return pose;
}

void EmitPose(YAML::Emitter& out, const Eigen::Isometry3d& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  out << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    const Eigen::RowVector4d row = m.row(r);
    EmitDoubles(out, row.data(), 4);
  }
  out << YAML::EndSeq;
}

void EmitDoubles(YAML::Emitter& out, const double* values, int n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << values[i];
  out << YAML::EndSeq;
}

}  // namespace pickplace
