// Reading the documents' fields with errors that name the source, the field and the value,
// in the manner of core/yaml.h:
//   JsonField doc(json, "report.json");
//   double rms = doc["rms_px"].AsDouble();  // "report.json: field 'rms_px': must be a finite
//                                           //  number, got "abc""
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pickplace::report::internal {

class JsonField {
 public:
  JsonField(const nlohmann::json& value, std::string source, std::string path = "")
      : value_(&value), source_(std::move(source)), path_(std::move(path)) {}

  const nlohmann::json& json() const { return *value_; }
  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }

  // Present and not null.
  bool Has(std::string_view key) const;
  // A required member of an object (throws when this is not an object or it is missing/null).
  JsonField operator[](std::string_view key) const;
  // A member, or nullopt when absent or null (throws when this is not an object).
  std::optional<JsonField> Find(std::string_view key) const;
  // Element i of an array.
  JsonField At(size_t i) const;
  size_t ArraySize() const;  // throws when this is not an array
  bool IsNull() const { return value_->is_null(); }

  double AsDouble() const;  // finite numbers only
  // A finite number, or NaN for null (a value the writer did not have).
  double AsDoubleOrNaN() const;
  int AsInt() const;
  bool AsBool() const;
  std::string AsString() const;
  // An array of finite numbers (null elements as NaN when allow_null); expected_size < 0: any.
  std::vector<double> AsDoubles(int expected_size = -1, bool allow_null = false) const;
  // A 4x4 pose as rows; the last row must be (0, 0, 0, 1).
  nlohmann::json AsPoseRows() const;

  // Shorthands for optional members.
  double DoubleOr(std::string_view key, double fallback) const;
  std::string StringOr(std::string_view key, const std::string& fallback) const;

  // Throws pickplace::Error("<source>: field '<path>': <what>").
  [[noreturn]] void Fail(std::string_view what) const;

 private:
  const nlohmann::json* value_;
  std::string source_;
  std::string path_;
};

// The value quoted in messages: short JSON text.
std::string Quote(const nlohmann::json& value);

}  // namespace pickplace::report::internal
