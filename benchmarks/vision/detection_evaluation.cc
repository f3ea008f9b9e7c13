// Detection accuracy on the twin (issue 5's goals): renders seeded ball scenes (4-16 balls of the
// six colours, light 50%-150%, warm and cool tints, sensor noise, touching balls, the gripper
// over a ball, sorted balls off the board), detects with the work cell's board region, and
// prints recall, precision, colour and region errors and the centre error against the true
// silhouette centre; then the bias between the silhouette centre and the projection of the
// ball's centre over the image.
//   detection_evaluation [--scenes 200] [--seed 20261213] [--no-region] [--verbose]
//                        [--write DIR] [--hsv-stats] [--no-chroma]
//   detection_evaluation --real-images DIR [--no-chroma]
// Scene i uses seed + i, so `--seed S+i --scenes 1` replays one scene.
#include <fmt/format.h>
#include "pickplace/core/logging.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "detection_scoring.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/vision/ball_detector.h"

namespace pickplace::vision {
namespace {

// Scene sizes of the goal: 4 to 16 balls.
constexpr int kMinBalls = 4;
constexpr int kMaxBalls = 16;
// Bias table: rings of distance from the principal point [px].
constexpr double kRingWidthPx = 100.0;
constexpr int kRings = 6;
// Off-board balls this close beyond the printed sheet's edge are counted apart [mm].
constexpr double kNearEdgeMm = 10.0;

struct BiasRing {
  int n = 0;
  double sum_magnitude = 0.0;
  double max_magnitude = 0.0;
  double sum_radial = 0.0;  // along the direction away from the principal point
};

// Pixels within this fraction of a ball's image radius sample its colour; pixels beyond
// kBackgroundFraction radii of every ball sample the background.
constexpr double kInsideFraction = 0.9;
constexpr double kBackgroundFraction = 1.5;
constexpr int kBackgroundStride = 3;

void CollectHsv(const sim::SyntheticImage& shot, const std::array<double, 3>& gains,
                const BoardRegion& region,
                std::map<std::string, std::vector<std::array<double, 3>>>* samples) {
  auto hsv = [&](int x, int y) {
    const cv::Vec3b bgr = shot.image.at<cv::Vec3b>(y, x);
    return RgbToHsv(std::min(255.0, std::round(bgr[2] * gains[2])) / 255.0,
                    std::min(255.0, std::round(bgr[1] * gains[1])) / 255.0,
                    std::min(255.0, std::round(bgr[0] * gains[0])) / 255.0);
  };
  std::vector<double> radii;
  for (const datasets::BallTruth& b : shot.truth.balls) {
    radii.push_back(region.ExpectedRadiusPx(b.center_px, b.radius_mm).value_or(30.0));
  }
  for (int y = 0; y < shot.image.rows; ++y) {
    for (int x = 0; x < shot.image.cols; ++x) {
      int inside = -1;
      bool near = false;
      for (size_t i = 0; i < shot.truth.balls.size(); ++i) {
        const double d = (shot.truth.balls[i].silhouette_px - Eigen::Vector2d(x, y)).norm();
        if (d < kInsideFraction * radii[i] && shot.truth.balls[i].visible_fraction > 0.999) {
          inside = static_cast<int>(i);
        }
        near = near || d < kBackgroundFraction * radii[i];
      }
      if (inside >= 0) {
        (*samples)[shot.truth.balls[inside].color].push_back(hsv(x, y));
      } else if (!near && x % kBackgroundStride == 0 && y % kBackgroundStride == 0) {
        (*samples)["(background)"].push_back(hsv(x, y));
      }
    }
  }
}

void PrintHsvStats(const std::map<std::string, std::vector<std::array<double, 3>>>& samples) {
  fmt::print("white-balanced HSV of ball pixels (hue deg, saturation, value):\n");
  for (const auto& [name, v] : samples) {
    std::array<std::vector<double>, 3> c;
    for (const auto& s : v) {
      for (int i = 0; i < 3; ++i) c[i].push_back(s[i]);
    }
    // Hue percentiles of red wrap; shift hues above 180 down so they run continuously.
    if (name == "red") {
      for (double& h : c[0]) h = h > 180.0 ? h - 360.0 : h;
    }
    fmt::print(
        "  {:<13} n {:7d}  hue p0.5 {:6.1f} p50 {:6.1f} p99.5 {:6.1f}  sat p0.5 {:.2f} p50 {:.2f}  "
        "val p0.5 {:.2f} p50 {:.2f}\n",
        name, v.size(), testing::Percentile(c[0], 0.005), testing::Percentile(c[0], 0.5),
        testing::Percentile(c[0], 0.995), testing::Percentile(c[1], 0.005),
        testing::Percentile(c[1], 0.5), testing::Percentile(c[2], 0.005),
        testing::Percentile(c[2], 0.5));
  }
  // Background pixels saturated enough to matter, by hue sextant.
  const auto it = samples.find("(background)");
  if (it == samples.end()) return;
  constexpr double kSaturationSteps[] = {0.2, 0.3, 0.4, 0.5};
  for (double smin : kSaturationSteps) {
    std::array<int, 12> bins{};
    for (const auto& s : it->second) {
      if (s[1] >= smin && s[2] >= 0.12) ++bins[static_cast<int>(s[0] / 30.0) % 12];
    }
    fmt::print("  background sat >= {:.1f}, per 30 deg of hue: {}\n", smin, fmt::join(bins, " "));
  }
}

// The colour classes with the chroma check off (for measuring what it should be).
ColorClasses WithoutChroma(const ColorClasses& classes) {
  std::vector<ColorClass> c = classes.classes();
  for (ColorClass& k : c) k.min_chroma = 0.0;
  return ColorClasses(std::move(c), "(no chroma check)");
}

// Per class: the lowest median chroma of found twin balls.
void PrintTwinChroma(const testing::SceneScore& total, const ColorClasses& classes) {
  fmt::print("median chroma of found balls per class (min, p0.5) vs the class's min_chroma:\n");
  for (int k = 0; k < classes.size(); ++k) {
    std::vector<double> v;
    for (size_t i = 0; i < total.chromas.size(); ++i) {
      if (total.chroma_classes[i] == k) v.push_back(total.chromas[i]);
    }
    fmt::print("  {:<8} n {:5d}  min {:.3f}  p0.5 {:.3f}  min_chroma {:.3f}\n", classes[k].name,
               v.size(), testing::Percentile(v, 0.0), testing::Percentile(v, 0.005),
               classes[k].min_chroma.value_or(BallDetectorOptions{}.min_chroma));
  }
}

// The real calibration images (no balls) as RealImagesTest.CalibrationImagesHaveNoBalls sees
// them (board region from the corners, else the lab cell), all of them: every ball detected is
// false. Prints per class how many there are and their highest median chroma, on and off the
// board, with the chroma check off when `no_chroma`.
int RunRealImages(const std::filesystem::path& dir, bool no_chroma) {
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".png") paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  const cell::WorkCell cell = cell::LoadWorkCell("");
  const BoardRegion cell_region = BoardRegion::FromWorkCell(cell);
  const calib::CheckerboardDetector corners(cell.board);
  const ColorClasses builtin = LoadColorClasses("");
  const ColorClasses classes = no_chroma ? WithoutChroma(builtin) : builtin;
  BallDetector detector(classes);
  struct Worst {
    int n = 0;
    double max_chroma = 0.0;
  };
  std::vector<std::array<Worst, 2>> worst(classes.size());  // [class][on board]
  for (const std::filesystem::path& path : paths) {
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image.empty()) throw Error(fmt::format("{}: not a readable image", path.string()));
    std::string why;
    std::optional<BoardRegion> region;
    if (const calib::CornerDetection c = corners.Detect(image); c.ok()) {
      region = BoardRegion::FromCorners(cell.board, c, &why);
    }
    const BallDetectionResult r = detector.Detect(image, region ? &*region : &cell_region);
    for (const DetectedBall& b : r.balls) {
      Worst& w = worst[b.color][b.region == BallRegion::kOnBoard];
      ++w.n;
      w.max_chroma = std::max(w.max_chroma, b.chroma);
    }
  }
  fmt::print("{} real images in {}, chroma check {}: false balls per class (highest chroma)\n",
             paths.size(), dir.string(), no_chroma ? "off" : "on");
  for (int k = 0; k < classes.size(); ++k) {
    fmt::print("  {:<8} on the board {:3d} ({:.3f})  off it {:3d} ({:.3f})  min_chroma {:.3f}\n",
               classes[k].name, worst[k][1].n, worst[k][1].max_chroma, worst[k][0].n,
               worst[k][0].max_chroma,
               builtin[k].min_chroma.value_or(BallDetectorOptions{}.min_chroma));
  }
  return 0;
}

int Run(int argc, char** argv) {
  int scenes = 200;
  uint64_t seed = 20261213;
  bool no_region = false;
  bool verbose = false;
  std::string write_dir;
  bool hsv_stats = false;
  bool no_chroma = false;
  std::string real_images;
  CLI::App app{"Ball detection accuracy on the digital twin"};
  app.add_option("--scenes", scenes, "Number of scenes")->capture_default_str();
  app.add_option("--seed", seed, "First scene seed")->capture_default_str();
  app.add_flag("--no-region", no_region, "Detect without the work cell's board region");
  app.add_flag("--verbose", verbose, "Print every problem");
  app.add_option("--write", write_dir,
                 "Folder for the image and overlay of every scene with a problem or a centre "
                 "error above 1 px");
  app.add_flag("--hsv-stats", hsv_stats,
               "Print white-balanced HSV percentiles of ball pixels per colour and of the "
               "background (for tuning colors.yaml)");
  app.add_flag("--no-chroma", no_chroma,
               "Turn the chroma check off (every class's min_chroma 0), to measure it");
  app.add_option("--real-images", real_images,
                 "Instead of twin scenes: count the false balls in a folder of real images "
                 "without balls (e.g. ../shared/datasets/rbe3001-2021-a/images)");
  CLI11_PARSE(app, argc, argv);
  ConfigureLogging(verbose);
  if (!real_images.empty()) return RunRealImages(real_images, no_chroma);

  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  const ColorClasses classes =
      no_chroma ? WithoutChroma(LoadColorClasses("")) : LoadColorClasses("");
  BallDetector detector(classes);
  const BoardRegion region = BoardRegion::FromWorkCell(twin.cell());
  // The image point of the optical axis.
  Eigen::Vector2d principal;
  twin.lens().Project(Eigen::Vector3d::UnitZ(), &principal);
  testing::SceneScore total;
  std::vector<double> times_ms;
  std::array<BiasRing, kRings> rings{};
  int on_board_required = 0;
  // Off-board balls whose centre lies within kNearEdgeMm beyond the printed sheet's edge.
  int off_board_near_edge = 0;
  const cell::Board& board = twin.cell().board;
  const Eigen::Isometry3d board_T_base = twin.cell().base_T_board.inverse();
  const double sheet_lo = -board.square_mm - board.margin_mm;
  const Eigen::Vector2d sheet_hi(board.InnerCols() * board.square_mm + board.margin_mm,
                                 board.InnerRows() * board.square_mm + board.margin_mm);
  std::vector<double> truth_check_px;
  std::map<std::string, std::vector<std::array<double, 3>>> hsv_samples;
  Stopwatch watch;
  for (int i = 0; i < scenes; ++i) {
    sim::BallSceneOptions options;
    options.balls = kMinBalls + static_cast<int>((seed + i) % (kMaxBalls - kMinBalls + 1));
    const sim::Scene scene = sim::SampleBallScene(twin, options, seed + i);
    const sim::SyntheticImage shot = twin.Render(scene, sim::RenderOptions{}, seed + i);
    const BallDetectionResult result = detector.Detect(shot.image, no_region ? nullptr : &region);
    times_ms.push_back(1e3 * result.summary.time_s);
    const testing::SceneScore score =
        testing::ScoreDetections(shot.truth, result, classes, fmt::format("scene {}", i));
    if (!write_dir.empty() && (!score.problems.empty() || !score.large_errors.empty())) {
      cv::imwrite(fmt::format("{}/scene_{}.png", write_dir, i), shot.image);
      cv::imwrite(fmt::format("{}/scene_{}_overlay.png", write_dir, i),
                  DrawBallOverlay(shot.image, result, classes));
    }
    if (hsv_stats) {
      CollectHsv(shot, result.summary.white_gains_bgr, region, &hsv_samples);
    }
    if (verbose) {
      // The colour seen at each missed or wrongly named ball's centre, after white balance.
      for (const datasets::BallTruth& b : shot.truth.balls) {
        const cv::Point p(static_cast<int>(b.silhouette_px.x()),
                          static_cast<int>(b.silhouette_px.y()));
        if (!cv::Rect(0, 0, shot.image.cols, shot.image.rows).contains(p)) continue;
        const cv::Vec3b bgr = shot.image.at<cv::Vec3b>(p);
        const auto& g = result.summary.white_gains_bgr;
        const auto [h, sat, v] =
            RgbToHsv(std::min(255.0, bgr[2] * g[2]) / 255.0, std::min(255.0, bgr[1] * g[1]) / 255.0,
                     std::min(255.0, bgr[0] * g[0]) / 255.0);
        fmt::print(
            "  scene {} {} ball ({:.0f}, {:.0f}): bgr ({}, {}, {}) -> hsv ({:.0f}, {:.2f}, "
            "{:.2f})\n",
            i, b.color, b.silhouette_px.x(), b.silhouette_px.y(), bgr[0], bgr[1], bgr[2], h, sat,
            v);
      }
      fmt::print("  scene {}: {}\n", i, result.summary.BriefReport());
    }
    total.Add(score);
    for (const datasets::BallTruth& b : shot.truth.balls) {
      if (b.visible_fraction < testing::kRequiredVisibleFraction) continue;
      on_board_required += b.on_board;
      if (!b.on_board) {
        const Eigen::Vector3d p = board_T_base * b.p_base;
        const double beyond = std::max(
            {sheet_lo - p.x(), sheet_lo - p.y(), p.x() - sheet_hi.x(), p.y() - sheet_hi.y()});
        off_board_near_edge += beyond < kNearEdgeMm;
      }
      if (b.visible_fraction >= testing::kCompleteVisibleFraction) {
        truth_check_px.push_back((b.visible_silhouette_px - b.silhouette_px).norm());
      }
      const Eigen::Vector2d bias = b.silhouette_px - b.center_px;
      const Eigen::Vector2d outward = (b.center_px - principal).normalized();
      const int ring =
          std::min(kRings - 1, static_cast<int>((b.center_px - principal).norm() / kRingWidthPx));
      rings[ring].n += 1;
      rings[ring].sum_magnitude += bias.norm();
      rings[ring].max_magnitude = std::max(rings[ring].max_magnitude, bias.norm());
      rings[ring].sum_radial += bias.dot(outward);
    }
  }
  const double wall_s = watch.ElapsedSeconds();
  if (hsv_stats) PrintHsvStats(hsv_samples);
  if (verbose) {
    for (const std::string& p : total.problems) fmt::print("  {}\n", p);
    for (const std::string& p : total.large_errors) fmt::print("  {}\n", p);
  }
  fmt::print("{} scenes (seeds {}..{}), {} balls >= {:.0f}% visible ({} on the board), {:.1f} s\n",
             scenes, seed, seed + scenes - 1, total.required,
             100 * testing::kRequiredVisibleFraction, on_board_required, wall_s);
  fmt::print("recall     {:.4f} ({} of {} found)\n",
             total.required ? static_cast<double>(total.found) / total.required : 1.0, total.found,
             total.required);
  fmt::print(
      "precision  {:.4f} ({} false of {} detections)\n",
      total.detections ? 1.0 - static_cast<double>(total.false_detections) / total.detections : 1.0,
      total.false_detections, total.detections);
  fmt::print("colour     {} wrong of {} found\n", total.wrong_color, total.found);
  fmt::print("on/off     {} wrong of {} found{}\n", total.wrong_region, total.found,
             no_region ? " (no region: not judged)" : "");
  fmt::print(
      "off board  {} of {} found ({} with the centre within {:.0f} mm of the sheet's edge)\n",
      total.off_board_found, total.off_board_required, off_board_near_edge, kNearEdgeMm);
  auto stats = [](const std::string& name, const std::vector<double>& e) {
    fmt::print("{:<48} n {:5d}  median {:.3f}  p90 {:.3f}  p99 {:.3f}  max {:.3f} px\n", name,
               e.size(), testing::Percentile(e, 0.5), testing::Percentile(e, 0.9),
               testing::Percentile(e, 0.99), testing::Percentile(e, 1.0));
  };
  stats("centre error, all", total.errors_px);
  stats("  fully visible", total.complete_errors_px);
  stats("  partly hidden", total.partial_errors_px);
  stats("  off the board", total.off_board_errors_px);
  stats("  partly hidden, vs the visible part's centroid", total.partial_visible_errors_px);
  stats("  (full silhouette centre - visible part's centroid)", total.partial_visible_offsets_px);
  stats("truth: visible centroid - silhouette centre, fully visible balls", truth_check_px);
  fmt::print(
      "blob area / fitted circle's area of found balls: min {:.3f}  p99.5 {:.3f}  max {:.3f}\n",
      testing::Percentile(total.fill_ratios, 0.0), testing::Percentile(total.fill_ratios, 0.995),
      testing::Percentile(total.fill_ratios, 1.0));
  fmt::print("outline fraction of found balls: min {:.3f}  p0.5 {:.3f}  p1 {:.3f}\n",
             testing::Percentile(total.outline_fractions, 0.0),
             testing::Percentile(total.outline_fractions, 0.005),
             testing::Percentile(total.outline_fractions, 0.01));
  fmt::print("median chroma of found balls: min {:.3f}  p0.5 {:.3f}  p1 {:.3f}\n",
             testing::Percentile(total.chromas, 0.0), testing::Percentile(total.chromas, 0.005),
             testing::Percentile(total.chromas, 0.01));
  PrintTwinChroma(total, LoadColorClasses(""));
  if (!total.radius_ratios.empty()) {
    fmt::print(
        "radius / expected radius of found balls: min {:.3f}  p0.5 {:.3f}  p99.5 {:.3f}  max "
        "{:.3f}\n",
        testing::Percentile(total.radius_ratios, 0.0),
        testing::Percentile(total.radius_ratios, 0.005),
        testing::Percentile(total.radius_ratios, 0.995),
        testing::Percentile(total.radius_ratios, 1.0));
  }
  fmt::print(
      "detect time per frame  median {:.3f} ms, p90 {:.3f} ms (single runs, see "
      "ball_detector_benchmark for the speed goal)\n",
      testing::Percentile(times_ms, 0.5), testing::Percentile(times_ms, 0.9));
  fmt::print(
      "\nsilhouette centre - projected ball centre, by distance from the principal point "
      "({:.1f}, {:.1f}):\n",
      principal.x(), principal.y());
  fmt::print("  {:>12}  {:>5}  {:>10}  {:>10}  {:>12}\n", "ring [px]", "balls", "mean |b|",
             "max |b|", "mean radial");
  for (int r = 0; r < kRings; ++r) {
    if (rings[r].n == 0) continue;
    fmt::print("  {:>5.0f}-{:<6.0f}  {:>5d}  {:>10.3f}  {:>10.3f}  {:>12.3f}\n", r * kRingWidthPx,
               (r + 1) * kRingWidthPx, rings[r].n, rings[r].sum_magnitude / rings[r].n,
               rings[r].max_magnitude, rings[r].sum_radial / rings[r].n);
  }
  return 0;
}

}  // namespace
}  // namespace pickplace::vision

int main(int argc, char** argv) { return pickplace::vision::Run(argc, argv); }
