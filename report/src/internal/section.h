// One section of the page: what BuildHtmlReport assembles, made by one builder per kind.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "pickplace/report/html_report.h"

namespace pickplace::report::internal {

struct Section {
  SectionKind kind = SectionKind::kCalibration;
  std::string id;  // the element id, "calibration-1"
  std::string title;
  std::string source;
  // Which camera, dataset, version ... produced it, shown under the title.
  std::vector<std::pair<std::string, std::string>> provenance;
  nlohmann::json data = nlohmann::json::object();  // embedded; report.js draws from it
  std::string body_html;                           // tables and figure placeholders
  std::vector<std::string> notes;                  // what is left out and why
};

// What the builders share: the document, the options, the section's id, and the photos the page
// may still hold (each builder takes from it).
struct SectionInput {
  const ReportDocument* document = nullptr;
  const ReportOptions* options = nullptr;
  std::string id;
  int* photos_left = nullptr;
};

Section BuildCalibrationSection(const SectionInput& in);
Section BuildRegistrationSection(const SectionInput& in);
Section BuildMotionSection(const SectionInput& in);
Section BuildSortingSection(const SectionInput& in);
// A track summary (with the log it names, when readable) or a log on its own.
Section BuildTrackingSection(const SectionInput& in);

// Shared by the builders: a photo for the page (nullopt and a note when it cannot be read or the
// page holds enough photos already).
struct PhotoRequest {
  std::string path;  // as written in the document
  std::string what;  // "backdrop", "frame 3", for the note
};
nlohmann::json EmbedPhoto(const SectionInput& in, const PhotoRequest& request, Section* section);

}  // namespace pickplace::report::internal
