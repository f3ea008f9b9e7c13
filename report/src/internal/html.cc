#include "internal/html.h"

#include <fmt/format.h>

#include <cmath>

namespace pickplace::report::internal {
namespace {

constexpr const char* kMissing = "\u2013";  // en dash

}  // namespace

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Num(double value, int decimals) {
  if (!std::isfinite(value)) return kMissing;
  return fmt::format("{:.{}f}", value, decimals);
}

std::string Num(const nlohmann::json& value, int decimals) {
  if (!value.is_number()) return kMissing;
  return Num(value.get<double>(), decimals);
}

std::string ScriptSafeJson(const nlohmann::json& value) {
  // Invalid UTF-8 in a string (a file name) is replaced rather than failing the page.
  const std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

std::string Table::Html() const {
  std::string out =
      css_class_.empty() ? "<table>" : fmt::format("<table class=\"{}\">", css_class_);
  out += "<thead><tr>";
  for (const std::string& h : header_) out += "<th>" + h + "</th>";
  out += "</tr></thead><tbody>";
  for (const auto& row : rows_) {
    out += "<tr>";
    for (const std::string& cell : row) out += "<td>" + cell + "</td>";
    out += "</tr>";
  }
  out += "</tbody></table>";
  return out;
}

std::string DefinitionList(const std::vector<std::pair<std::string, std::string>>& items) {
  std::string out = "<dl class=\"pp-provenance\">";
  for (const auto& [key, value] : items) {
    if (value.empty()) continue;
    out += fmt::format("<dt>{}</dt><dd>{}</dd>", Escape(key), Escape(value));
  }
  return out + "</dl>";
}

std::string Figure(std::string_view plot, std::string_view key, std::string_view caption,
                   std::string_view numbers_html, bool wide) {
  std::string out = fmt::format(
      "<figure class=\"pp-figure{}\"><div class=\"pp-plot\" data-plot=\"{}\" data-key=\"{}\">"
      "</div><figcaption>{}</figcaption>",
      wide ? " pp-wide" : "", Escape(plot), Escape(key), caption);
  if (!numbers_html.empty()) {
    out += fmt::format("<details><summary>Numbers</summary>{}</details>", numbers_html);
  }
  return out + "</figure>";
}

}  // namespace pickplace::report::internal
