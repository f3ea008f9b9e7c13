// Reading what `pickplace report` is given: JSON documents in the formats of html_report.h, the
// CSV files of `pickplace plan --out` (a trajectory, optionally with the measured joint angles of
// an executed one) and of `pickplace track --log`, and run folders holding them.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/report/html_report.h"

namespace pickplace::report {

// The trajectory CSV's columns: t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3 [s, deg, deg/s, deg/s^2],
// then optionally qm1,qm2,qm3: the joint angles measured while executing it [deg].
inline constexpr std::string_view kTrajectoryCsvHeader = "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3";
inline constexpr std::string_view kMeasuredColumns = "qm1,qm2,qm3";
// The track log's columns (docs/REPORT.md): the time, the detection, the filtered and predicted
// ball, the end effector [mm, base frame], the tracking error [mm] and the compute time [ms].
inline constexpr std::string_view kTrackLogCsvHeader =
    "t_s,detected,detected_x_mm,detected_y_mm,detected_z_mm,filtered_x_mm,filtered_y_mm,"
    "filtered_z_mm,predicted_x_mm,predicted_y_mm,predicted_z_mm,ee_x_mm,ee_y_mm,ee_z_mm,error_mm,"
    "compute_ms";

// A trajectory CSV as a kTrajectoryFormat document (without joint limits: the caller adds
// `joints` from the robot model). Throws pickplace::Error naming `source`, the line and the value
// for a wrong header, a short row or a value that is not a finite number.
nlohmann::json ParseTrajectoryCsv(std::string_view text, const std::string& source);
// A track log CSV as a kTrackLogFormat document (empty cells are null: no detection, no
// prediction yet). Throws like ParseTrajectoryCsv.
nlohmann::json ParseTrackLogCsv(std::string_view text, const std::string& source);

// One file: JSON (any format DocumentKind accepts, or a track log) or a CSV recognised by its
// header. Throws pickplace::Error naming the file when it cannot be read or is neither.
ReportDocument LoadReportInput(const std::filesystem::path& path);

// Files and folders: a file must be a report input (else it throws, as above); a folder
// contributes every *.json and *.csv directly in it that is one, in name order, and lists the
// others in *skipped ("path: why"). Throws pickplace::Error when a path does not exist or nothing
// usable was found.
std::vector<ReportDocument> LoadReportInputs(const std::vector<std::filesystem::path>& paths,
                                             std::vector<std::string>* skipped);

}  // namespace pickplace::report
