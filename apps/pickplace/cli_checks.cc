#include "cli_checks.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>

namespace pickplace::app {
namespace {

// The whole of `text` as a double (strtod's syntax); false for "", trailing text or overflow to
// a value strtod cannot hold.
bool ParseDouble(const std::string& text, double* value) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size();
}

bool ParseInteger(const std::string& text, bool allow_sign) {
  size_t i = 0;
  if (allow_sign && i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  if (i == text.size()) return false;
  for (; i < text.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
  }
  return true;
}

std::string Quote(const std::string& text) { return fmt::format("'{}'", text); }

std::string FiniteCheck(std::string& text) {
  double value = 0.0;
  if (!ParseDouble(text, &value)) return fmt::format("{} is not a number", Quote(text));
  if (!std::isfinite(value)) return fmt::format("{} is not a finite number", Quote(text));
  return "";
}

std::string IntegerCheck(std::string& text) {
  if (!ParseInteger(text, true)) return fmt::format("{} is not a whole number", Quote(text));
  return "";
}

std::string UnsignedCheck(std::string& text) {
  if (!text.empty() && text.front() == '-' && ParseInteger(text, true)) {
    return fmt::format("{} is negative; expected a whole number >= 0", Quote(text));
  }
  if (!ParseInteger(text, false)) {
    return fmt::format("{} is not a whole number >= 0", Quote(text));
  }
  return "";
}

std::string NonEmptyCheck(std::string& text) { return text.empty() ? "the value is empty" : ""; }

std::string BaseTypeName(const CLI::Option* option) {
  const std::string name = option->get_type_name();
  return name.substr(0, name.find(':'));
}

std::string FormatBound(double value) { return fmt::format("{:g}", value); }

}  // namespace

void AddValueChecks(CLI::App* app) {
  for (CLI::Option* option : app->get_options()) {
    if (option->get_expected_max() == 0) continue;  // a flag
    const std::string type = BaseTypeName(option);
    // Checks go first, so a range check after them sees a number.
    if (type == "FLOAT") {
      option->check(CLI::Validator(FiniteCheck, ""), "finite number");
    } else if (type == "INT") {
      option->check(CLI::Validator(IntegerCheck, ""), "whole number");
    } else if (type == "UINT") {
      option->check(CLI::Validator(UnsignedCheck, ""), "whole number >= 0");
    } else if (type == "TEXT") {
      option->check(CLI::Validator(NonEmptyCheck, ""), "non-empty");
    }
  }
  for (CLI::App* sub : app->get_subcommands({})) AddValueChecks(sub);
}

CLI::Validator InRange(double lo, double hi, std::string_view unit) {
  const std::string suffix = unit.empty() ? "" : " " + std::string(unit);
  return CLI::Validator(
      [lo, hi, suffix](std::string& text) -> std::string {
        double value = 0.0;
        if (!ParseDouble(text, &value)) return fmt::format("{} is not a number", Quote(text));
        if (!(value >= lo && value <= hi)) {
          return fmt::format("{} is outside [{}, {}]{}", text, FormatBound(lo), FormatBound(hi),
                             suffix);
        }
        return "";
      },
      "");
}

CLI::Validator PositiveUpTo(double hi, std::string_view unit) {
  const std::string suffix = unit.empty() ? "" : " " + std::string(unit);
  return CLI::Validator(
      [hi, suffix](std::string& text) -> std::string {
        double value = 0.0;
        if (!ParseDouble(text, &value)) return fmt::format("{} is not a number", Quote(text));
        if (!(value > 0.0 && value <= hi)) {
          return fmt::format("{} is outside (0, {}]{}", text, FormatBound(hi), suffix);
        }
        return "";
      },
      "");
}

std::string NonFiniteNegativeToken(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& token = args[i];
    if (token == "--") break;
    double value = 0.0;
    if (token.size() < 2 || token[0] != '-' || !ParseDouble(token, &value) ||
        std::isfinite(value)) {
      continue;
    }
    const bool after_flag =
        i > 0 && args[i - 1].rfind("--", 0) == 0 && args[i - 1].find('=') == std::string::npos;
    return after_flag ? fmt::format("{}: {} is not a finite number", args[i - 1], Quote(token))
                      : fmt::format("{} is not a finite number", Quote(token));
  }
  return "";
}

}  // namespace pickplace::app
