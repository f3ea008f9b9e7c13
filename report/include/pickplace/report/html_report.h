// Accuracy reports: one self-contained HTML page (no network needed, any browser) from the JSON
// documents the commands write, with a section per document: calibration, registration and
// localization, motion, sorting, tracking. docs/REPORT.md documents the formats and the page.
//
//   std::vector<ReportDocument> documents = LoadReportInputs({"run/"}, &skipped);
//   ReportSummary summary;
//   const std::string html = BuildHtmlReport(documents, {}, &summary);
//   WriteFileAtomically("report.html", html);
//
// A command that has its report in memory (calibrate --html, sort --html) builds the document
// itself: ReportDocument{"report.json", std::filesystem::current_path(), report_json}.
//
// Every figure's numbers are in the page (a table under it, and hover), and the page embeds what
// it drew as JSON in <script type="application/json" id="pickplace-report-data"> (format
// kReportDataFormat), so a test or a script reads the same numbers back (ReadEmbeddedReportData).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace pickplace::report {

// The document formats (the `format` field), each at version kFormatVersion.
inline constexpr const char* kCalibrationFormat = "pickplace-calibration-report";
inline constexpr const char* kRegistrationFormat = "pickplace-registration-report";
inline constexpr const char* kTrajectoryFormat = "pickplace-trajectory";
inline constexpr const char* kSortSummaryFormat = "pickplace-sort-summary";
inline constexpr const char* kTrackSummaryFormat = "pickplace-track-summary";
inline constexpr const char* kTrackLogFormat = "pickplace-track-log";
// The page's embedded data.
inline constexpr const char* kReportDataFormat = "pickplace-report-data";
inline constexpr int kFormatVersion = 1;

struct ReportDocument {
  std::string source;              // what the page names it by: its file, or the command
  std::filesystem::path base_dir;  // relative paths inside it (images, a track log) start here
  nlohmann::json json;             // an object with "format" and "version"
};

struct ReportOptions {
  std::string title = "pickplace report";  // the page's heading
  // Photos (backdrops of the image plots, the sorting run's frames) are scaled down to this
  // width [px] and stored as JPEG of this quality (1-100): a 640 px photo is 30-60 KB.
  int image_max_width_px = 640;
  int jpeg_quality = 80;
  // Photos per section at most (a long sorting run has more frames than anyone looks at).
  int max_photos = 24;
  // Off: no photos at all, the smallest page.
  bool embed_images = true;

  bool IsValid(std::string* why) const;
};

// The sections, in page order.
enum class SectionKind { kCalibration, kRegistration, kMotion, kSorting, kTracking };
std::string_view SectionKindName(SectionKind kind);

// The section a document makes. Throws pickplace::Error naming the source and the field for a
// document that is not an object, has no or an unknown `format`, or a `version` this build does
// not read.
SectionKind DocumentKind(const ReportDocument& document);

struct ReportSummary {
  std::vector<std::string> sections;  // "calibration (report.json)", in page order
  // What the page leaves out and why: an image or log a document names but that cannot be read,
  // photos beyond max_photos, totals that disagree with the list they count. Also in the page.
  std::vector<std::string> notes;
  size_t bytes = 0;  // of the page

  std::string BriefReport() const;
};

// The page for `documents` (at least one). Throws pickplace::Error for invalid options or a bad
// document, naming its source, the field and the value; a file a document refers to that cannot
// be read is a note, not an error.
std::string BuildHtmlReport(const std::vector<ReportDocument>& documents,
                            const ReportOptions& options = {}, ReportSummary* summary = nullptr);

// The embedded data of a page BuildHtmlReport wrote; throws pickplace::Error when there is none
// or it is not valid JSON.
nlohmann::json ReadEmbeddedReportData(std::string_view html);

}  // namespace pickplace::report
