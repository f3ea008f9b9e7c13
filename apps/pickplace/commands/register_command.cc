// `pickplace register --camera camera.yaml --board-images DIR [--balls DATASET] [--refine]
//  [--calibration-report calibration.json] --out cell.yaml [--report report.json]`: where the
// fixed camera is in the base frame, from images of the board at its place in the cell; with
// --refine, the joint refinement of the intrinsics, base_T_camera and a radial correction from
// balls at known positions, the intrinsics held near the calibration by its covariance (from
// the report `pickplace calibrate --report` wrote). The report's format is documented in
// docs/REPORT.md.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "../cli_checks.h"
#include "../commands.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/calib/joint_refinement.h"
#include "pickplace/calib/localization.h"
#include "pickplace/calib/quality_gate.h"
#include "pickplace/calib/registration.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::app {
namespace {

// A detection matches a known ball when it lies within this many of its radii of the ball's
// predicted centroid: registration errors are a few pixels, neighbouring balls on the 25 mm grid
// are over two radii apart.
constexpr double kMatchGateRadii = 0.5;
// A held ball is nearer the camera than a ball on the board, so it looks up to this many times
// larger than the board region expects at its image position (the lab arm lifts a ball to
// ~200 mm above the board, most of the way to the camera at ~260 mm).
constexpr double kHeldBallMaxRadiusRatio = 4.0;
// Relative asymmetry of a covariance read from a report (JSON's 17 digits round-trip exactly, so
// anything above rounding is a broken file).
constexpr double kSymmetryTolerance = 1e-9;
// The report's format (docs/REPORT.md); readers check both.
constexpr const char* kReportFormat = "pickplace-registration-report";
constexpr int kReportVersion = 1;
// Percentile of the localization errors in the correction-steps table.
constexpr double kErrorPercentile = 0.95;
// Samples of the radial correction's displacement curve in the report.
constexpr int kCorrectionCurveSamples = 64;
// Largest RMS thresholds accepted [px], and the farthest camera distance [mm]: beyond these
// nothing would be refused anyway.
constexpr double kMaxRmsThresholdPx = 100.0;
constexpr double kMaxCameraDistanceBoundMm = 100000.0;

struct RegisterArgs {
  std::string camera;
  std::string board_images;
  std::string cell;
  std::string colors;
  std::vector<std::string> balls;
  std::string calibration_report;
  bool refine = false;
  bool refine_board = false;
  bool no_correction = false;
  std::string out;
  std::string report;
  calib::RefinementGate gate;
  int threads = 1;
};

// Writes the report alone (a run without a cell to write): all or nothing like every output.
void WriteReportOnly(const RegisterArgs& a, const nlohmann::json& report) {
  if (a.report.empty()) return;
  OutputTransaction out;
  out.Stage(a.report, report.dump(2) + "\n");
  out.Commit();
}

nlohmann::json GateJson(const calib::RefinementGate& gate, const std::optional<std::string>& why) {
  return {{"max_rms_px", gate.registration.max_rms_px},
          {"max_camera_distance_mm", gate.registration.max_camera_distance_mm},
          {"max_ball_rms_px", gate.max_ball_rms_px},
          {"usable", !why},
          {"reason", why ? *why : ""}};
}

nlohmann::json PoseJson(const Eigen::Isometry3d& pose) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    rows.push_back(
        {pose.matrix()(r, 0), pose.matrix()(r, 1), pose.matrix()(r, 2), pose.matrix()(r, 3)});
  return rows;
}

// Where a known ball came from, for the report.
struct KnownBallSource {
  std::string dataset;
  std::string color;
};

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

// The board's corners in every image of `dir` (labels must be absolute: registration needs to
// know which corner is which). No image with the board: empty, with the reason in *no_board.
std::vector<calib::CalibrationView> DetectBoardViews(const datasets::Dataset& dataset,
                                                     const camera::Camera& camera, int threads,
                                                     nlohmann::json* images_json,
                                                     std::string* no_board) {
  const calib::CheckerboardDetector detector(dataset.board);
  const int n = static_cast<int>(dataset.images.size());
  const calib::BatchDetection batch = calib::DetectImages(
      detector, n,
      [&](int i, std::string* why) -> std::optional<cv::Mat> {
        std::optional<cv::Mat> image = datasets::LoadImage(dataset, i, why);
        if (image && (image->cols != camera.width() || image->rows != camera.height())) {
          throw Error(fmt::format("{}: image is {}x{} but the camera file is for {}x{} images",
                                  (dataset.dir / dataset.images[i].file).string(), image->cols,
                                  image->rows, camera.width(), camera.height()));
        }
        return image;
      },
      threads);
  std::vector<calib::CalibrationView> views;
  std::vector<std::string> failures;
  for (int i = 0; i < n; ++i) {
    const calib::CornerDetection& d = batch.detections[i];
    const std::string& file = dataset.images[i].file;
    std::string reason = !batch.load_errors[i].empty() ? batch.load_errors[i]
                         : !d.ok()                     ? d.reason
                         : !d.labels_absolute
                             ? "the visible grid does not fix its place on the board"
                             : "";
    images_json->push_back({{"file", file},
                            {"corners", d.corners.size()},
                            {"used", reason.empty()},
                            {"reason", reason}});
    if (!reason.empty()) {
      spdlog::warn("register: {}: {}", file, reason);
      failures.push_back(file + ": " + reason);
      continue;
    }
    spdlog::info("register: {}: {} corners", file, d.corners.size());
    views.push_back({file, d.corners});
  }
  if (views.empty()) {
    *no_board =
        fmt::format("{}: the board {} was not found in any image ({})", dataset.dir.string(),
                    dataset.board.ToString(), failures.empty() ? "no images" : failures.front());
  }
  return views;
}

// Balls at known positions, seen by the ball detector. The known centres are what the user set
// up, read from the dataset's manifest: balls on corner intersections (board frame) or held by
// the gripper (base frame, from the kinematics). Their pixels are the detector's: each known ball
// is predicted through the registered cell and takes the nearest detection of its colour within
// kMatchGateRadii of its radius; a detection claimed by two known balls is dropped as ambiguous.
std::vector<calib::BallObservation> DetectKnownBalls(const std::string& dir,
                                                     const cell::WorkCell& cell,
                                                     vision::BallDetector& detector,
                                                     vision::BallDetector& held_detector,
                                                     nlohmann::json* report,
                                                     std::vector<KnownBallSource>* sources) {
  const datasets::Dataset ds = datasets::OpenDataset(dir);
  const calib::BallLocalizer predictor(cell);
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(cell);
  const Eigen::Isometry3d board_T_base = cell.base_T_board.inverse();
  std::vector<calib::BallObservation> balls;
  int known = 0, unmatched = 0, ambiguous = 0;
  for (int i = 0; i < static_cast<int>(ds.images.size()); ++i) {
    const datasets::DatasetImage& im = ds.images[i];
    if (!im.truth) {
      throw Error(
          fmt::format("{}: image '{}' has no ball positions in the manifest", dir, im.file));
    }
    std::string why;
    const std::optional<cv::Mat> image = datasets::LoadImage(ds, i, &why);
    if (!image) throw Error(fmt::format("{}: {}", dir, why));
    if (image->cols != cell.camera.width() || image->rows != cell.camera.height()) {
      throw Error(fmt::format("{}: image is {}x{} but the camera file is for {}x{} images",
                              (ds.dir / im.file).string(), image->cols, image->rows,
                              cell.camera.width(), cell.camera.height()));
    }
    // The board region predicts the size of balls resting on the board; a ball held above it
    // looks larger, so images with a held ball use the detector that accepts larger balls (and
    // keep the region for its white balance: without it the detector missed most held balls).
    const bool held = std::any_of(im.truth->balls.begin(), im.truth->balls.end(),
                                  [](const datasets::BallTruth& b) { return b.in_gripper; });
    vision::BallDetector& used = held ? held_detector : detector;
    const vision::BallDetectionResult detected = used.Detect(*image, &region);
    // For each known ball, the detection it matches (-1: none); claims[k] counts its claimants.
    std::vector<int> match(im.truth->balls.size(), -1);
    std::vector<int> claims(detected.balls.size(), 0);
    for (size_t k = 0; k < im.truth->balls.size(); ++k) {
      const datasets::BallTruth& b = im.truth->balls[k];
      if (!(b.in_gripper || b.on_board)) continue;  // sorted balls are not at known places
      ++known;
      Eigen::Vector2d predicted;
      if (!predictor.PredictCentroid(b.p_base, b.radius_mm, &predicted)) continue;
      double best = std::numeric_limits<double>::infinity();
      for (size_t d = 0; d < detected.balls.size(); ++d) {
        const vision::DetectedBall& det = detected.balls[d];
        if (detector.classes().Name(det.color) != b.color) continue;
        const double dist = (det.center_px - predicted).norm();
        if (dist <= kMatchGateRadii * det.radius_px && dist < best) {
          best = dist;
          match[k] = static_cast<int>(d);
        }
      }
      if (match[k] >= 0) ++claims[match[k]];
    }
    for (size_t k = 0; k < im.truth->balls.size(); ++k) {
      const datasets::BallTruth& b = im.truth->balls[k];
      if (!(b.in_gripper || b.on_board)) continue;
      if (match[k] < 0) {
        ++unmatched;
        continue;
      }
      if (claims[match[k]] > 1) {
        ++ambiguous;
        continue;
      }
      calib::BallObservation o;
      o.label = fmt::format("{} ball {}", im.file, k);
      o.pixel = detected.balls[match[k]].center_px;
      o.radius_mm = b.radius_mm;
      o.frame = b.in_gripper ? calib::PointFrame::kBase : calib::PointFrame::kBoard;
      o.position_mm = b.in_gripper ? b.p_base : Eigen::Vector3d(board_T_base * b.p_base);
      balls.push_back(o);
      sources->push_back({dir, b.color});
    }
  }
  spdlog::info("register: {}: {} of {} known balls detected ({} not found, {} ambiguous)", dir,
               balls.size(), known, unmatched, ambiguous);
  report->push_back({{"dataset", dir},
                     {"known_balls", known},
                     {"detected", balls.size()},
                     {"not_found", unmatched},
                     {"ambiguous", ambiguous}});
  if (balls.empty()) spdlog::warn("register: {}: no known ball was detected", dir);
  return balls;
}

// The intrinsics' covariance from a calibration report (`covariance: {parameters, matrix}`),
// checked against the camera: same model, same parameters in the same order, a finite symmetric
// matrix with a non-negative diagonal.
Eigen::MatrixXd ReadIntrinsicsCovariance(const std::string& path, const camera::Camera& camera) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not a JSON calibration report: {}", path, e.what()));
  }
  if (!j.is_object() || !j.contains("covariance") || !j["covariance"].is_object())
    throw Error(
        fmt::format("{}: no 'covariance' in the calibration report (run pickplace "
                    "calibrate with --report)",
                    path));
  if (j.contains("model") && j["model"] != camera.model_name())
    throw Error(fmt::format("{}: field 'model': the calibration is for {}, the camera file is {}",
                            path, j["model"].dump(), camera.model_name()));
  const nlohmann::json& c = j["covariance"];
  const int n = camera.num_params();
  if (!c.contains("parameters") || !c["parameters"].is_array() ||
      static_cast<int>(c["parameters"].size()) != n)
    throw Error(
        fmt::format("{}: field 'covariance.parameters' must list the camera's {} "
                    "parameters",
                    path, n));
  for (int i = 0; i < n; ++i) {
    if (c["parameters"][i] != camera.ParamName(i))
      throw Error(fmt::format("{}: field 'covariance.parameters[{}]' is {}, the camera's is '{}'",
                              path, i, c["parameters"][i].dump(), camera.ParamName(i)));
  }
  if (!c.contains("matrix") || !c["matrix"].is_array() || static_cast<int>(c["matrix"].size()) != n)
    throw Error(fmt::format("{}: field 'covariance.matrix' must be {}x{}", path, n, n));
  Eigen::MatrixXd C(n, n);
  for (int r = 0; r < n; ++r) {
    const nlohmann::json& row = c["matrix"][r];
    if (!row.is_array() || static_cast<int>(row.size()) != n)
      throw Error(
          fmt::format("{}: field 'covariance.matrix[{}]' must have {} numbers", path, r, n));
    for (int k = 0; k < n; ++k) {
      if (!row[k].is_number() || !std::isfinite(row[k].get<double>()))
        throw Error(
            fmt::format("{}: field 'covariance.matrix[{}][{}]' must be a finite number, "
                        "got {}",
                        path, r, k, row[k].dump()));
      C(r, k) = row[k].get<double>();
    }
  }
  for (int r = 0; r < n; ++r) {
    if (C(r, r) < 0.0)
      throw Error(
          fmt::format("{}: field 'covariance.matrix[{}][{}]' is a variance and must be "
                      ">= 0, got {}",
                      path, r, r, C(r, r)));
    for (int k = 0; k < r; ++k) {
      if (std::abs(C(r, k) - C(k, r)) > kSymmetryTolerance * std::sqrt(C(r, r) * C(k, k)))
        throw Error(
            fmt::format("{}: field 'covariance.matrix' is not symmetric ([{}][{}] = {}, "
                        "[{}][{}] = {})",
                        path, r, k, C(r, k), k, r, C(k, r)));
    }
  }
  return C;
}

// One row of the correction-steps table: a cell and the localization options it is used with.
struct LocalizationStep {
  std::string name;
  const cell::WorkCell* cell = nullptr;
  calib::LocalizationOptions options;
};

// The balls resting on the board, localized from their detected centroids through each step's
// cell and options, against their known centres (in the base frame through the step's own
// base_T_board: the known centres are board-frame points). The last step is the result. Also the
// board's inner corners projected through the result (the board as the camera sees it).
nlohmann::json LocalizationJson(const std::vector<LocalizationStep>& steps,
                                const std::vector<calib::BallObservation>& balls,
                                const std::vector<KnownBallSource>& sources) {
  nlohmann::json steps_json = nlohmann::json::array();
  std::vector<std::vector<double>> errors(steps.size());
  std::vector<calib::BallLocation> final_locations;
  for (size_t s = 0; s < steps.size(); ++s) {
    const calib::BallLocalizer localizer(*steps[s].cell, steps[s].options);
    for (const calib::BallObservation& b : balls) {
      if (b.frame != calib::PointFrame::kBoard) continue;
      const calib::BallLocation at = localizer.Locate(b.pixel, b.radius_mm);
      const Eigen::Vector3d truth = steps[s].cell->base_T_board * b.position_mm;
      errors[s].push_back(at.ok() ? (at.p_base - truth).norm()
                                  : std::numeric_limits<double>::quiet_NaN());
      if (s + 1 == steps.size()) final_locations.push_back(at);
    }
  }
  for (size_t s = 0; s < steps.size(); ++s) {
    std::vector<double> finite;
    for (double e : errors[s])
      if (std::isfinite(e)) finite.push_back(e);
    std::sort(finite.begin(), finite.end());
    double sum = 0.0, sum2 = 0.0;
    for (double e : finite) {
      sum += e;
      sum2 += e * e;
    }
    const size_t n = finite.size();
    nlohmann::json errors_json = nlohmann::json::array();
    for (double e : errors[s])
      errors_json.push_back(std::isfinite(e) ? nlohmann::json(e) : nlohmann::json());
    steps_json.push_back(
        {{"name", steps[s].name},
         {"height_compensation", steps[s].options.height_compensation},
         {"silhouette_correction", steps[s].options.silhouette_correction},
         {"radial_correction",
          steps[s].options.radial_correction && !steps[s].cell->radial_correction.IsZero()},
         {"balls", n},
         {"mean_mm", n ? nlohmann::json(sum / n) : nlohmann::json()},
         {"rms_mm", n ? nlohmann::json(std::sqrt(sum2 / n)) : nlohmann::json()},
         {"p95_mm",
          n ? nlohmann::json(
                  finite[std::min(n - 1, static_cast<size_t>(std::ceil(kErrorPercentile * n)) - 1)])
            : nlohmann::json()},
         {"max_mm", n ? nlohmann::json(finite.back()) : nlohmann::json()},
         {"errors_mm", errors_json}});
  }
  const cell::WorkCell& result = *steps.back().cell;
  const calib::BallLocalizer predictor(result);
  nlohmann::json balls_json = nlohmann::json::array();
  size_t k = 0;
  for (size_t i = 0; i < balls.size(); ++i) {
    const calib::BallObservation& b = balls[i];
    if (b.frame != calib::PointFrame::kBoard) continue;
    const Eigen::Vector3d truth = result.base_T_board * b.position_mm;
    const calib::BallLocation& at = final_locations[k++];
    Eigen::Vector2d predicted;
    const bool seen = predictor.PredictCentroid(truth, b.radius_mm, &predicted);
    nlohmann::json j = {{"label", b.label},
                        {"dataset", sources[i].dataset},
                        {"color", sources[i].color},
                        {"radius_mm", b.radius_mm},
                        {"pixel", {b.pixel.x(), b.pixel.y()}},
                        {"true_mm", {truth.x(), truth.y(), truth.z()}}};
    j["predicted_px"] = seen ? nlohmann::json{predicted.x(), predicted.y()} : nlohmann::json();
    j["located_mm"] =
        at.ok() ? nlohmann::json{at.p_base.x(), at.p_base.y(), at.p_base.z()} : nlohmann::json();
    j["error_mm"] = at.ok() ? nlohmann::json((at.p_base - truth).norm()) : nlohmann::json();
    j["reason"] = at.reason;
    balls_json.push_back(j);
  }
  // The inner corners through the result: row-major (Board::CornerIndex), null where a corner
  // has no projection.
  const Eigen::Isometry3d camera_T_board = result.base_T_camera.inverse() * result.base_T_board;
  nlohmann::json corners = nlohmann::json::array();
  for (int id = 0; id < result.board.NumInnerCorners(); ++id) {
    Eigen::Vector2d px;
    const bool ok =
        predictor.camera().Project(camera_T_board * result.board.CornerPoint(id), &px) &&
        px.allFinite();
    corners.push_back(ok ? nlohmann::json{px.x(), px.y()} : nlohmann::json());
  }
  return {{"definition",
           "balls resting on the board: detected centroid -> centre in the base frame, error = "
           "|located - known| [mm]; the balls are those the refinement was fitted to (no "
           "hold-out)"},
          {"image_size", {result.camera.width(), result.camera.height()}},
          {"board_inner_cols", result.board.InnerCols()},
          {"board_inner_rows", result.board.InnerRows()},
          {"board_corners_px", corners},
          {"steps", steps_json},
          {"balls", balls_json}};
}

void Run(const RegisterArgs& a, const CommandContext& ctx) {
  // The outputs first: a name that cannot be written is refused before any work.
  OutputTransaction::CheckTarget(a.out, "--out");
  if (!a.report.empty()) OutputTransaction::CheckTarget(a.report, "--report");
  std::string why;
  if (!a.gate.IsValid(&why)) throw Error("registration gate: " + why);
  if (a.refine && a.balls.empty())
    throw Error("--refine needs --balls: board corners alone do not determine the intrinsics");
  if (!a.calibration_report.empty() && !a.refine)
    throw Error("--calibration-report is the intrinsics prior of --refine; add --refine");
  cell::WorkCell cell = cell::LoadWorkCell(a.cell);
  cell.camera = camera::ReadCameraFile(a.camera);
  std::optional<Eigen::MatrixXd> prior;
  if (!a.calibration_report.empty())
    prior = ReadIntrinsicsCovariance(a.calibration_report, cell.camera);
  cell.radial_correction = camera::RadialCorrection();
  const datasets::Dataset dataset = datasets::OpenDataset(a.board_images, cell.board);
  nlohmann::json report;
  report["format"] = kReportFormat;
  report["version"] = kReportVersion;
  report["pickplace_version"] = kVersion;
  report["camera_file"] = a.camera;
  report["camera_model"] = cell.camera.model_name();
  report["board_images_dir"] = a.board_images;
  report["board"] = cell.board.ToString();
  report["cell_file"] = a.out;
  nlohmann::json images = nlohmann::json::array();
  std::string no_board;
  const std::vector<calib::CalibrationView> views =
      DetectBoardViews(dataset, cell.camera, a.threads, &images, &no_board);
  report["images"] = images;
  if (views.empty()) {  // an expected failure: exit 3 with the reason
    report["registration"] = {{"termination", "no board"}, {"message", no_board}};
    WriteReportOnly(a, report);
    NoResult(ctx, no_board);
    return;
  }

  calib::RegistrationSummary reg;
  const auto base_T_camera =
      calib::RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &reg);
  spdlog::info("register: {}", reg.BriefReport());
  report["registration"] = {
      {"termination", std::string(calib::RegistrationTerminationName(reg.termination))},
      {"message", reg.message},
      {"rms_px", reg.rms_px},
      {"corner_sigma_px", reg.corner_sigma_px},
      {"corners_used", reg.corners_used},
      {"corners_rejected", reg.corners_rejected},
      {"time_s", reg.time_s}};
  if (!base_T_camera) {
    WriteReportOnly(a, report);
    NoResult(ctx, reg.BriefReport());
    return;
  }
  cell.base_T_camera = *base_T_camera;
  report["registration"]["base_T_camera"] = PoseJson(reg.base_T_camera);
  // The quality gate: a registration that fails it is reported but neither written nor refined.
  if (const std::optional<std::string> unusable =
          calib::CheckRegistration(reg, cell, a.gate.registration)) {
    report["quality_gate"] = GateJson(a.gate, unusable);
    report["cell_file"] = nullptr;
    WriteReportOnly(a, report);
    if (ctx.global->json) PrintJson(report);
    NoResult(ctx, fmt::format("registration not usable: {} (cell not written)", *unusable));
    return;
  }
  report["registration"]["covariance"] = {
      {"definition", "[log(R_est R_true^T) rad; t_est - t_true mm], base frame"},
      {"matrix", MatrixJson(reg.covariance)}};
  std::string brief = reg.BriefReport();
  const cell::WorkCell registered = cell;
  std::vector<calib::BallObservation> known_balls;
  std::vector<KnownBallSource> known_sources;
  std::optional<cell::WorkCell> refined_without_correction;

  if (a.refine) {
    calib::JointRefinementData data;
    data.board_views = views;
    data.intrinsics_covariance = prior;
    if (!prior)
      spdlog::warn(
          "register: no --calibration-report: the intrinsics are refined without a prior "
          "(only {} held fixed)",
          fmt::join(calib::JointRefinementOptions{}.fixed_parameters, ", "));
    vision::BallDetector detector(vision::LoadColorClasses(a.colors));
    vision::BallDetectorOptions held_options;
    held_options.max_radius_ratio = kHeldBallMaxRadiusRatio;
    held_options.max_radius_mm *= kHeldBallMaxRadiusRatio;
    vision::BallDetector held_detector(vision::LoadColorClasses(a.colors), held_options);
    nlohmann::json ball_report = nlohmann::json::array();
    for (const std::string& dir : a.balls) {
      const std::vector<calib::BallObservation> balls =
          DetectKnownBalls(dir, cell, detector, held_detector, &ball_report, &known_sources);
      data.balls.insert(data.balls.end(), balls.begin(), balls.end());
    }
    known_balls = data.balls;
    report["balls"] = ball_report;
    if (data.balls.empty())
      throw Error("--balls: no usable ball (on the board or in the gripper) in any dataset");
    calib::JointRefinementOptions options;
    options.refine_base_T_board = a.refine_board;
    options.estimate_radial_correction = !a.no_correction;
    calib::JointRefinementSummary js;
    const std::optional<cell::WorkCell> refined = calib::RefineJointly(cell, data, options, &js);
    spdlog::info("register: {}", js.BriefReport());
    report["joint_refinement"] = {
        {"termination", std::string(calib::JointRefinementTerminationName(js.termination))},
        {"message", js.message},
        {"corners", js.corners},
        {"balls", js.balls},
        {"initial_ball_rms_px", js.initial_ball_rms_px},
        {"ball_rms_px", js.ball_rms_px},
        {"corner_rms_px", js.corner_rms_px},
        {"time_s", js.time_s}};
    if (!refined) {
      WriteReportOnly(a, report);
      NoResult(ctx, js.BriefReport());
      return;
    }
    if (const std::optional<std::string> unusable = calib::CheckRefinement(js, *refined, a.gate)) {
      report["quality_gate"] = GateJson(a.gate, unusable);
      report["cell_file"] = nullptr;
      WriteReportOnly(a, report);
      if (ctx.global->json) PrintJson(report);
      NoResult(ctx, fmt::format("refinement not usable: {} (cell not written)", *unusable));
      return;
    }
    if (options.estimate_radial_correction) {
      // For the correction-steps table: the same refinement without the radial correction.
      calib::JointRefinementOptions plain = options;
      plain.estimate_radial_correction = false;
      calib::JointRefinementSummary plain_summary;
      refined_without_correction = calib::RefineJointly(cell, data, plain, &plain_summary);
      spdlog::debug("register: without the radial correction: {}", plain_summary.BriefReport());
    }
    cell = *refined;
    report["joint_refinement"]["base_T_camera"] = PoseJson(cell.base_T_camera);
    report["joint_refinement"]["radial_correction_coefficients_px"] =
        VectorJson(cell.radial_correction.coefficients_px());
    report["joint_refinement"]["radial_correction_max_radius_px"] =
        cell.radial_correction.max_radius_px();
    report["joint_refinement"]["radial_correction_centre_px"] = {
        cell.radial_correction.centre_px().x(), cell.radial_correction.centre_px().y()};
    if (!cell.radial_correction.empty()) {
      nlohmann::json curve = nlohmann::json::array();  // [r_px, delta_px]
      for (int i = 0; i <= kCorrectionCurveSamples; ++i) {
        const double r = cell.radial_correction.max_radius_px() * i / kCorrectionCurveSamples;
        curve.push_back({r, cell.radial_correction.Delta(r)});
      }
      report["joint_refinement"]["radial_correction_curve"] = curve;
    }
    report["joint_refinement"]["radial_correction"] = cell.radial_correction.ToString();
    nlohmann::json sig = nlohmann::json::object();
    for (size_t i = 0; i < js.param_names.size(); ++i) sig[js.param_names[i]] = js.param_sigmas[i];
    report["joint_refinement"]["parameter_sigmas"] = sig;
    nlohmann::json solves = nlohmann::json::array();
    for (const calib::JointRefinementSolve& solve : js.solve_costs)
      solves.push_back({{"robust", solve.robust},
                        {"initial_cost", solve.initial_cost},
                        {"final_cost", solve.final_cost},
                        {"iterations", solve.iterations}});
    report["joint_refinement"]["solves"] = solves;
    if (prior) {
      // How far the refinement moved each intrinsic, in the calibration's sigmas.
      nlohmann::json shift = nlohmann::json::object();
      const Eigen::VectorXd before = camera::ReadCameraFile(a.camera).params();
      for (int i = 0; i < cell.camera.num_params(); ++i) {
        const double var = (*prior)(i, i);
        shift[cell.camera.ParamName(i)] =
            var > 0.0 ? nlohmann::json((cell.camera.params()[i] - before[i]) / std::sqrt(var))
                      : nlohmann::json();  // held fixed
      }
      report["joint_refinement"]["intrinsics_prior"] = a.calibration_report;
      report["joint_refinement"]["intrinsics_shift_sigmas"] = shift;
    }
    brief += "\n" + js.BriefReport();
    calib::LocalizationOptions no_height;
    no_height.height_compensation = false;
    no_height.silhouette_correction = false;
    no_height.radial_correction = false;
    calib::LocalizationOptions height = no_height;
    height.height_compensation = true;
    calib::LocalizationOptions silhouette = height;
    silhouette.silhouette_correction = true;
    const calib::LocalizationOptions full;
    std::vector<LocalizationStep> steps = {
        {"registration, no height compensation", &registered, no_height},
        {"+ height compensation", &registered, height},
        {"+ silhouette correction", &registered, silhouette}};
    if (refined_without_correction) {
      steps.push_back({"+ joint refinement", &*refined_without_correction, full});
      steps.push_back({"+ radial correction", &cell, full});
    } else {
      steps.push_back({"+ joint refinement", &cell, full});
    }
    report["localization"] = LocalizationJson(steps, known_balls, known_sources);
  }
  report["quality_gate"] = GateJson(a.gate, std::nullopt);
  OutputTransaction out;
  out.Stage(a.out, cell::WorkCellToYaml(cell, a.out));
  if (!a.report.empty()) out.Stage(a.report, report.dump(2) + "\n");
  out.Commit();
  if (ctx.global->json) {
    PrintJson(report);
  } else {
    fmt::print("{}\nwrote {}{}\n", brief, a.out, a.report.empty() ? "" : ", " + a.report);
  }
}

}  // namespace

void RegisterRegisterCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<RegisterArgs>();
  CLI::App* cmd = app.add_subcommand(
      "register", "Camera-to-base registration from board images (and the joint refinement)");
  cmd->add_option("--camera", args->camera, "Camera file (from pickplace calibrate)")->required();
  cmd->add_option("--board-images", args->board_images,
                  "Folder of the fixed camera's images of the board at its place in the cell")
      ->required();
  cmd->add_option("--cell", args->cell, "Work cell to start from (default: the built-in lab cell)");
  cmd->add_option("--balls", args->balls,
                  "Datasets of balls at known positions (grid, gripper) for --refine; repeatable");
  cmd->add_option("--colors", args->colors,
                  "Colour classes for the ball detector (default: built-in colors.yaml)");
  cmd->add_flag("--refine", args->refine,
                "Jointly refine intrinsics, base_T_camera and a radial correction");
  cmd->add_option("--calibration-report", args->calibration_report,
                  "The camera's calibration report (pickplace calibrate --report): its covariance "
                  "keeps --refine's intrinsics within what the calibration allows");
  cmd->add_flag("--refine-board", args->refine_board,
                "Also refine base_T_board (needs gripper-held balls)");
  cmd->add_flag("--no-correction", args->no_correction, "Refine without the radial correction");
  cmd->add_option("--out", args->out, "Work cell to write (YAML)")->required();
  cmd->add_option("--report", args->report, "Report to write (JSON)");
  cmd->add_option("--max-rms", args->gate.registration.max_rms_px,
                  "Quality gate: largest RMS reprojection error of the board's corners of a "
                  "usable registration or refinement (exit 3 above it, the cell is not written, "
                  "the report says why) [px]")
      ->check(PositiveUpTo(kMaxRmsThresholdPx, "px"))
      ->capture_default_str();
  cmd->add_option("--max-camera-distance", args->gate.registration.max_camera_distance_mm,
                  "Quality gate: farthest a usable camera may be from the board's centre [mm]")
      ->check(PositiveUpTo(kMaxCameraDistanceBoundMm, "mm"))
      ->capture_default_str();
  cmd->add_option("--max-ball-rms", args->gate.max_ball_rms_px,
                  "Quality gate: largest RMS error of the known balls' centroids after --refine "
                  "[px]")
      ->check(PositiveUpTo(kMaxRmsThresholdPx, "px"))
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Detection threads")
      ->check(InRange(1, kMaxThreads))
      ->capture_default_str();
  cmd->callback([args, ctx] { Run(*args, ctx); });
}

}  // namespace pickplace::app
