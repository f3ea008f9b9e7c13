// `pickplace calibrate DATASET --model M --out camera.yaml [--report report.json] [--html FILE]
// ...`: intrinsic calibration from a folder of checkerboard images (a dataset with dataset.yaml,
// or plain images plus --board). The report's format is documented in docs/REPORT.md.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "../cli_checks.h"
#include "../commands.h"
#include "corner_detector_args.h"
#include "pickplace/calib/calibration.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/calib/cross_validation.h"
#include "pickplace/calib/quality_gate.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/report/html_report.h"

namespace pickplace::app {
namespace {

// Failure reasons quoted in an error message.
constexpr int kMaxQuotedReasons = 3;
// The report's format (docs/REPORT.md); readers check both.
constexpr const char* kReportFormat = "pickplace-calibration-report";
constexpr int kReportVersion = 1;
// Corner pixels and residuals in the report are rounded to these: far below any corner's
// precision, and they print in a few digits instead of seventeen.
constexpr double kPixelRoundingPx = 1e-4;
constexpr double kResidualRoundingPx = 1e-6;

struct CalibrateArgs {
  std::string dataset;
  std::string board;
  std::string model = "kb4";
  std::string out;
  std::string report;
  std::string html;
  std::string opencv_yaml;
  std::string split;
  CornerDetectorArgs detector;
  std::vector<std::string> fix;
  bool fix_principal_point = false;
  bool board_warp = false;
  bool no_reject = false;
  double max_image_error_px = 1.0;
  calib::CalibrationGate gate;
  int threads = 1;
};

// Largest --max-image-error and --max-rms accepted [px]: beyond this nothing is rejected anyway.
constexpr double kMaxErrorThresholdPx = 100.0;

// The image size most images have (ties: the one seen first), so that one odd file cannot decide
// for the others.
std::optional<cv::Size> MajoritySize(const std::vector<std::optional<cv::Size>>& sizes) {
  std::vector<std::pair<cv::Size, int>> counts;
  for (const std::optional<cv::Size>& s : sizes) {
    if (!s) continue;
    auto it =
        std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == *s; });
    if (it == counts.end()) {
      counts.push_back({*s, 1});
    } else {
      ++it->second;
    }
  }
  if (counts.empty()) return std::nullopt;
  return std::max_element(counts.begin(), counts.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; })
      ->first;
}

nlohmann::json ParamsJson(const std::vector<std::string>& names, const Eigen::VectorXd& values) {
  nlohmann::json j = nlohmann::json::object();
  for (size_t i = 0; i < names.size() && static_cast<int>(i) < values.size(); ++i)
    j[names[i]] = values[i];
  return j;
}

nlohmann::json PoseJson(const Eigen::Isometry3d& pose) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    rows.push_back(
        {pose.matrix()(r, 0), pose.matrix()(r, 1), pose.matrix()(r, 2), pose.matrix()(r, 3)});
  }
  return rows;
}

nlohmann::json UncertaintyJson(const calib::ProjectionUncertainty& u) {
  nlohmann::json sigma = nlohmann::json::array();
  nlohmann::json region = nlohmann::json::array();
  for (size_t k = 0; k < u.sigma_px.size(); ++k) {
    sigma.push_back(std::isnan(u.sigma_px[k]) ? nlohmann::json() : nlohmann::json(u.sigma_px[k]));
    region.push_back(u.in_board_region[k] != 0);
  }
  return {{"definition",
           "per grid cell centre: sqrt of the largest eigenvalue of the projection covariance, "
           "up to the camera rotation (fitted over the board region); any distance"},
          {"grid_cols", u.cols},
          {"grid_rows", u.rows},
          {"sigma_px", sigma},
          {"in_board_region", region},
          {"max_sigma_px", u.max_sigma_px},
          {"median_sigma_px", u.median_sigma_px},
          {"max_sigma_board_region_px", u.max_sigma_board_region_px}};
}

nlohmann::json SummaryJson(const calib::CalibrationSummary& s) {
  nlohmann::json j;
  j["model"] = std::string(camera::CameraModelName(s.model));
  j["termination"] = std::string(calib::CalibrationTerminationName(s.termination));
  j["message"] = s.message;
  j["parameters"] = ParamsJson(s.param_names, s.params);
  j["parameter_sigmas"] = ParamsJson(s.param_names, s.param_sigmas);
  j["rms_px"] = s.rms_px;
  j["mean_error_px"] = s.mean_error_px;
  j["residual_sigma_px"] = s.residual_sigma_px;
  j["initial_rms_px"] = s.initial_rms_px;
  j["images_used"] = s.images_used;
  j["images_rejected"] = s.images_rejected;
  j["corners_used"] = s.corners_used;
  j["corners_rejected"] = s.corners_rejected;
  j["solves"] = s.solves;
  j["iterations"] = s.iterations;
  j["init_time_s"] = s.init_time_s;
  j["solve_time_s"] = s.solve_time_s;
  j["uncertainty_time_s"] = s.uncertainty_time_s;
  if (s.board_warp_estimated) {
    j["board_warp_mm"] = {s.board_warp_mm.x(), s.board_warp_mm.y()};
    j["board_warp_sigma_mm"] = {s.board_warp_sigma_mm.x(), s.board_warp_sigma_mm.y()};
  }
  if (s.param_covariance.size() > 0) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < s.param_covariance.rows(); ++r) {
      nlohmann::json row = nlohmann::json::array();
      for (int c = 0; c < s.param_covariance.cols(); ++c) row.push_back(s.param_covariance(r, c));
      rows.push_back(row);
    }
    j["covariance"] = {{"parameters", s.param_names}, {"matrix", rows}};
  }
  if (s.uncertainty) j["uncertainty"] = UncertaintyJson(*s.uncertainty);
  nlohmann::json dropped = nlohmann::json::array();
  for (const calib::DroppedCorner& d : s.dropped_corners) {
    dropped.push_back({{"file", s.images[d.image].name},
                       {"corner", d.id},
                       {"pixel", {d.pixel.x(), d.pixel.y()}},
                       {"error_px", d.error_px},
                       {"reason", d.reason}});
  }
  j["dropped_corners"] = dropped;
  return j;
}

double RoundTo(double value, double step) { return std::round(value / step) * step; }

// The board point of corner `id` as the calibration modelled it: on the plane, or on the warped
// surface z = warp_x (1 - u^2) + warp_y (1 - v^2) with u, v in [-1, 1] across the inner corners
// (CalibrationOptions::estimate_board_warp).
Eigen::Vector3d ModelledBoardPoint(const cell::Board& board, int id,
                                   const calib::CalibrationSummary& s) {
  Eigen::Vector3d p = board.CornerPoint(id);
  if (!s.board_warp_estimated) return p;
  const Eigen::Vector2d centre_mm(0.5 * (board.InnerCols() - 1) * board.square_mm,
                                  0.5 * (board.InnerRows() - 1) * board.square_mm);
  const Eigen::Vector2d half_mm = centre_mm.cwiseMax(Eigen::Vector2d::Constant(1.0));
  const Eigen::Vector2d uv = (p.head<2>() - centre_mm).cwiseQuotient(half_mm);
  p.z() =
      s.board_warp_mm.x() * (1.0 - uv.x() * uv.x()) + s.board_warp_mm.y() * (1.0 - uv.y() * uv.y());
  return p;
}

// Every corner of a used image with its residual (detected - projected through the result and
// the image's board pose) and whether the fit used it (outlier rejection drops some): columns
// corner, x_px, y_px, dx_px, dy_px, used. A corner without a projection has null residuals.
nlohmann::json ResidualsJson(const cell::Board& board, const camera::Camera& camera,
                             const calib::CalibrationSummary& s, int image,
                             const calib::CalibrationView& view,
                             const std::set<std::pair<int, int>>& dropped) {
  const Eigen::Isometry3d& camera_T_board = s.images[image].camera_T_board;
  nlohmann::json rows = nlohmann::json::array();
  for (const calib::CornerObservation& c : view.corners) {
    Eigen::Vector2d uv;
    const bool projected = camera.Project(camera_T_board * ModelledBoardPoint(board, c.id, s), &uv);
    const bool used = dropped.count({image, c.id}) == 0;
    nlohmann::json row = {c.id, RoundTo(c.pixel.x(), kPixelRoundingPx),
                          RoundTo(c.pixel.y(), kPixelRoundingPx)};
    if (projected && uv.allFinite()) {
      row.push_back(RoundTo(c.pixel.x() - uv.x(), kResidualRoundingPx));
      row.push_back(RoundTo(c.pixel.y() - uv.y(), kResidualRoundingPx));
    } else {
      row.push_back(nullptr);
      row.push_back(nullptr);
    }
    row.push_back(used ? 1 : 0);
    rows.push_back(row);
  }
  return rows;
}

// The distinct reasons with the files they apply to, for error messages.
std::string QuoteReasons(const std::vector<std::pair<std::string, std::string>>& file_reasons) {
  std::vector<std::pair<std::string, std::vector<std::string>>> by_reason;
  for (const auto& [file, reason] : file_reasons) {
    auto it = std::find_if(by_reason.begin(), by_reason.end(),
                           [&](const auto& r) { return r.first == reason; });
    if (it == by_reason.end()) {
      by_reason.push_back({reason, {file}});
    } else {
      it->second.push_back(file);
    }
  }
  std::string out;
  for (size_t i = 0; i < by_reason.size() && static_cast<int>(i) < kMaxQuotedReasons; ++i) {
    const auto& [reason, files] = by_reason[i];
    out +=
        fmt::format("{}{}{}: {}", i ? "; " : "", files.front(),
                    files.size() > 1 ? fmt::format(" and {} more", files.size() - 1) : "", reason);
  }
  if (static_cast<int>(by_reason.size()) > kMaxQuotedReasons) {
    out += fmt::format("; and {} other reasons", by_reason.size() - kMaxQuotedReasons);
  }
  return out;
}

void Run(const CalibrateArgs& a, const CommandContext& ctx) {
  // The outputs first: a name that cannot be written is refused before any work.
  OutputTransaction::CheckTarget(a.out, "--out");
  if (!a.report.empty()) OutputTransaction::CheckTarget(a.report, "--report");
  if (!a.html.empty()) OutputTransaction::CheckTarget(a.html, "--html");
  if (!a.opencv_yaml.empty()) OutputTransaction::CheckTarget(a.opencv_yaml, "--opencv-yaml");
  calib::CalibrationOptions options;
  options.model = camera::ParseCameraModelType(a.model);
  if (!a.opencv_yaml.empty() && options.model == camera::CameraModelType::kScaramuzza) {
    throw Error(
        "--opencv-yaml: OpenCV has no Scaramuzza model; calibrate with --model kb4 or "
        "--model pinhole to export to OpenCV");
  }
  options.fix_principal_point = a.fix_principal_point;
  options.estimate_board_warp = a.board_warp;
  options.reject_outliers = !a.no_reject;
  options.max_image_mean_error_px = a.max_image_error_px;
  options.num_threads = a.threads;
  if (!a.fix.empty()) options.fixed_parameters = a.fix;
  std::optional<calib::CrossValidationSplit> split;
  if (!a.split.empty()) split = calib::ParseCrossValidationSplit(a.split);
  std::string why;
  if (!options.IsValid(&why)) throw Error("calibration options: " + why);
  if (!a.gate.IsValid(&why)) throw Error("calibration gate: " + why);

  std::optional<cell::Board> board;
  if (!a.board.empty()) board = cell::Board::Parse(a.board);
  const datasets::Dataset dataset = datasets::OpenDataset(a.dataset, board);
  const calib::CheckerboardDetectorOptions detector_options = ToDetectorOptions(a.detector);
  const calib::CheckerboardDetector detector(dataset.board, detector_options);

  const int n = static_cast<int>(dataset.images.size());
  spdlog::info("calibrate: detecting {} corners in {} images of {} on {} thread(s)",
               dataset.board.ToString(), n, a.dataset, a.threads);
  std::vector<std::optional<cv::Size>> sizes(n);
  int done = 0;
  const calib::BatchDetection batch = calib::DetectImages(
      detector, n,
      [&](int i, std::string* reason) -> std::optional<cv::Mat> {
        std::optional<cv::Mat> image = datasets::LoadImage(dataset, i, reason);
        if (image) sizes[i] = image->size();
        return image;
      },
      a.threads,
      [&](int i, const calib::CornerDetection& d) {
        ++done;
        if (d.ok()) {
          spdlog::info("  [{}/{}] {}: {} corners ({} labels), {:.1f} ms", done, n,
                       dataset.images[i].file, d.corners.size(),
                       d.labels_absolute ? "absolute" : "relative", 1e3 * d.detect_time_s);
        } else {
          spdlog::info("  [{}/{}] {}: no board: {}", done, n, dataset.images[i].file, d.reason);
        }
      });

  // The image size: the dataset's, else the one most images have; others are not used.
  std::optional<cv::Size> size = MajoritySize(sizes);
  if (dataset.image_size) size = cv::Size(dataset.image_size->x(), dataset.image_size->y());
  std::vector<std::pair<std::string, std::string>> load_failures, detect_failures;
  std::vector<calib::CalibrationView> views;
  std::vector<int> view_image;  // view -> dataset image
  double detect_time_s = 0.0;
  std::vector<std::string> image_reason(n);
  for (int i = 0; i < n; ++i) {
    const std::string& file = dataset.images[i].file;
    if (!batch.load_errors[i].empty()) {
      load_failures.emplace_back(file, batch.load_errors[i]);
      image_reason[i] = batch.load_errors[i];
      continue;
    }
    if (sizes[i] != size) {
      image_reason[i] = fmt::format("image is {}x{}, most others {}x{}", sizes[i]->width,
                                    sizes[i]->height, size->width, size->height);
      load_failures.emplace_back(file, image_reason[i]);
      continue;
    }
    const calib::CornerDetection& d = batch.detections[i];
    detect_time_s += d.detect_time_s;
    if (!d.ok()) {
      image_reason[i] = fmt::format("no board: {}", d.reason);
      detect_failures.emplace_back(file, d.reason);
      continue;
    }
    views.push_back({file, d.corners});
    view_image.push_back(i);
  }
  for (const auto& [file, reason] : load_failures) spdlog::warn("calibrate: {}: {}", file, reason);
  if (!size || load_failures.size() == static_cast<size_t>(n)) {
    throw Error(fmt::format("{}: no usable image ({})", a.dataset, QuoteReasons(load_failures)));
  }
  if (views.empty()) {
    const bool board_mismatch = std::any_of(
        batch.detections.begin(), batch.detections.end(), [](const calib::CornerDetection& d) {
          return d.status == calib::DetectionStatus::kDoesNotFitBoard;
        });
    NoResult(ctx, fmt::format(
                      "{}: no {} checkerboard found in any image{} ({})", a.dataset,
                      dataset.board.ToString(),
                      board_mismatch ? "; the grids seen do not fit this board: check --board" : "",
                      QuoteReasons(detect_failures)));
    return;
  }
  spdlog::info("calibrate: board found in {} of {} images; solving for {} ...", views.size(), n,
               a.model);

  calib::CalibrationSummary summary;
  const std::optional<camera::Camera> camera =
      calib::Calibrate(dataset.board, size->width, size->height, views, options, &summary);
  if (!camera) {
    NoResult(ctx,
             fmt::format("calibration failed ({}): {}",
                         calib::CalibrationTerminationName(summary.termination), summary.message));
    return;
  }
  spdlog::info("calibrate: {}", summary.BriefReport());
  // The quality gate: a result that fails it is reported (--report, --html) but not written.
  std::optional<std::string> unusable = calib::CheckCalibration(summary, *camera, a.gate);
  if (!unusable && summary.termination == calib::CalibrationTermination::kNoConvergence) {
    unusable = "the solver stopped at its iteration limit without converging";
  }

  std::optional<calib::CrossValidationResult> xval;
  if (split) {
    spdlog::info("calibrate: cross-validation ({}) ...", calib::CrossValidationSplitName(*split));
    xval = calib::CrossValidate(dataset.board, size->width, size->height, views, options, *split);
  }

  // Outputs.
  const std::string header =
      fmt::format("pickplace calibrate {}: {} images used, RMS {:.4f} px, mean error {:.4f} px",
                  a.dataset, summary.images_used, summary.rms_px, summary.mean_error_px);
  OutputTransaction out;
  if (!unusable) {
    out.Stage(a.out, camera::CameraToYaml(*camera, header));
    if (!a.opencv_yaml.empty()) out.Stage(a.opencv_yaml, camera::CameraToOpenCvYaml(*camera));
  }

  nlohmann::json report = SummaryJson(summary);
  report["format"] = kReportFormat;
  report["version"] = kReportVersion;
  report["pickplace_version"] = kVersion;
  report["camera_file"] = unusable ? nlohmann::json() : nlohmann::json(a.out);
  report["quality_gate"] = {{"max_rms_px", a.gate.max_rms_px},
                            {"usable", !unusable},
                            {"reason", unusable ? *unusable : ""}};
  report["dataset"] = a.dataset;
  report["dataset_description"] = dataset.description;
  report["board"] = dataset.board.ToString();
  report["board_geometry"] = {{"squares_rows", dataset.board.squares_rows},
                              {"squares_cols", dataset.board.squares_cols},
                              {"square_mm", dataset.board.square_mm},
                              {"margin_mm", dataset.board.margin_mm}};
  report["options"] = {{"max_image_mean_error_px", options.max_image_mean_error_px},
                       {"reject_outliers", options.reject_outliers},
                       {"outlier_k_sigma", options.outlier_k_sigma},
                       {"fix_principal_point", options.fix_principal_point},
                       {"estimate_board_warp", options.estimate_board_warp}};
  report["residuals_definition"] =
      "per used image: [corner, x_px, y_px, dx_px, dy_px, used], residual = detected - projected";
  report["image_size"] = {size->width, size->height};
  report["detect_time_s"] = detect_time_s;
  report["detect_wall_time_s"] = batch.wall_time_s;
  report["threads"] = a.threads;
  report["refinement"] = a.detector.refinement;
  report["finder"] = a.detector.finder;
  nlohmann::json images = nlohmann::json::array();
  std::map<int, int> image_view;
  for (size_t v = 0; v < view_image.size(); ++v) image_view[view_image[v]] = static_cast<int>(v);
  std::set<std::pair<int, int>> dropped;  // (view, corner id)
  for (const calib::DroppedCorner& d : summary.dropped_corners) dropped.insert({d.image, d.id});
  for (int i = 0; i < n; ++i) {
    const calib::CornerDetection& d = batch.detections[i];
    nlohmann::json im = {{"file", dataset.images[i].file},
                         {"corners", d.corners.size()},
                         {"labels_absolute", d.labels_absolute},
                         {"detect_time_s", d.detect_time_s}};
    const auto it = image_view.find(i);
    if (it == image_view.end()) {
      im.update({{"used", false}, {"reason", image_reason[i]}});
    } else {
      const calib::CalibrationImageResult& r = summary.images[it->second];
      im.update({{"corners_used", r.corners_used},
                 {"mean_error_px", r.mean_error_px},
                 {"max_error_px", r.max_error_px},
                 {"used", r.used},
                 {"reason", r.reason}});
      if (r.used) {
        im.update({{"camera_T_board", PoseJson(r.camera_T_board)},
                   {"tilt_deg", r.tilt_deg},
                   {"distance_mm", r.camera_T_board.translation().norm()},
                   {"residuals", ResidualsJson(dataset.board, *camera, summary, it->second,
                                               views[it->second], dropped)}});
      }
    }
    images.push_back(im);
  }
  report["images"] = images;
  if (xval) {
    nlohmann::json x = {{"split", a.split},
                        {"first", SummaryJson(xval->first)},
                        {"second", SummaryJson(xval->second)},
                        {"consistent", xval->consistent},
                        {"max_ratio_board_region", xval->max_ratio_region},
                        {"median_ratio_board_region", xval->median_ratio_region}};
    if (xval->difference) {
      const calib::ProjectionDifference& d = *xval->difference;
      nlohmann::json diff = nlohmann::json::array();
      for (double v : d.difference_px)
        diff.push_back(std::isnan(v) ? nlohmann::json() : nlohmann::json(v));
      x["difference"] = {{"grid_cols", d.cols},
                         {"grid_rows", d.rows},
                         {"difference_px", diff},
                         {"combined_sigma_px", xval->combined_sigma_px},
                         {"rms_px", d.rms_px},
                         {"max_px", d.max_px},
                         {"rms_board_region_px", d.rms_region_px},
                         {"max_board_region_px", d.max_region_px}};
    }
    report["cross_validation"] = x;
  }
  if (!a.report.empty()) out.Stage(a.report, report.dump(2) + "\n");
  if (!a.html.empty()) {
    const report::ReportDocument document{a.report.empty() ? "pickplace calibrate" : a.report,
                                          std::filesystem::current_path(), report};
    out.Stage(a.html, report::BuildHtmlReport({document}, {}));
  }
  out.Commit();
  if (unusable) {
    if (ctx.global->json) PrintJson(report);
    NoResult(ctx, fmt::format("calibration not usable: {} (camera not written)", *unusable));
    return;
  }

  if (ctx.global->json) {
    PrintJson(report);
  } else {
    fmt::print("{}\n", summary.BriefReport());
    for (size_t i = 0; i < summary.param_names.size(); ++i) {
      fmt::print("  {:>3} = {:<14.8g} +- {:.3g}\n", summary.param_names[i], summary.params[i],
                 summary.param_sigmas[i]);
    }
    if (summary.board_warp_estimated) {
      fmt::print("  board warp = ({:.3f}, {:.3f}) +- ({:.3f}, {:.3f}) mm\n",
                 summary.board_warp_mm.x(), summary.board_warp_mm.y(),
                 summary.board_warp_sigma_mm.x(), summary.board_warp_sigma_mm.y());
    }
    if (xval && xval->difference) {
      fmt::print(
          "cross-validation {}: difference over the board region RMS {:.4f} px, max {:.4f} px; "
          "max {:.2f} / median {:.2f} combined sigmas: {}\n",
          a.split, xval->difference->rms_region_px, xval->difference->max_region_px,
          xval->max_ratio_region, xval->median_ratio_region,
          xval->consistent ? "consistent" : "NOT consistent");
    } else if (xval) {
      fmt::print("cross-validation {}: a half did not calibrate ({}; {})\n", a.split,
                 xval->first.BriefReport(), xval->second.BriefReport());
    }
    fmt::print("wrote {}{}{}{}\n", a.out, a.report.empty() ? "" : ", " + a.report,
               a.opencv_yaml.empty() ? "" : ", " + a.opencv_yaml,
               a.html.empty() ? "" : ", " + a.html);
  }
}

}  // namespace

void RegisterCalibrateCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Intrinsic calibration from checkerboard images (partly hidden boards are fine)");
  cmd->add_option("dataset", args->dataset,
                  "Dataset folder: dataset.yaml and images, or plain images with --board")
      ->required();
  cmd->add_option("--board", args->board, "Board as ROWSxCOLS@SIZEmm in squares, e.g. 7x10@25mm");
  cmd->add_option("--model", args->model, "Camera model: " + camera::CameraModelNamesList())
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Camera file to write (YAML)")->required();
  cmd->add_option("--report", args->report, "Report to write (JSON)");
  cmd->add_option("--html", args->html,
                  "Also write the run's report as one self-contained HTML page");
  cmd->add_option("--opencv-yaml", args->opencv_yaml,
                  "Also write the camera as OpenCV FileStorage YAML (kb4, pinhole)");
  cmd->add_flag("--fix-principal-point", args->fix_principal_point,
                "Hold cx, cy at the image centre");
  cmd->add_option("--fix", args->fix, "Hold these parameters at their initial values (names)");
  cmd->add_flag("--board-warp", args->board_warp,
                "Estimate the board's two-parameter warp (printed boards are not flat)");
  cmd->add_option("--split", args->split, "Cross-validate: odd-even")
      ->check(CLI::IsMember({"odd-even"}));
  cmd->add_option("--max-image-error", args->max_image_error_px,
                  "Drop images whose mean corner error exceeds this [px]")
      ->check(PositiveUpTo(kMaxErrorThresholdPx, "px"))
      ->capture_default_str();
  cmd->add_option("--max-rms", args->gate.max_rms_px,
                  "Quality gate: a calibration with a larger RMS reprojection error is not "
                  "usable (exit 3, the camera is not written, the report says why) [px]")
      ->check(PositiveUpTo(kMaxErrorThresholdPx, "px"))
      ->capture_default_str();
  cmd->add_flag("--no-reject", args->no_reject,
                "Keep every corner and image (no outlier rejection)");
  AddCornerDetectorOptions(cmd, &args->detector);
  cmd->add_option("--threads", args->threads, "Threads for detection and the solver")
      ->check(InRange(1, kMaxThreads))
      ->capture_default_str();
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
