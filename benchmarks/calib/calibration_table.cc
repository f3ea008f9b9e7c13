// The calibration's accuracy and speed table, in one run (markdown on stdout, progress on stderr):
//   1. corner accuracy against the twin's truth (sharp and default images) per refinement method;
//   2. calibration accuracy on the twin: 30 views, 0.3 px corner noise, many seeds, every model:
//      true projection error and the honesty of the reported uncertainty;
//   3. the real lab set against MATLAB (skipped without ../shared/datasets): corners, the mean
//      error of every model on MATLAB's corners and ours, and the odd/even cross-validation;
//   4. speed against cv::fisheye::calibrate on the same corners at 25 and 100 images.
// Usage: calibration_table [--seeds N] [--views N] [--runs N] [--only corners|twin|real|speed]
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>

#include "calibration_benchmark_support.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/calib/cross_validation.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/core/logging.h"
#include "pickplace/core/statistics.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/ground_truth.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

struct Args {
  int seeds = 50;         // twin calibration seeds per model
  int views = 30;         // views per twin calibration
  int corner_views = 20;  // rendered views per corner-accuracy row
  int runs = 5;           // timing repetitions (median)
  double noise_px = 0.3;
  std::string only;  // run one section: corners, twin, real or speed (empty: all)
};

double Rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / v.size());
}

// The lab lens in each model (as in tests/calib/calibration_test.cc).
camera::Camera LabCamera(camera::CameraModelType type) {
  Eigen::VectorXd p;
  switch (type) {
    case camera::CameraModelType::kKannalaBrandt4:
      return bench::LabKb4Camera();
    case camera::CameraModelType::kScaramuzza:
      p.resize(9);
      p << 880.2157, -6.7739e-4, 2.6109e-7, -8.4669e-10, 475.75, 303.84, 1.0, 0.0, 0.0;
      break;
    case camera::CameraModelType::kPinholeRadtan:
      p.resize(9);
      p << 880.0, 880.5, 479.0, 304.0, -0.55, 0.37, -7e-4, -7e-4, -0.19;
      break;
  }
  return camera::Camera(type, bench::kWidth, bench::kHeight, p);
}

// ---- 1. corner accuracy ----------------------------------------------------------------------

void CornerAccuracy(const Args& a) {
  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  fmt::print("\n## Corner accuracy on the twin ({} views each, error against the true corner)\n\n",
             a.corner_views);
  fmt::print(
      "| images | refinement | corners found / visible | RMS [px] | median [px] | p99 [px] | "
      "detect median [ms] |\n|---|---|---|---|---|---|---|\n");
  for (const bool sharp : {true, false}) {
    const sim::RenderOptions render = sharp ? sim::RenderOptions::Sharp() : sim::RenderOptions{};
    std::vector<sim::SyntheticImage> shots;
    for (int v = 0; v < a.corner_views; ++v) {
      const uint64_t seed = 500 + v;
      shots.push_back(twin.Render(sim::SampleCalibrationView(twin, {}, seed, v), render, seed));
    }
    for (CornerRefinementMethod m :
         {CornerRefinementMethod::kSaddleModel, CornerRefinementMethod::kPointSymmetry,
          CornerRefinementMethod::kOpenCvCornerSubPix}) {
      CheckerboardDetectorOptions o;
      o.refinement.method = m;
      const CheckerboardDetector detector(twin.cell().board, o);
      std::vector<double> errors, times;
      int visible = 0, found = 0;
      for (const sim::SyntheticImage& shot : shots) {
        const CornerDetection d = detector.Detect(shot.image);
        times.push_back(1e3 * d.detect_time_s);
        for (const datasets::CornerTruth& t : shot.truth.corners) visible += t.visible ? 1 : 0;
        for (const CornerObservation& c : d.corners) {
          // Nearest true corner (relative labels are a placement, not the truth).
          double best = std::numeric_limits<double>::infinity();
          bool vis = false;
          for (const datasets::CornerTruth& t : shot.truth.corners) {
            if (!t.in_image) continue;
            const double e = (t.pixel - c.pixel).norm();
            if (e < best) {
              best = e;
              vis = t.visible;
            }
          }
          if (!vis) continue;
          ++found;
          errors.push_back(best);
        }
      }
      fmt::print("| {} | {} | {} / {} | {:.4f} | {:.4f} | {:.4f} | {:.1f} |\n",
                 sharp ? "sharp, noise-free" : "default noise and blur",
                 CornerRefinementMethodName(m), found, visible, Rms(errors), Median(errors),
                 Percentile(errors, 0.99), Median(times));
    }
  }
}

// ---- 2. twin calibration accuracy ------------------------------------------------------------

void TwinCalibration(const Args& a) {
  fmt::print("\n## Calibration on the twin ({} views, {} px corner noise, {} seeds per model)\n\n",
             a.views, a.noise_px, a.seeds);
  fmt::print(
      "Views: sim::SampleCalibrationView's defaults, view v of a set aimed at point v of its "
      "low-discrepancy sequence. True projection error: the calibrated model against the true "
      "lens on a 16x12 grid of cell centres, those where the true lens has a ray (its valid "
      "field of view, where its radial map still increases), frames aligned by the best "
      "rotation over the board region (what any comparison of two calibrations can see); `raw` "
      "without it. Predicted: sqrt(mean trace) of the reported projection covariance, the RMS "
      "the error should have. Twin odd/even: the cross-validation of each set's halves (no model "
      "error here, so it tests the combined uncertainty).\n\n");
  fmt::print(
      "| model | proj. error RMS, image [px] | board region [px] | raw [px] | predicted RMS [px] "
      "| params within 2 sigma | mean Mahalanobis^2 / dof | odd/even max ratio, median | "
      "odd/even consistent | grid cells compared | corners per view (median, p10) | solve "
      "median [ms] |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (camera::CameraModelType type : camera::AllCameraModelTypes()) {
    const camera::Camera truth = LabCamera(type);
    const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load(),
                         datasets::TrueLens(truth));
    std::vector<double> image_err2, region_err2, raw_err2, predicted2, solve_ms, maha_ratio;
    std::vector<double> xval_max_ratio, corners_per_view;
    int within = 0, total = 0, consistent = 0, cells = 0, cells_missing = 0, solved = 0;
    for (int s = 0; s < a.seeds; ++s) {
      std::mt19937_64 rng(1000 + s);
      std::normal_distribution<double> noise(0.0, a.noise_px);
      std::vector<CalibrationView> views;
      for (int v = 0; v < a.views; ++v) {
        const sim::Scene scene = sim::SampleCalibrationView(twin, {}, 100000 * (s + 1) + v, v);
        const datasets::ImageTruth t = sim::ComputeTruth(scene, twin.lens());
        CalibrationView view{fmt::format("s{}v{}", s, v), {}};
        for (int id = 0; id < static_cast<int>(t.corners.size()); ++id) {
          if (!t.corners[id].visible) continue;
          view.corners.push_back(
              {id, t.corners[id].pixel + Eigen::Vector2d(noise(rng), noise(rng))});
        }
        corners_per_view.push_back(static_cast<double>(view.corners.size()));
        views.push_back(std::move(view));
      }
      CalibrationOptions o;
      o.model = type;
      CalibrationSummary sum;
      const std::optional<camera::Camera> cam =
          Calibrate(twin.cell().board, bench::kWidth, bench::kHeight, views, o, &sum);
      if (!cam || !sum.uncertainty) {
        spdlog::warn("twin {} seed {}: {}", camera::CameraModelName(type), s, sum.BriefReport());
        continue;
      }
      ++solved;
      solve_ms.push_back(1e3 * sum.solve_time_s);
      const ProjectionUncertainty& u = *sum.uncertainty;
      const ProjectionDifference d =
          CompareCameras(truth, *cam, u.cols, u.rows, &u.in_board_region);
      const ProjectionDifference raw = CompareCameras(truth, *cam, u.cols, u.rows, nullptr, false);
      double e_img = 0, e_reg = 0, e_raw = 0, predicted = 0;
      int n_img = 0, n_reg = 0;
      for (size_t k = 0; k < d.difference_px.size(); ++k) {
        Eigen::Vector3d ray;
        if (!truth.Unproject(d.pixels[k], &ray)) continue;  // outside the lens's field of view
        ++cells;
        // A pixel the true lens sees but the calibrated model has no ray for is a failure of
        // the model there: counted, not averaged.
        if (std::isnan(d.difference_px[k]) || std::isnan(u.sigma_px[k])) {
          ++cells_missing;
          continue;
        }
        e_img += d.difference_px[k] * d.difference_px[k];
        e_raw += raw.difference_px[k] * raw.difference_px[k];
        predicted += u.covariance_px2[k].trace();
        ++n_img;
        if (u.in_board_region[k]) {
          e_reg += d.difference_px[k] * d.difference_px[k];
          ++n_reg;
        }
      }
      image_err2.push_back(e_img / n_img);
      raw_err2.push_back(e_raw / n_img);
      region_err2.push_back(n_reg > 0 ? e_reg / n_reg : 0.0);
      predicted2.push_back(predicted / n_img);
      std::vector<int> free;
      for (int i = 0; i < sum.params.size(); ++i) {
        if (sum.param_sigmas(i) == 0.0) continue;
        free.push_back(i);
        ++total;
        within += std::abs(sum.params(i) - truth.params()(i)) <= 2.0 * sum.param_sigmas(i) ? 1 : 0;
      }
      Eigen::MatrixXd C(free.size(), free.size());
      Eigen::VectorXd e(free.size());
      for (size_t i = 0; i < free.size(); ++i) {
        e(i) = sum.params(free[i]) - truth.params()(free[i]);
        for (size_t j = 0; j < free.size(); ++j) C(i, j) = sum.param_covariance(free[i], free[j]);
      }
      maha_ratio.push_back(e.dot(C.ldlt().solve(e)) / free.size());
      const CrossValidationResult x =
          CrossValidate(twin.cell().board, bench::kWidth, bench::kHeight, views, o);
      if (x.difference) {
        xval_max_ratio.push_back(x.max_ratio_region);
        consistent += x.consistent ? 1 : 0;
      }
    }
    auto root_mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (double x : v) s += x;
      return v.empty() ? 0.0 : std::sqrt(s / v.size());
    };
    double maha = 0.0;
    for (double m : maha_ratio) maha += m;
    fmt::print(
        "| {} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.1f}% ({}/{}) | {:.2f} | {:.2f} | {}/{} | "
        "{:.1f} / 192, {} without a ray | {:.0f}, {:.0f} | {:.1f} |\n",
        camera::CameraModelName(type), root_mean(image_err2), root_mean(region_err2),
        root_mean(raw_err2), root_mean(predicted2), 100.0 * within / std::max(total, 1), within,
        total, maha / std::max<size_t>(maha_ratio.size(), 1), Median(xval_max_ratio), consistent,
        xval_max_ratio.size(), static_cast<double>(cells) / std::max(solved, 1), cells_missing,
        Median(corners_per_view), Percentile(corners_per_view, 0.1), Median(solve_ms));
  }
}

// ---- 3. the real lab set ---------------------------------------------------------------------

void RealSet(const Args& a) {
  const std::optional<std::filesystem::path> data = pickplace::testing::RealDataDir();
  if (!data) {
    fmt::print("\n## Real lab set: skipped (no real datasets; set PICKPLACE_REAL_DATA)\n");
    return;
  }
  const std::filesystem::path dir = *data / "rbe3001-2021-a";
  std::ifstream in(dir / "matlab_session.json");
  if (!in) {
    fmt::print("\n## Real lab set: skipped ({} absent)\n", dir.string());
    return;
  }
  const nlohmann::json session = nlohmann::json::parse(in);
  const cell::Board board = cell::Board::Parse("7x10@25mm");
  constexpr int kMatlabRowOffset = 2;  // MATLAB's 4x9 grid is our rows 2..5
  struct CornerSets {
    std::vector<CalibrationView> matlab, ours_matlab_ids, ours_all;
  } sets;
  std::vector<double> distances, times;
  int min_corners = 1 << 30, total_corners = 0;
  const CheckerboardDetector detector(board);
  for (const nlohmann::json& image : session["images"]) {
    const std::string file = image["file"];
    const CornerDetection d = detector.Detect(cv::imread((dir / "images" / file).string()));
    times.push_back(1e3 * d.detect_time_s);
    min_corners = std::min(min_corners, static_cast<int>(d.corners.size()));
    total_corners += static_cast<int>(d.corners.size());
    std::map<int, Eigen::Vector2d> ours;
    for (const CornerObservation& c : d.corners) ours[c.id] = c.pixel;
    CalibrationView m{file, {}}, om{file, {}};
    const nlohmann::json& world = session["world_points"];
    for (size_t k = 0; k < world.size(); ++k) {
      const int id = board.CornerIndex(
          static_cast<int>(std::lround(world[k][0].get<double>() / board.square_mm)),
          static_cast<int>(std::lround(world[k][1].get<double>() / board.square_mm)) +
              kMatlabRowOffset);
      const Eigen::Vector2d px(image["image_points"][k][0].get<double>() - 1.0,
                               image["image_points"][k][1].get<double>() - 1.0);
      m.corners.push_back({id, px});
      if (const auto it = ours.find(id); it != ours.end()) {
        om.corners.push_back({id, it->second});
        distances.push_back((it->second - px).norm());
      }
    }
    sets.matlab.push_back(m);
    sets.ours_matlab_ids.push_back(om);
    sets.ours_all.push_back({file, d.corners});
  }
  const int n = static_cast<int>(sets.ours_all.size());
  fmt::print("\n## Real lab set rbe3001-2021-a (the {} images MATLAB used)\n\n", n);
  fmt::print(
      "Corners: found in {}/{} images, {} to {:.1f} per image (MATLAB: 36), median distance "
      "to MATLAB's points {:.4f} px (p90 {:.4f}), detection median {:.1f} ms per image.\n\n",
      n, n, min_corners, static_cast<double>(total_corners) / n, Median(distances),
      Percentile(distances, 0.9), Median(times));
  fmt::print(
      "Mean error (MATLAB's definition, mean corner error norm) / RMS, after outlier "
      "rejection (corners dropped in brackets). MATLAB: 0.1630 px on its corners.\n\n");
  fmt::print(
      "| model | MATLAB's corners | ours, MATLAB's corner ids | ours, all corners | ours, "
      "all, board warp |\n|---|---|---|---|---|\n");
  for (camera::CameraModelType type : camera::AllCameraModelTypes()) {
    std::string row = fmt::format("| {} |", camera::CameraModelName(type));
    for (int k = 0; k < 4; ++k) {
      const std::vector<CalibrationView>& views = k == 0   ? sets.matlab
                                                  : k == 1 ? sets.ours_matlab_ids
                                                           : sets.ours_all;
      CalibrationOptions o;
      o.model = type;
      o.estimate_board_warp = k == 3;
      CalibrationSummary s;
      const bool ok = Calibrate(board, bench::kWidth, bench::kHeight, views, o, &s).has_value();
      row +=
          ok ? fmt::format(" {:.4f} / {:.4f} ({}) |", s.mean_error_px, s.rms_px, s.corners_rejected)
             : fmt::format(" failed: {} |", s.message);
    }
    fmt::print("{}\n", row);
  }
  fmt::print(
      "\nCross-validation (odd/even images, all our corners): difference after the best "
      "rotation, against the combined uncertainty of the two halves, over the board region.\n\n");
  fmt::print(
      "| model | diff RMS [px] | diff max [px] | max diff / combined sigma | median ratio | "
      "within 2 sigma |\n|---|---|---|---|---|---|\n");
  for (camera::CameraModelType type : camera::AllCameraModelTypes()) {
    CalibrationOptions o;
    o.model = type;
    const CrossValidationResult x =
        CrossValidate(board, bench::kWidth, bench::kHeight, sets.ours_all, o);
    if (!x.difference) {
      fmt::print("| {} | failed | | | | |\n", camera::CameraModelName(type));
      continue;
    }
    fmt::print("| {} | {:.4f} | {:.4f} | {:.2f} | {:.2f} | {} |\n", camera::CameraModelName(type),
               x.difference->rms_region_px, x.difference->max_region_px, x.max_ratio_region,
               x.median_ratio_region, x.consistent ? "yes" : "no");
  }
  (void)a;
}

// ---- 4. speed against OpenCV -----------------------------------------------------------------

void Speed(const Args& a) {
  fmt::print(
      "\n## Speed against cv::fisheye::calibrate (KB4, same synthetic corners, 0.2 px "
      "noise, one thread, median of {} runs)\n\n",
      a.runs);
  fmt::print(
      "| images | corners | ours [ms] | ours RMS [px] | OpenCV [ms] | OpenCV RMS [px] | "
      "speed-up |\n|---|---|---|---|---|---|---|\n");
  const cell::Board board;
  // Random view sets until OpenCV runs on one (it asserts in InitExtrinsics on some sets even
  // though every view passes alone); the failures are part of the result.
  constexpr int kMaxSets = 8;
  for (const int n : {25, 100}) {
    bench::SyntheticViewOptions vo;
    vo.views = n;
    std::vector<CalibrationView> views;
    bench::OpenCvResult first;
    int failed_sets = 0;
    for (int set = 0; set < kMaxSets; ++set) {
      views = bench::SyntheticViews(bench::LabKb4Camera(), board, vo, 11 + set);
      first = bench::OpenCvFisheyeCalibrate(board, views);
      if (first.ok) break;
      ++failed_sets;
    }
    int corners = 0;
    for (const CalibrationView& v : views) corners += static_cast<int>(v.corners.size());
    std::vector<double> ours, theirs = {1e3 * first.time_s};
    CalibrationSummary s;
    bench::OpenCvResult r = first;
    for (int k = 0; k < a.runs; ++k) {
      const Stopwatch w;
      Calibrate(board, bench::kWidth, bench::kHeight, views, bench::ComparableOptions(), &s);
      ours.push_back(1e3 * w.ElapsedSeconds());
      if (first.ok && k + 1 < a.runs) {
        r = bench::OpenCvFisheyeCalibrate(board, views);
        theirs.push_back(1e3 * r.time_s);
      }
    }
    const std::string failures =
        failed_sets > 0 ? fmt::format(" (OpenCV failed on {} earlier random sets)", failed_sets)
                        : "";
    if (!first.ok) {
      fmt::print("| {} | {} | {:.1f} | {:.4f} | failed on {} sets: {} | | |\n", n, corners,
                 Median(ours), s.rms_px, kMaxSets, first.error);
      continue;
    }
    fmt::print("| {} | {} | {:.1f} | {:.4f} | {:.1f} | {:.4f} | {:.1f}x{} |\n", n, corners,
               Median(ours), s.rms_px, Median(theirs), r.rms_px, Median(theirs) / Median(ours),
               failures);
  }
  // Boards all over the image, as a calibration should have them.
  bench::SyntheticViewOptions wide;
  wide.aim_fraction = 0.9;
  const std::vector<CalibrationView> views =
      bench::SyntheticViews(bench::LabKb4Camera(), board, wide, 12);
  const bench::OpenCvResult r = bench::OpenCvFisheyeCalibrate(board, views);
  CalibrationSummary s;
  const bool ok =
      Calibrate(board, bench::kWidth, bench::kHeight, views, bench::ComparableOptions(), &s)
          .has_value();
  fmt::print(
      "\nBoards aimed over 90% of the image (25 views): ours {} (RMS {:.4f} px); OpenCV {}.\n",
      ok ? "converged" : "failed", s.rms_px,
      r.ok ? fmt::format("converged (RMS {:.4f} px)", r.rms_px) : "failed: " + r.error);
}

int Main(int argc, char** argv) {
  ConfigureLogging(false);
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw Error(fmt::format("{} needs a value", arg));
      return std::stoi(argv[++i]);
    };
    if (arg == "--seeds") {
      a.seeds = value();
    } else if (arg == "--views") {
      a.views = value();
    } else if (arg == "--runs") {
      a.runs = value();
    } else if (arg == "--only") {
      if (i + 1 >= argc) throw Error("--only needs a value");
      a.only = argv[++i];
      if (a.only != "corners" && a.only != "twin" && a.only != "real" && a.only != "speed") {
        throw Error(
            fmt::format("--only: unknown section '{}' (corners, twin, real, speed)", a.only));
      }
    } else {
      throw Error(
          fmt::format("unknown argument '{}' (usage: calibration_table [--seeds N] "
                      "[--views N] [--runs N] [--only SECTION])",
                      arg));
    }
  }
  auto run = [&a](const char* section) { return a.only.empty() || a.only == section; };
  fmt::print("# Calibration: accuracy and speed\n");
  if (run("corners")) {
    spdlog::info("corner accuracy ...");
    CornerAccuracy(a);
  }
  if (run("twin")) {
    spdlog::info("twin calibration ...");
    TwinCalibration(a);
  }
  if (run("real")) {
    spdlog::info("real set ...");
    RealSet(a);
  }
  if (run("speed")) {
    spdlog::info("speed ...");
    Speed(a);
  }
  return 0;
}

}  // namespace
}  // namespace pickplace::calib

int main(int argc, char** argv) {
  try {
    return pickplace::calib::Main(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "calibration_table: error: {}\n", e.what());
    return 1;
  }
}
