#include "pickplace/report/report_inputs.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"

namespace pickplace::report {
namespace {

constexpr int kTrajectoryJoints = 3;

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    pos = end + 1;
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

std::vector<std::string_view> SplitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  size_t pos = 0;
  while (true) {
    const size_t comma = line.find(',', pos);
    cells.push_back(
        line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return cells;
}

// A finite number, or NaN for an empty cell when allowed; throws naming the line and column.
double Cell(std::string_view cell, const std::string& source, size_t line, std::string_view column,
            bool allow_empty) {
  if (cell.empty() && allow_empty) return std::nan("");
  const std::string text(cell);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw Error(fmt::format("{}: line {}, column '{}': '{}' is not a finite number", source, line,
                            column, text));
  }
  return v;
}

std::string_view FirstLine(std::string_view text) {
  const size_t end = text.find_first_of("\r\n");
  return text.substr(0, end);
}

}  // namespace

nlohmann::json ParseTrajectoryCsv(std::string_view text, const std::string& source) {
  const std::vector<std::string_view> lines = SplitLines(text);
  const std::string measured_header = fmt::format("{},{}", kTrajectoryCsvHeader, kMeasuredColumns);
  if (lines.empty() || (lines[0] != kTrajectoryCsvHeader && lines[0] != measured_header)) {
    throw Error(
        fmt::format("{}: line 1: the header must be '{}' (optionally followed by ',{}'), "
                    "got '{}'",
                    source, kTrajectoryCsvHeader, kMeasuredColumns,
                    lines.empty() ? "" : std::string(lines[0])));
  }
  const bool measured = lines[0] == measured_header;
  const std::vector<std::string_view> columns = SplitCells(lines[0]);
  if (lines.size() < 2) throw Error(fmt::format("{}: no samples after the header", source));
  nlohmann::json t = nlohmann::json::array();
  nlohmann::json series[4];  // q, qd, qdd, measured q
  for (auto& s : series) {
    s = nlohmann::json::array();
    for (int j = 0; j < kTrajectoryJoints; ++j) s.push_back(nlohmann::json::array());
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string_view> cells = SplitCells(lines[i]);
    if (cells.size() != columns.size()) {
      throw Error(fmt::format("{}: line {}: {} values, the header has {}", source, i + 1,
                              cells.size(), columns.size()));
    }
    t.push_back(Cell(cells[0], source, i + 1, columns[0], false));
    for (size_t c = 1; c < cells.size(); ++c) {
      const size_t group = (c - 1) / kTrajectoryJoints, joint = (c - 1) % kTrajectoryJoints;
      // Measured angles may be missing for a sample (a lost packet): an empty cell.
      const double v = Cell(cells[c], source, i + 1, columns[c], group == 3);
      series[group][joint].push_back(std::isfinite(v) ? nlohmann::json(v) : nullptr);
    }
  }
  nlohmann::json doc = {{"format", kTrajectoryFormat}, {"version", kFormatVersion},
                        {"source_file", source},       {"t_s", t},
                        {"q_deg", series[0]},          {"qd_deg_s", series[1]},
                        {"qdd_deg_s2", series[2]}};
  if (measured) doc["measured_q_deg"] = series[3];
  return doc;
}

nlohmann::json ParseTrackLogCsv(std::string_view text, const std::string& source) {
  const std::vector<std::string_view> lines = SplitLines(text);
  if (lines.empty() || lines[0] != kTrackLogCsvHeader) {
    throw Error(fmt::format("{}: line 1: the header must be '{}', got '{}'", source,
                            kTrackLogCsvHeader, lines.empty() ? "" : std::string(lines[0])));
  }
  const std::vector<std::string_view> columns = SplitCells(lines[0]);
  std::vector<nlohmann::json> values(columns.size(), nlohmann::json::array());
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string_view> cells = SplitCells(lines[i]);
    if (cells.size() != columns.size()) {
      throw Error(fmt::format("{}: line {}: {} values, the header has {}", source, i + 1,
                              cells.size(), columns.size()));
    }
    for (size_t c = 0; c < cells.size(); ++c) {
      // Only the time and the detection flag are always known.
      const double v = Cell(cells[c], source, i + 1, columns[c], c > 1);
      values[c].push_back(std::isfinite(v) ? nlohmann::json(v) : nullptr);
    }
  }
  nlohmann::json doc = {{"format", kTrackLogFormat},
                        {"version", kFormatVersion},
                        {"source_file", source},
                        {"t_s", values[0]},
                        {"detected", values[1]}};
  // Columns 2..13: four points, x y z each.
  const char* points[] = {"detected_mm", "filtered_mm", "predicted_mm", "ee_mm"};
  for (int p = 0; p < 4; ++p) {
    doc[points[p]] = {values[2 + 3 * p], values[3 + 3 * p], values[4 + 3 * p]};
  }
  doc["error_mm"] = values[14];
  doc["compute_ms"] = values[15];
  return doc;
}

ReportDocument LoadReportInput(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(fmt::format("{}: no such file", path.string()));
  const std::string text = ReadFileToString(path);
  ReportDocument doc;
  doc.source = path.string();
  doc.base_dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  const std::string_view first = FirstLine(text);
  const size_t start = text.find_first_not_of(" \t\r\n");
  if (first.rfind(kTrajectoryCsvHeader, 0) == 0) {
    doc.json = ParseTrajectoryCsv(text, doc.source);
  } else if (first == kTrackLogCsvHeader) {
    doc.json = ParseTrackLogCsv(text, doc.source);
  } else if (start != std::string::npos && text[start] == '{') {
    try {
      doc.json = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("{}: not valid JSON: {}", doc.source, e.what()));
    }
  } else {
    throw Error(fmt::format(
        "{}: not a report input (a JSON document with a 'format', a trajectory CSV starting "
        "'{}' or a track log CSV)",
        doc.source, kTrajectoryCsvHeader));
  }
  DocumentKind(doc);  // throws for an unknown format or version
  return doc;
}

std::vector<ReportDocument> LoadReportInputs(const std::vector<std::filesystem::path>& paths,
                                             std::vector<std::string>* skipped) {
  std::vector<ReportDocument> docs;
  for (const std::filesystem::path& p : paths) {
    std::error_code ec;
    if (std::filesystem::is_directory(p, ec)) {
      std::vector<std::filesystem::path> files;
      for (const auto& entry : std::filesystem::directory_iterator(p, ec)) {
        const std::string ext = entry.path().extension().string();
        if (entry.is_regular_file() && (ext == ".json" || ext == ".csv"))
          files.push_back(entry.path());
      }
      if (ec) throw Error(fmt::format("{}: cannot list the folder: {}", p.string(), ec.message()));
      std::sort(files.begin(), files.end());
      for (const std::filesystem::path& f : files) {
        try {
          docs.push_back(LoadReportInput(f));
        } catch (const Error& e) {
          if (skipped != nullptr) skipped->push_back(e.what());
        }
      }
    } else if (std::filesystem::exists(p, ec)) {
      docs.push_back(LoadReportInput(p));
    } else {
      throw Error(fmt::format("{}: no such file or folder", p.string()));
    }
  }
  if (docs.empty()) {
    std::string list;
    for (const auto& p : paths) list += (list.empty() ? "" : ", ") + p.string();
    throw Error(
        fmt::format("{}: no report input found (JSON reports with a 'format', trajectory "
                    "or track log CSV files)",
                    list));
  }
  return docs;
}

}  // namespace pickplace::report
