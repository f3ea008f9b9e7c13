// The tracking section, from `pickplace track --summary` and the per-frame log it names
// (docs/REPORT.md): the tracking error over time with the reach threshold, the compute time per
// frame, and the ball's and the end effector's paths seen from above.
#include <fmt/format.h>

#include <cmath>

#include "internal/html.h"
#include "internal/image_embedding.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "internal/statistics.h"
#include "pickplace/core/error.h"
#include "pickplace/report/report_inputs.h"

namespace pickplace::report::internal {
namespace {

// The summary's figures and the log's may differ by rounding in the log's text [mm] plus this
// fraction; more is reported as a disagreement.
constexpr double kAgreementMm = 1e-3;
constexpr double kAgreementFraction = 0.01;
// A log row counts as from the reach on within this of reached_s (the log's rounding) [s].
constexpr double kReachedSlackS = 1e-3;

constexpr const char* kPointSeries[] = {"detected_mm", "filtered_mm", "predicted_mm", "ee_mm"};

// The log's columns, checked: every series as long as t_s.
nlohmann::json LogData(const JsonField& log) {
  const std::vector<double> t = log["t_s"].AsDoubles();
  const int n = static_cast<int>(t.size());
  nlohmann::json out = {{"t_s", t}};
  const std::vector<double> detected = log["detected"].AsDoubles(n);
  out["detected"] = detected;
  for (const char* key : kPointSeries) {
    if (!log.Has(key)) continue;
    const JsonField f = log[key];
    if (f.ArraySize() != 3) f.Fail("must hold the x, y and z series");
    nlohmann::json xyz = nlohmann::json::array();
    for (size_t k = 0; k < 3; ++k) {
      nlohmann::json series = nlohmann::json::array();
      for (double v : f.At(k).AsDoubles(n, true))
        series.push_back(std::isfinite(v) ? nlohmann::json(v) : nullptr);
      xyz.push_back(series);
    }
    out[key] = xyz;
  }
  for (const char* key : {"error_mm", "compute_ms"}) {
    nlohmann::json series = nlohmann::json::array();
    for (double v : log[key].AsDoubles(n, true))
      series.push_back(std::isfinite(v) ? nlohmann::json(v) : nullptr);
    out[key] = series;
  }
  return out;
}

std::vector<double> Values(const nlohmann::json& series) {
  std::vector<double> v;
  for (const nlohmann::json& x : series)
    v.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return v;
}

bool Agrees(double a, double b) {
  return std::abs(a - b) <= kAgreementMm + kAgreementFraction * std::max(std::abs(a), std::abs(b));
}

}  // namespace

Section BuildTrackingSection(const SectionInput& in) {
  Section s;
  const JsonField doc(in.document->json, in.document->source);
  const bool is_log = doc["format"].AsString() == kTrackLogFormat;
  s.title = is_log ? "Tracking (log)" : "Tracking run";
  s.provenance = {
      {"backend", doc.StringOr("backend", "")},
      {"camera", doc.StringOr("camera", "")},
      {"work cell", doc.StringOr("cell", "")},
      {"log", is_log ? "" : doc.StringOr("log", "")},
      {"written by",
       doc.Has("pickplace_version") ? "pickplace " + doc["pickplace_version"].AsString() : ""}};

  // The log: this document, or the file the summary names.
  nlohmann::json log_json;
  std::string log_source;
  if (is_log) {
    log_json = in.document->json;
    log_source = in.document->source;
  } else if (doc.Has("log")) {
    const std::filesystem::path path = ResolvePath(in.document->base_dir, doc["log"].AsString());
    try {
      log_json = LoadReportInput(path).json;
      log_source = path.string();
      if (log_json.value("format", "") != kTrackLogFormat)
        throw Error(fmt::format("{}: not a track log", path.string()));
    } catch (const Error& e) {
      s.notes.push_back(fmt::format("the log is left out: {}", e.what()));
      log_json = nullptr;
    }
  }

  nlohmann::json summary = nlohmann::json::object();
  if (!is_log) {
    summary["time_to_reach_s"] =
        doc.Has("time_to_reach_s") ? nlohmann::json(doc["time_to_reach_s"].AsDouble()) : nullptr;
    summary["rms_error_mm"] = doc["rms_error_mm"].AsDouble();
    summary["max_error_mm"] = doc["max_error_mm"].AsDouble();
    summary["reach_threshold_mm"] = doc.Has("reach_threshold_mm")
                                        ? nlohmann::json(doc["reach_threshold_mm"].AsDouble())
                                        : nullptr;
    if (doc.Has("frames")) summary["frames"] = doc["frames"].AsInt();
    if (doc.Has("duration_s")) summary["duration_s"] = doc["duration_s"].AsDouble();
  }
  s.data["summary"] = summary;

  std::string& h = s.body_html;
  Table st({"", "time to reach [s]", "RMS error [mm]", "max error [mm]", "frames",
            "frames with a detection", "median compute [ms]", "max compute [ms]"});
  if (!is_log) {
    st.Row({"summary", Num(summary["time_to_reach_s"], 3), Num(summary["rms_error_mm"], 2),
            Num(summary["max_error_mm"], 2),
            summary.contains("frames") ? std::to_string(summary["frames"].get<int>()) : "\u2013",
            "\u2013", "\u2013", "\u2013"});
  }
  if (!log_json.is_null()) {
    const nlohmann::json log = LogData(JsonField(log_json, log_source));
    // The summary's RMS and max are over the frames from the reach on when it names the reach's
    // frame (reached_s), else over every frame.
    std::vector<double> errors = Values(log["error_mm"]);
    if (!is_log && doc.Has("reached_s")) {
      const double reached_s = doc["reached_s"].AsDouble();
      const std::vector<double> t = Values(log["t_s"]);
      for (size_t k = 0; k < errors.size() && k < t.size(); ++k) {
        if (t[k] < reached_s - kReachedSlackS) errors[k] = std::nan("");
      }
    }
    const Stats e = Describe(errors);
    const Stats c = Describe(Values(log["compute_ms"]));
    int detected = 0;
    for (const nlohmann::json& d : log["detected"]) detected += d.get<double>() != 0.0;
    const nlohmann::json log_stats = {{"frames", log["t_s"].size()},
                                      {"detected_frames", detected},
                                      {"error", StatsJson(e)},
                                      {"compute_ms", StatsJson(c)}};
    s.data["log"] = log;
    s.data["log_stats"] = log_stats;
    st.Row({"log", "\u2013", Num(e.count ? e.rms : std::nan(""), 2),
            Num(e.count ? e.max : std::nan(""), 2), std::to_string(log["t_s"].size()),
            std::to_string(detected), Num(c.count ? c.median : std::nan(""), 2),
            Num(c.count ? c.max : std::nan(""), 2)});
    if (!is_log && e.count > 0) {
      if (!Agrees(e.rms, summary["rms_error_mm"].get<double>()))
        s.notes.push_back(
            fmt::format("the summary's RMS error ({:.3f} mm) is not the log's ({:.3f} mm)",
                        summary["rms_error_mm"].get<double>(), e.rms));
      if (!Agrees(e.max, summary["max_error_mm"].get<double>()))
        s.notes.push_back(
            fmt::format("the summary's max error ({:.3f} mm) is not the log's ({:.3f} mm)",
                        summary["max_error_mm"].get<double>(), e.max));
    }
  } else if (!is_log) {
    s.notes.push_back("no per-frame log: the figures are left out");
  }
  h += st.Html();
  if (s.data.contains("log")) {
    h += "<div class=\"pp-figures\">";
    h += Figure("trackError", "log",
                "Tracking error over time [mm] with the reach threshold; frames without a "
                "detection are marked along the bottom.",
                "", true);
    h += Figure("trackCompute", "log", "Compute time per frame [ms].", "");
    h += Figure("trackPaths", "log",
                "Seen from above (base x, y [mm]): the detected, filtered and predicted ball and "
                "the end effector.",
                "");
    h += "</div>";
  }
  return s;
}

}  // namespace pickplace::report::internal
