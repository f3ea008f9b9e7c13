#include "pickplace/report/html_report.h"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <system_error>

#include "internal/assets.h"
#include "internal/html.h"
#include "internal/image_embedding.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"

namespace pickplace::report {
namespace {

using internal::Escape;
using internal::Section;
using internal::SectionInput;

constexpr const char* kDataElementId = "pickplace-report-data";
constexpr int kMaxJpegQuality = 100;
// Narrower photos than this are too small to see residuals on [px].
constexpr int kMinImageWidthPx = 64;

struct FormatInfo {
  const char* format;
  SectionKind kind;
};
constexpr FormatInfo kFormats[] = {
    {kCalibrationFormat, SectionKind::kCalibration},
    {kRegistrationFormat, SectionKind::kRegistration},
    {kTrajectoryFormat, SectionKind::kMotion},
    {kSortSummaryFormat, SectionKind::kSorting},
    {kTrackSummaryFormat, SectionKind::kTracking},
    {kTrackLogFormat, SectionKind::kTracking},
};

std::string KnownFormats() {
  std::string out;
  for (const FormatInfo& f : kFormats) out += (out.empty() ? "" : ", ") + std::string(f.format);
  return out;
}

std::string SectionHeading(SectionKind kind) {
  switch (kind) {
    case SectionKind::kCalibration:
      return "Intrinsic calibration";
    case SectionKind::kRegistration:
      return "Registration and localization";
    case SectionKind::kMotion:
      return "Motion";
    case SectionKind::kSorting:
      return "Sorting";
    case SectionKind::kTracking:
      return "Tracking";
  }
  return "";
}

// A script inside <script>: "</script" would end the element early (none of the embedded
// scripts has one today; a later version of one might).
std::string ScriptSafe(std::string_view script) {
  std::string out(script);
  for (size_t pos = 0; (pos = out.find("</", pos)) != std::string::npos; pos += 3) {
    std::string next = out.substr(pos + 2, 6);
    std::transform(next.begin(), next.end(), next.begin(), ::tolower);
    if (next == "script") out.replace(pos, 2, "<\\/");
  }
  return out;
}

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  return fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", fmt::gmtime(now));
}

std::filesystem::path Canonical(const std::filesystem::path& p) {
  std::error_code ec;
  const std::filesystem::path c = std::filesystem::weakly_canonical(p, ec);
  return ec ? p : c;
}

// The logs the track summaries name, so a log given as well is not shown twice.
std::set<std::filesystem::path> LogsNamedBySummaries(const std::vector<ReportDocument>& documents) {
  std::set<std::filesystem::path> logs;
  for (const ReportDocument& d : documents) {
    if (d.json.value("format", "") != kTrackSummaryFormat) continue;
    if (d.json.contains("log") && d.json["log"].is_string()) {
      logs.insert(Canonical(internal::ResolvePath(d.base_dir, d.json["log"].get<std::string>())));
    }
  }
  return logs;
}

std::string SectionHtml(const Section& s) {
  std::string out = fmt::format(
      "<section class=\"pp-section\" id=\"{}\" data-kind=\"{}\"><h2>{}</h2>"
      "<p class=\"pp-source\">from <code>{}</code></p>",
      Escape(s.id), SectionKindName(s.kind), Escape(s.title), Escape(s.source));
  out += internal::DefinitionList(s.provenance);
  out += s.body_html;
  if (!s.notes.empty()) {
    out += "<div class=\"pp-notes\"><h3>Notes</h3><ul>";
    for (const std::string& n : s.notes) out += "<li>" + Escape(n) + "</li>";
    out += "</ul></div>";
  }
  return out + "</section>\n";
}

}  // namespace

bool ReportOptions::IsValid(std::string* why) const {
  if (image_max_width_px < kMinImageWidthPx) {
    *why = fmt::format("image_max_width_px must be >= {}, got {}", kMinImageWidthPx,
                       image_max_width_px);
    return false;
  }
  if (jpeg_quality < 1 || jpeg_quality > kMaxJpegQuality) {
    *why = fmt::format("jpeg_quality must be in [1, {}], got {}", kMaxJpegQuality, jpeg_quality);
    return false;
  }
  if (max_photos < 0) {
    *why = fmt::format("max_photos must be >= 0, got {}", max_photos);
    return false;
  }
  return true;
}

std::string_view SectionKindName(SectionKind kind) {
  switch (kind) {
    case SectionKind::kCalibration:
      return "calibration";
    case SectionKind::kRegistration:
      return "registration";
    case SectionKind::kMotion:
      return "motion";
    case SectionKind::kSorting:
      return "sorting";
    case SectionKind::kTracking:
      return "tracking";
  }
  return "unknown";
}

SectionKind DocumentKind(const ReportDocument& document) {
  const internal::JsonField doc(document.json, document.source);
  if (!document.json.is_object()) doc.Fail("not a JSON object");
  if (!doc.Has("format")) {
    doc.Fail(fmt::format("no 'format' field: not a report input (one of {})", KnownFormats()));
  }
  const std::string format = doc["format"].AsString();
  const auto it = std::find_if(std::begin(kFormats), std::end(kFormats),
                               [&](const FormatInfo& f) { return format == f.format; });
  if (it == std::end(kFormats)) {
    doc["format"].Fail(fmt::format("unknown format '{}' (known: {})", format, KnownFormats()));
  }
  const int version = doc["version"].AsInt();
  if (version < 1 || version > kFormatVersion) {
    doc["version"].Fail(fmt::format("{} version {} is not one this pickplace reads (1 to {})",
                                    format, version, kFormatVersion));
  }
  return it->kind;
}

std::string ReportSummary::BriefReport() const {
  std::string out = fmt::format("{} section{}, {:.0f} KB", sections.size(),
                                sections.size() == 1 ? "" : "s", bytes / 1024.0);
  for (const std::string& s : sections) out += "\n  " + s;
  for (const std::string& n : notes) out += "\n  note: " + n;
  return out;
}

nlohmann::json internal::EmbedPhoto(const SectionInput& in, const PhotoRequest& request,
                                    Section* section) {
  if (!in.options->embed_images) return nullptr;
  if (*in.photos_left <= 0) {
    section->notes.push_back(fmt::format("{}: not embedded (the section holds {} photos at most)",
                                         request.what, in.options->max_photos));
    return nullptr;
  }
  std::string why;
  const std::optional<EmbeddedImage> image =
      EmbedImage(ResolvePath(in.document->base_dir, request.path), *in.options, &why);
  if (!image) {
    section->notes.push_back(fmt::format("{}: {}", request.what, why));
    return nullptr;
  }
  --*in.photos_left;
  return {{"url", image->data_url}, {"width_px", image->width_px}, {"height_px", image->height_px}};
}

std::string BuildHtmlReport(const std::vector<ReportDocument>& documents,
                            const ReportOptions& options, ReportSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("report options: " + why);
  if (documents.empty()) throw Error("report: no documents");

  // Sections in page order, each kind in the order given.
  std::vector<std::pair<SectionKind, const ReportDocument*>> order;
  for (const ReportDocument& d : documents) order.push_back({DocumentKind(d), &d});
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const std::set<std::filesystem::path> merged_logs = LogsNamedBySummaries(documents);

  std::vector<Section> sections;
  std::vector<std::string> page_notes;
  std::map<SectionKind, int> counts;
  for (const auto& [kind, document] : order) {
    if (document->json["format"] == kTrackLogFormat &&
        merged_logs.count(Canonical(document->source)) > 0) {
      page_notes.push_back(
          fmt::format("{}: shown with the tracking summary that names it", document->source));
      continue;
    }
    int photos_left = options.max_photos;
    SectionInput in{document, &options, fmt::format("{}-{}", SectionKindName(kind), ++counts[kind]),
                    &photos_left};
    Section s;
    switch (kind) {
      case SectionKind::kCalibration:
        s = internal::BuildCalibrationSection(in);
        break;
      case SectionKind::kRegistration:
        s = internal::BuildRegistrationSection(in);
        break;
      case SectionKind::kMotion:
        s = internal::BuildMotionSection(in);
        break;
      case SectionKind::kSorting:
        s = internal::BuildSortingSection(in);
        break;
      case SectionKind::kTracking:
        s = internal::BuildTrackingSection(in);
        break;
    }
    s.kind = kind;
    s.id = in.id;
    s.source = document->source;
    if (s.title.empty()) s.title = SectionHeading(kind);
    sections.push_back(std::move(s));
  }

  const std::string generated = UtcNow();
  nlohmann::json data = {{"format", kReportDataFormat},
                         {"version", kFormatVersion},
                         {"title", options.title},
                         {"pickplace_version", kVersion},
                         {"chart_library", internal::kChartJsVersion},
                         {"generated_utc", generated},
                         {"notes", page_notes},
                         {"sections", nlohmann::json::array()}};
  for (const Section& s : sections) {
    nlohmann::json provenance = nlohmann::json::object();
    for (const auto& [k, v] : s.provenance) provenance[k] = v;
    data["sections"].push_back({{"id", s.id},
                                {"kind", SectionKindName(s.kind)},
                                {"title", s.title},
                                {"source", s.source},
                                {"provenance", provenance},
                                {"notes", s.notes},
                                {"data", s.data}});
  }

  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
      "<meta name=\"generator\" content=\"pickplace {}\"><title>{}</title>\n<style>{}</style>"
      "</head>\n<body>\n<header class=\"pp-header\"><h1>{}</h1><p>Written {} by pickplace {} "
      "with {}. Hover a plot for its numbers (and open <em>Numbers</em> under it); drag a 3D "
      "view to turn it, scroll to zoom, double-click to reset.</p><nav><ol>",
      kVersion, Escape(options.title), internal::kReportCss, Escape(options.title), generated,
      kVersion, internal::kChartJsVersion);
  for (const Section& s : sections) {
    html += fmt::format("<li><a href=\"#{}\">{}</a> <span class=\"pp-muted\">{}</span></li>",
                        Escape(s.id), Escape(s.title), Escape(s.source));
  }
  html += "</ol></nav>";
  if (!page_notes.empty()) {
    html += "<ul class=\"pp-notes\">";
    for (const std::string& n : page_notes) html += "<li>" + Escape(n) + "</li>";
    html += "</ul>";
  }
  html +=
      "<div id=\"pp-errors\" class=\"pp-errors\" hidden><h3>Script errors</h3><ul></ul></div>"
      "<noscript><p class=\"pp-errors\">The figures need JavaScript; the tables are all "
      "here.</p></noscript></header>\n<main>\n";
  for (const Section& s : sections) html += SectionHtml(s);
  html += fmt::format(
      "</main>\n<footer class=\"pp-footer\">pickplace {} &middot; {} (MIT) embedded &middot; "
      "no network needed</footer>\n<script type=\"application/json\" id=\"{}\">{}</script>\n"
      "<script>{}</script>\n<script>{}</script>\n</body></html>\n",
      kVersion, internal::kChartJsVersion, kDataElementId, internal::ScriptSafeJson(data),
      ScriptSafe(internal::kChartJs), ScriptSafe(internal::kReportJs));

  if (summary != nullptr) {
    *summary = ReportSummary();
    for (const Section& s : sections) {
      summary->sections.push_back(fmt::format("{} ({})", SectionKindName(s.kind), s.source));
      for (const std::string& n : s.notes) summary->notes.push_back(s.source + ": " + n);
    }
    for (const std::string& n : page_notes) summary->notes.push_back(n);
    summary->bytes = html.size();
  }
  return html;
}

nlohmann::json ReadEmbeddedReportData(std::string_view html) {
  const std::string open =
      fmt::format("<script type=\"application/json\" id=\"{}\">", kDataElementId);
  const size_t begin = html.find(open);
  if (begin == std::string_view::npos) throw Error("report: the page has no embedded data");
  const size_t start = begin + open.size();
  const size_t end = html.find("</script>", start);
  if (end == std::string_view::npos) throw Error("report: the embedded data is not closed");
  try {
    return nlohmann::json::parse(html.substr(start, end - start));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("report: the embedded data is not valid JSON: {}", e.what()));
  }
}

}  // namespace pickplace::report
