// Detection accuracy on the twin (issue 5's goals): renders seeded ball scenes (4-16 balls of the
// six colours, light 50%-150%, warm and cool tints, sensor noise, touching balls, the gripper
// over a ball, sorted balls off the board), detects with the work cell's board region, and
// prints recall, precision, colour and region errors and the centre error against the true
// silhouette centre; then the bias between the silhouette centre and the projection of the
// ball's centre over the image.
//   detection_evaluation [--scenes 200] [--seed 20261213] [--no-region] [--verbose]
//                        [--write DIR] [--hsv-stats]
// Scene i uses seed + i, so `--seed S+i --scenes 1` replays one scene.
#include <fmt/format.h>
#include "pickplace/core/logging.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "detection_scoring.h"
#include "pickplace/calib/work_cell.h"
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

int Run(int argc, char** argv) {
  int scenes = 200;
  uint64_t seed = 20261213;
  bool no_region = false;
  bool verbose = false;
  std::string write_dir;
  bool hsv_stats = false;
  CLI::App app{"Ball detection accuracy on the digital twin"};
  app.add_option("--scenes", scenes, "Number of scenes")->capture_default_str();
  app.add_option("--seed", seed, "First scene seed")->capture_default_str();
  app.add_flag("--no-region", no_region, "Detect without the work cell's board region");
  app.add_flag("--verbose", verbose, "Print every problem");
  app.add_option("--write", write_dir,
                 "Folder for the image and overlay of every scene with a problem");
  app.add_flag("--hsv-stats", hsv_stats,
               "Print white-balanced HSV percentiles of ball pixels per colour and of the "
               "background (for tuning colors.yaml)");
  CLI11_PARSE(app, argc, argv);
  ConfigureLogging(verbose);

  const sim::Twin twin(calib::LoadWorkCell(""), motion::RobotModel::Load());
  const ColorClasses classes = LoadColorClasses("");
  BallDetector detector(classes);
  const BoardRegion region = BoardRegion::FromWorkCell(twin.cell());
  // The image point of the optical axis.
  Eigen::Vector2d principal;
  twin.lens().Project(Eigen::Vector3d::UnitZ(), &principal);
  testing::SceneScore total;
  std::vector<double> times_ms;
  std::array<BiasRing, kRings> rings{};
  int on_board_required = 0;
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
    if (!write_dir.empty() && !score.problems.empty()) {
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
  auto stats = [](const std::string& name, const std::vector<double>& e) {
    fmt::print("{:<48} n {:5d}  median {:.3f}  p90 {:.3f}  p99 {:.3f}  max {:.3f} px\n", name,
               e.size(), testing::Percentile(e, 0.5), testing::Percentile(e, 0.9),
               testing::Percentile(e, 0.99), testing::Percentile(e, 1.0));
  };
  stats("centre error, all", total.errors_px);
  stats("  fully visible", total.complete_errors_px);
  stats("  partly hidden", total.partial_errors_px);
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
