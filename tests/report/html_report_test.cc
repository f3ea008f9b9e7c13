// The report library on documents whose numbers the test knows: the hand-written sort and track
// fixtures (the formats docs/REPORT.md gives the sort and track commands), calibration documents
// drawn at random, trajectory CSVs; and the errors bad documents must raise.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/report/html_report.h"
#include "pickplace/report/report_inputs.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::report {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = PICKPLACE_REPORT_FIXTURES;

const nlohmann::json& SectionData(const nlohmann::json& page, std::string_view kind) {
  for (const nlohmann::json& s : page["sections"]) {
    if (s["kind"] == kind) return s["data"];
  }
  throw Error("no section " + std::string(kind));
}

const nlohmann::json& SectionOf(const nlohmann::json& page, std::string_view kind) {
  for (const nlohmann::json& s : page["sections"]) {
    if (s["kind"] == kind) return s;
  }
  throw Error("no section " + std::string(kind));
}

// The message of the Error `f` throws (empty when it throws none).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(HtmlReportTest, SortSummaryCountsOutcomesTimesAndErrors) {
  const ReportDocument doc = LoadReportInput(kFixtures / "sort_summary.json");
  ReportSummary summary;
  const std::string html = BuildHtmlReport({doc}, {}, &summary);
  const nlohmann::json page = ReadEmbeddedReportData(html);
  EXPECT_EQ(page["format"], kReportDataFormat);
  const nlohmann::json& d = SectionData(page, "sorting");
  EXPECT_EQ(d["counted"]["balls"], 6);
  EXPECT_EQ(d["counted"]["sorted"], 4);
  EXPECT_EQ(d["counted"]["skipped"], 1);
  EXPECT_EQ(d["counted"]["failed"], 1);
  EXPECT_EQ(d["counted"]["retries"], 3);
  EXPECT_DOUBLE_EQ(d["duration_s"], 9.8);
  // Ball 2: detected (170.0, 30.5, 10), true (169.2, 30.0, 10).
  EXPECT_NEAR(d["balls"][2]["error_mm"].get<double>(), std::hypot(0.8, 0.5), 1e-12);
  EXPECT_TRUE(d["balls"][5]["error_mm"].is_null());  // no truth for the failed ball
  EXPECT_EQ(d["error_stats"]["count"], 5);
  EXPECT_EQ(d["balls"][4]["reason"], "out of reach: 244 mm from the base, the arm reaches 200 mm");
  // The frames are not beside the fixture: notes, not an error, and no photos.
  EXPECT_TRUE(d["photos"].empty());
  ASSERT_EQ(summary.notes.size(), 2u);
  EXPECT_NE(summary.notes[0].find("frames/frame_000.png"), std::string::npos) << summary.notes[0];
  EXPECT_EQ(SectionOf(page, "sorting")["provenance"]["backend"], "twin");
  EXPECT_NE(html.find("the gripper closed on nothing twice"), std::string::npos);
}

TEST(HtmlReportTest, SortTotalsThatDisagreeWithTheListAreNoted) {
  ReportDocument doc = LoadReportInput(kFixtures / "sort_summary.json");
  doc.json["totals"]["sorted"] = 5;
  ReportSummary summary;
  BuildHtmlReport({doc}, {}, &summary);
  EXPECT_TRUE(std::any_of(summary.notes.begin(), summary.notes.end(), [](const std::string& n) {
    return n.find("totals.sorted is 5 but the list of balls has 4") != std::string::npos;
  }));
}

TEST(HtmlReportTest, TrackSummaryReadsTheLogItNamesOnce) {
  // The folder holds the summary and its log: one tracking section, the log merged into it.
  std::vector<std::string> skipped;
  const std::vector<ReportDocument> docs = LoadReportInputs({kFixtures}, &skipped);
  ASSERT_EQ(docs.size(), 3u);  // sort summary, track log, track summary
  ReportSummary summary;
  const nlohmann::json page = ReadEmbeddedReportData(BuildHtmlReport(docs, {}, &summary));
  ASSERT_EQ(page["sections"].size(), 2u);
  const nlohmann::json& d = SectionData(page, "tracking");
  EXPECT_EQ(d["log_stats"]["frames"], 60);
  EXPECT_EQ(d["log_stats"]["detected_frames"], 57);
  // The summary's figures are the log's, to its rounding: no disagreement noted.
  EXPECT_NEAR(d["log_stats"]["error"]["rms"].get<double>(), d["summary"]["rms_error_mm"], 1e-4);
  EXPECT_NEAR(d["log_stats"]["error"]["max"].get<double>(), d["summary"]["max_error_mm"], 1e-4);
  for (const std::string& n : summary.notes)
    EXPECT_EQ(n.find("is not the log's"), std::string::npos) << n;
  EXPECT_TRUE(d["log"]["detected_mm"][0][17].is_null());  // a frame without a detection
}

TEST(HtmlReportTest, TrackSummaryDisagreeingWithItsLogIsNoted) {
  ReportDocument doc = LoadReportInput(kFixtures / "track_summary.json");
  doc.json["rms_error_mm"] = 2.0;
  ReportSummary summary;
  BuildHtmlReport({doc}, {}, &summary);
  EXPECT_TRUE(std::any_of(summary.notes.begin(), summary.notes.end(), [](const std::string& n) {
    return n.find("RMS error (2.000 mm) is not the log's") != std::string::npos;
  }));
}

// A calibration report of `images` images with random residuals; images with index % 5 == 4
// are rejected.
nlohmann::json RandomCalibration(std::mt19937_64& rng, int images) {
  std::normal_distribution<double> noise(0.0, 0.2);
  std::uniform_real_distribution<double> px(0.0, 799.0), py(0.0, 599.0);
  nlohmann::json doc = {
      {"format", kCalibrationFormat},
      {"version", 1},
      {"model", "kb4"},
      {"dataset", "nowhere"},
      {"image_size", {800, 600}},
      {"board_geometry", {{"squares_rows", 7}, {"squares_cols", 10}, {"square_mm", 25.0}}},
      {"options", {{"max_image_mean_error_px", 1.0}, {"reject_outliers", true}}},
      {"termination", "converged"},
      {"rms_px", 0.2},
      {"mean_error_px", 0.17},
      {"images_used", 0},
      {"images_rejected", 0},
      {"corners_used", 0},
      {"corners_rejected", 0},
      {"dropped_corners", nlohmann::json::array()},
      {"images", nlohmann::json::array()}};
  for (int i = 0; i < images; ++i) {
    const bool used = i % 5 != 4;
    nlohmann::json im = {{"file", "img" + std::to_string(i) + ".png"},
                         {"used", used},
                         {"corners", 20},
                         {"reason", used ? "" : "mean error 1.3 px > 1.0 px"}};
    if (used) {
      nlohmann::json rows = nlohmann::json::array();
      for (int c = 0; c < 20; ++c)
        rows.push_back({c, px(rng), py(rng), noise(rng), noise(rng), c % 7 == 6 ? 0 : 1});
      im["residuals"] = rows;
      im["camera_T_board"] = {{1, 0, 0, -100}, {0, 1, 0, -60}, {0, 0, 1, 250 + i}, {0, 0, 0, 1}};
      im["mean_error_px"] = 0.2;
    }
    doc["images"].push_back(im);
  }
  return doc;
}

TEST(HtmlReportTest, CalibrationFiguresHoldEveryUsedCornerOnce) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    const int images = 3 + trial;
    const nlohmann::json doc = RandomCalibration(rng, images);
    const nlohmann::json page =
        ReadEmbeddedReportData(BuildHtmlReport({{"random.json", ".", doc}}));
    const nlohmann::json& d = SectionData(page, "calibration");
    // Every corner of the used images, in order; the used ones in the histogram and the bins.
    int corners = 0, used = 0;
    std::vector<double> norms;
    for (const nlohmann::json& im : doc["images"]) {
      if (!im["used"]) continue;
      for (const nlohmann::json& r : im["residuals"]) {
        ++corners;
        if (r[5] == 1) {
          ++used;
          norms.push_back(std::hypot(r[3].get<double>(), r[4].get<double>()));
        }
      }
    }
    ASSERT_EQ(d["residuals"]["dx"].size(), static_cast<size_t>(corners));
    int in_histogram = 0, in_bins = 0;
    for (const nlohmann::json& c : d["histogram"]["counts"]) in_histogram += c.get<int>();
    for (const nlohmann::json& b : d["radius"]["bins"]) in_bins += b["count"].get<int>();
    EXPECT_EQ(in_histogram, used);
    EXPECT_EQ(in_bins, used);
    // Every value lies in its bin (the last bin is open).
    const nlohmann::json& edges = d["histogram"]["edges"];
    const size_t bins = d["histogram"]["counts"].size();
    ASSERT_EQ(edges.size(), bins + 1);
    std::vector<int> recount(bins, 0);
    for (double n : norms) {
      size_t b = 0;
      while (b + 1 < bins && n >= edges[b + 1].get<double>()) ++b;
      ++recount[b];
    }
    for (size_t b = 0; b < bins; ++b) EXPECT_EQ(recount[b], d["histogram"]["counts"][b]);
    std::sort(norms.begin(), norms.end());
    EXPECT_NEAR(d["residual_stats"]["max"].get<double>(), norms.back(), 1e-12);
    const size_t rank = static_cast<size_t>(std::ceil(0.95 * norms.size()));
    EXPECT_NEAR(d["residual_stats"]["p95"].get<double>(), norms[rank - 1], 1e-12);
    EXPECT_EQ(d["poses"].size(), static_cast<size_t>(images - images / 5));
    EXPECT_EQ(d["rejected_images"].size(), static_cast<size_t>(images / 5));
    EXPECT_EQ(d["summary"]["threshold_px"], 1.0);
  }
}

TEST(HtmlReportTest, TrajectoryCsvWithMeasuredAnglesGivesTheTrackingError) {
  std::string csv = std::string(kTrajectoryCsvHeader) + "," + std::string(kMeasuredColumns) + "\n";
  for (int i = 0; i < 11; ++i) {
    const double t = 0.1 * i, q = 10.0 * t;
    // Measured: 0.5 deg behind on J1, exact on J2, a lost sample on J3 at i = 5.
    csv += fmt::format("{},{},{},{},1,1,1,0,0,0,{},{},{}\n", t, q, -q, 2 * q, q - 0.5, -q,
                       i == 5 ? "" : std::to_string(2 * q));
  }
  nlohmann::json doc = ParseTrajectoryCsv(csv, "executed.csv");
  doc["joints"] = nlohmann::json::array();
  for (int j = 0; j < 3; ++j)
    doc["joints"].push_back({{"name", "J" + std::to_string(j + 1)},
                             {"min_deg", -90},
                             {"max_deg", 90},
                             {"max_velocity_deg_s", 90},
                             {"max_acceleration_deg_s2", 360}});
  const nlohmann::json page = ReadEmbeddedReportData(BuildHtmlReport({{"executed.csv", ".", doc}}));
  const nlohmann::json& d = SectionData(page, "motion");
  EXPECT_NEAR(d["error_stats"][0]["rms_deg"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(d["error_stats"][0]["mean_deg"].get<double>(), -0.5, 1e-12);
  EXPECT_NEAR(d["error_stats"][1]["max_abs_deg"].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(d["error_stats"][2]["count"], 10);
  EXPECT_TRUE(d["error_deg"][2][5].is_null());
  EXPECT_EQ(d["within_limits"], true);
  EXPECT_NEAR(d["stats"][2]["max_deg"].get<double>(), 20.0, 1e-12);
  EXPECT_NEAR(d["stats"][0]["velocity_fraction"].get<double>(), 1.0 / 90.0, 1e-12);
}

TEST(HtmlReportTest, TrajectoryBeyondALimitIsFlagged) {
  std::string csv = std::string(kTrajectoryCsvHeader) + "\n";
  csv += "0,0,0,0,0,0,0,0,0,0\n0.1,95,0,0,100,0,0,400,0,0\n";
  nlohmann::json doc = ParseTrajectoryCsv(csv, "fast.csv");
  doc["joints"] = nlohmann::json::array();
  for (int j = 0; j < 3; ++j)
    doc["joints"].push_back({{"min_deg", -90},
                             {"max_deg", 90},
                             {"max_velocity_deg_s", 90},
                             {"max_acceleration_deg_s2", 360}});
  const nlohmann::json page = ReadEmbeddedReportData(BuildHtmlReport({{"fast.csv", ".", doc}}));
  const nlohmann::json& d = SectionData(page, "motion");
  EXPECT_EQ(d["within_limits"], false);
  EXPECT_EQ(d["stats"][0]["within_limits"], false);
  EXPECT_EQ(d["stats"][1]["within_limits"], true);
}

TEST(HtmlReportTest, CsvErrorsNameTheLineAndColumn) {
  const std::string header(kTrajectoryCsvHeader);
  EXPECT_NE(ErrorOf([&] { ParseTrajectoryCsv("t,q1\n0,1\n", "a.csv"); }).find("a.csv: line 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTrajectoryCsv(header + "\n0,1,2,3,4,5,6,7,8\n", "b.csv");
            }).find("b.csv: line 2: 9 values, the header has 10"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTrajectoryCsv(header + "\n0,1,2,nan,4,5,6,7,8,9\n", "c.csv");
            }).find("c.csv: line 2, column 'q3': 'nan' is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseTrackLogCsv(std::string(kTrackLogCsvHeader) + "\n0,,1,2,3,,,,,,,,,,,\n",
                               "d.csv");
            }).find("d.csv: line 2, column 'detected'"),
            std::string::npos);
}

TEST(HtmlReportTest, BadDocumentsNameTheSourceAndField) {
  const auto build = [](nlohmann::json j) { BuildHtmlReport({{"x.json", ".", std::move(j)}}); };
  EXPECT_NE(ErrorOf([&] {
              build({{"balls", 1}});
            }).find("x.json: no 'format' field"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              build({{"format", "pickplace-nothing"}, {"version", 1}});
            }).find("x.json: field 'format': unknown format 'pickplace-nothing'"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              build({{"format", kSortSummaryFormat}, {"version", 2}});
            }).find("x.json: field 'version': pickplace-sort-summary version 2"),
            std::string::npos);
  nlohmann::json sort = LoadReportInput(kFixtures / "sort_summary.json").json;
  sort["balls"][1]["detected_mm"] = {1.0, "two", 3.0};
  EXPECT_NE(ErrorOf([&] { build(sort); })
                .find("x.json: field 'balls[1].detected_mm[1]': must be a finite number, got "
                      "\"two\""),
            std::string::npos);
  sort = LoadReportInput(kFixtures / "sort_summary.json").json;
  sort["balls"][0]["place_end_s"] = 1.0;  // before pick_end_s = 1.4
  EXPECT_NE(ErrorOf([&] { build(sort); }).find("field 'balls[0].place_end_s'"), std::string::npos);
  nlohmann::json track = LoadReportInput(kFixtures / "track_summary.json").json;
  track.erase("rms_error_mm");
  EXPECT_NE(ErrorOf([&] { build(track); }).find("field 'rms_error_mm': missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { BuildHtmlReport({}); }).find("no documents"), std::string::npos);
  ReportOptions bad;
  bad.jpeg_quality = 0;
  EXPECT_NE(ErrorOf([&] {
              BuildHtmlReport({LoadReportInput(kFixtures / "sort_summary.json")}, bad);
            }).find("jpeg_quality"),
            std::string::npos);
}

TEST(HtmlReportTest, TextFromADocumentCannotEndTheScriptOrInjectMarkup) {
  nlohmann::json sort = LoadReportInput(kFixtures / "sort_summary.json").json;
  const std::string evil = "</script><script>window.pwned = 1</script><!-- & \"quotes\"";
  sort["balls"][4]["reason"] = evil;
  sort["camera"] = "<b>camera</b>";
  const std::string html = BuildHtmlReport({{"evil.json", ".", sort}});
  EXPECT_EQ(html.find("<script>window.pwned"), std::string::npos);
  EXPECT_EQ(html.find("<b>camera</b>"), std::string::npos);
  // The text survives intact in the embedded data.
  const nlohmann::json page = ReadEmbeddedReportData(html);
  EXPECT_EQ(SectionData(page, "sorting")["balls"][4]["reason"], evil);
  EXPECT_EQ(SectionOf(page, "sorting")["provenance"]["camera"], "<b>camera</b>");
}

TEST(HtmlReportTest, SectionsFollowThePageOrderWhateverTheInputOrder) {
  const ReportDocument sort = LoadReportInput(kFixtures / "sort_summary.json");
  const ReportDocument track = LoadReportInput(kFixtures / "track_summary.json");
  std::string csv =
      std::string(kTrajectoryCsvHeader) + "\n0,0,0,0,0,0,0,0,0,0\n0.1,1,1,1,0,0,0,0,0,0\n";
  const ReportDocument traj{"t.csv", ".", ParseTrajectoryCsv(csv, "t.csv")};
  ReportSummary summary;
  const nlohmann::json page =
      ReadEmbeddedReportData(BuildHtmlReport({track, sort, traj, sort}, {}, &summary));
  std::vector<std::string> kinds, ids;
  for (const nlohmann::json& s : page["sections"]) {
    kinds.push_back(s["kind"]);
    ids.push_back(s["id"]);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"motion", "sorting", "sorting", "tracking"}));
  EXPECT_EQ(ids, (std::vector<std::string>{"motion-1", "sorting-1", "sorting-2", "tracking-1"}));
  EXPECT_EQ(summary.sections.size(), 4u);
}

TEST(HtmlReportTest, LoadingRejectsWhatIsNotAReportInput) {
  const fs::path dir = fs::temp_directory_path() / ("pp_report_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  WriteFileAtomically(dir / "notes.csv", "a,b\n1,2\n");
  WriteFileAtomically(dir / "broken.json", "{\"format\": ");
  EXPECT_NE(ErrorOf([&] { LoadReportInput(dir / "notes.csv"); }).find("not a report input"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadReportInput(dir / "broken.json"); }).find("not valid JSON"),
            std::string::npos);
  std::vector<std::string> skipped;
  EXPECT_NE(ErrorOf([&] { LoadReportInputs({dir}, &skipped); }).find("no report input found"),
            std::string::npos);
  EXPECT_EQ(skipped.size(), 2u);
  EXPECT_NE(ErrorOf([&] {
              LoadReportInputs({dir / "missing"}, &skipped);
            }).find("no such file or folder"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace pickplace::report
