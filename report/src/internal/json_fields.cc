#include "internal/json_fields.h"

#include <fmt/format.h>

#include <cmath>

#include "pickplace/core/error.h"

namespace pickplace::report::internal {
namespace {

// Longest quoted value in a message [characters].
constexpr size_t kMaxQuotedLength = 60;

std::string Join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

}  // namespace

std::string Quote(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > kMaxQuotedLength) text = text.substr(0, kMaxQuotedLength) + "...";
  return text;
}

void JsonField::Fail(std::string_view what) const {
  if (path_.empty()) throw Error(fmt::format("{}: {}", source_, what));
  throw Error(fmt::format("{}: field '{}': {}", source_, path_, what));
}

bool JsonField::Has(std::string_view key) const {
  return value_->is_object() && value_->contains(key) && !(*value_)[std::string(key)].is_null();
}

JsonField JsonField::operator[](std::string_view key) const {
  if (!value_->is_object()) Fail(fmt::format("must be an object, got {}", Quote(*value_)));
  const auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) {
    JsonField(*value_, source_, Join(path_, key)).Fail("missing");
  }
  return JsonField(*it, source_, Join(path_, key));
}

std::optional<JsonField> JsonField::Find(std::string_view key) const {
  if (!value_->is_object()) Fail(fmt::format("must be an object, got {}", Quote(*value_)));
  const auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) return std::nullopt;
  return JsonField(*it, source_, Join(path_, key));
}

size_t JsonField::ArraySize() const {
  if (!value_->is_array()) Fail(fmt::format("must be an array, got {}", Quote(*value_)));
  return value_->size();
}

JsonField JsonField::At(size_t i) const {
  if (i >= ArraySize()) Fail(fmt::format("has {} elements, element {} is missing", ArraySize(), i));
  return JsonField((*value_)[i], source_, fmt::format("{}[{}]", path_, i));
}

double JsonField::AsDouble() const {
  if (!value_->is_number() || !std::isfinite(value_->get<double>()))
    Fail(fmt::format("must be a finite number, got {}", Quote(*value_)));
  return value_->get<double>();
}

double JsonField::AsDoubleOrNaN() const {
  if (value_->is_null()) return std::nan("");
  return AsDouble();
}

int JsonField::AsInt() const {
  if (!value_->is_number_integer()) Fail(fmt::format("must be an integer, got {}", Quote(*value_)));
  return value_->get<int>();
}

bool JsonField::AsBool() const {
  if (!value_->is_boolean()) Fail(fmt::format("must be true or false, got {}", Quote(*value_)));
  return value_->get<bool>();
}

std::string JsonField::AsString() const {
  if (!value_->is_string()) Fail(fmt::format("must be a string, got {}", Quote(*value_)));
  return value_->get<std::string>();
}

std::vector<double> JsonField::AsDoubles(int expected_size, bool allow_null) const {
  const size_t n = ArraySize();
  if (expected_size >= 0 && n != static_cast<size_t>(expected_size))
    Fail(fmt::format("must have {} numbers, got {}", expected_size, n));
  std::vector<double> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const JsonField item = At(i);
    out.push_back(allow_null ? item.AsDoubleOrNaN() : item.AsDouble());
  }
  return out;
}

nlohmann::json JsonField::AsPoseRows() const {
  if (ArraySize() != 4) Fail("must be a 4x4 pose (four rows)");
  nlohmann::json rows = nlohmann::json::array();
  for (size_t r = 0; r < 4; ++r) rows.push_back(At(r).AsDoubles(4));
  const std::vector<double> last = rows[3].get<std::vector<double>>();
  if (last[0] != 0.0 || last[1] != 0.0 || last[2] != 0.0 || last[3] != 1.0)
    Fail(fmt::format("the last row of a pose must be [0, 0, 0, 1], got {}", Quote(rows[3])));
  return rows;
}

double JsonField::DoubleOr(std::string_view key, double fallback) const {
  const std::optional<JsonField> f = Find(key);
  return f ? f->AsDouble() : fallback;
}

std::string JsonField::StringOr(std::string_view key, const std::string& fallback) const {
  const std::optional<JsonField> f = Find(key);
  return f ? f->AsString() : fallback;
}

}  // namespace pickplace::report::internal
