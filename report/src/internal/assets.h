// The page's scripts and styles, embedded at build time (cmake/EmbedReportAssets.cmake).
#pragma once

#include <string_view>

namespace pickplace::report::internal {

extern const std::string_view kChartJs;         // Chart.js's browser build (UMD)
extern const std::string_view kChartJsVersion;  // "Chart.js v3.9.1", from its banner
extern const std::string_view kReportJs;        // report/assets/report.js
extern const std::string_view kReportCss;       // report/assets/report.css

}  // namespace pickplace::report::internal
