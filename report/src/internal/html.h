// Building the page's HTML: escaping, numbers, tables, and the placeholders report.js draws into.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pickplace::report::internal {

// Text for HTML content and attribute values.
std::string Escape(std::string_view text);

// A number with `decimals` decimals; an en dash for NaN or infinity (a value not known).
std::string Num(double value, int decimals);
// A JSON number with `decimals` decimals, an en dash for null.
std::string Num(const nlohmann::json& value, int decimals);

// JSON text safe inside <script type="application/json">: every '<' as \u003c, so no "</script>"
// or "<!--" can appear (both mean the same JSON).
std::string ScriptSafeJson(const nlohmann::json& value);

// A table with a header row. Cells are HTML (escape text with Escape()).
class Table {
 public:
  explicit Table(std::vector<std::string> header, std::string css_class = "")
      : header_(std::move(header)), css_class_(std::move(css_class)) {}
  void Row(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }
  size_t size() const { return rows_.size(); }
  std::string Html() const;

 private:
  std::vector<std::string> header_;
  std::string css_class_;
  std::vector<std::vector<std::string>> rows_;
};

// Key-value rows ("camera", "camera.yaml (scaramuzza)"); values are text.
std::string DefinitionList(const std::vector<std::pair<std::string, std::string>>& items);

// A figure report.js draws: `plot` names the drawing function, `key` the member of the section's
// embedded data it draws; the caption says what it shows and `numbers_html` holds its numbers
// (a table, folded under the figure). `wide` figures take the full width.
std::string Figure(std::string_view plot, std::string_view key, std::string_view caption,
                   std::string_view numbers_html, bool wide = false);

}  // namespace pickplace::report::internal
