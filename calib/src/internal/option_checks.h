// The checks behind the Options structs' IsValid(std::string* why): each names the field, the
// rule and the value in *why when it fails (why may be null), so every solver words them alike.
//
//   OptionChecks check(why);
//   return check.Positive("robust_loss_scale_px", robust_loss_scale_px) &&
//          check.AtLeast("max_iterations", max_iterations, 1);
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <string_view>
#include <utility>

namespace pickplace::calib::internal {

class OptionChecks {
 public:
  explicit OptionChecks(std::string* why) : why_(why) {}

  // `holds`, or false with "<name> must be <rule>, got <value>".
  bool Require(bool holds, std::string_view name, double value, std::string_view rule) {
    return holds || Fail(fmt::format("{} must be {}, got {}", name, rule, value));
  }
  bool Positive(std::string_view name, double value) {
    return Require(value > 0.0 && std::isfinite(value), name, value, "> 0");
  }
  bool NonNegative(std::string_view name, double value) {
    return Require(value >= 0.0 && std::isfinite(value), name, value, ">= 0");
  }
  bool Greater(std::string_view name, double value, double bound) {
    return Require(value > bound && std::isfinite(value), name, value, fmt::format("> {}", bound));
  }
  bool AtLeast(std::string_view name, double value, double bound) {
    return Require(value >= bound, name, value, fmt::format(">= {}", bound));
  }
  // Tolerances and iteration limits of a Levenberg-Marquardt solve.
  bool Solve(int max_iterations, double function_tolerance, double parameter_tolerance) {
    return AtLeast("max_iterations", max_iterations, 1) &&
           NonNegative("function_tolerance", function_tolerance) &&
           NonNegative("parameter_tolerance", parameter_tolerance);
  }
  bool Fail(std::string message) {
    if (why_ != nullptr) *why_ = std::move(message);
    return false;
  }

 private:
  std::string* why_;
};

}  // namespace pickplace::calib::internal
