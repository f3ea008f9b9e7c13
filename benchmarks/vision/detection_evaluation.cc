// Detection accuracy on the twin: renders seeded ball scenes with the lab's variety
// (sim::BallSceneOptions::LabVariety: 4-16 balls of the six colours in the real balls' colours and
// other shades, 10-12.5 mm, light 50%-150%, warm to bluish tints, sensor noise, touching balls,
// the gripper over a ball, sorted balls off the board, coloured distractors beside the plate:
// rulers, printed labels, coloured parts by the arm, coloured bins), detects with the work
// cell's board region, and
// prints recall, precision, colour and region errors and the centre error against the true
// silhouette centre; then the bias between the silhouette centre and the projection of the
// ball's centre over the image.
//   detection_evaluation [--scenes 200] [--seed 20261213] [--no-region] [--plain] [--verbose]
//                        [--write DIR] [--colors FILE]
//   detection_evaluation --real-images DIR [--colors FILE]
//   detection_evaluation --learn-colors OUT [--scenes N] [--seed S]
// Scene i uses seed + i, so `--seed S+i --scenes 1` replays one scene.
#include <fmt/format.h>
#include "pickplace/core/logging.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/detection_scoring.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/color_learning.h"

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

// Per class: the found twin balls' chroma and colour distance (ColorClasses::Match).
void PrintTwinColours(const testing::SceneScore& total, const ColorClasses& classes) {
  fmt::print(
      "found balls per class: median-colour chroma (min) and distance to the shade (max):\n");
  for (int k = 0; k < classes.size(); ++k) {
    std::vector<double> c, d;
    for (size_t i = 0; i < total.chromas.size(); ++i) {
      if (total.chroma_classes[i] != k) continue;
      c.push_back(total.chromas[i]);
      d.push_back(total.color_distances[i]);
    }
    fmt::print(
        "  {:<8} n {:5d}  chroma min {:.1f}  distance p50 {:.2f}  max {:.2f} (max_distance "
        "{:.2f})\n",
        classes[k].name, c.size(), testing::Percentile(c, 0.0), testing::Percentile(d, 0.5),
        testing::Percentile(d, 1.0), classes.thresholds().max_distance);
  }
}

// The real calibration images (no balls) as RealImagesTest.CalibrationImagesHaveNoBalls sees
// them (board region from the corners, else the lab cell), all of them: every ball detected is
// false. Prints each with its colour and size, and the count on and off the board.
int RunRealImages(const std::filesystem::path& dir, const ColorClasses& classes) {
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".png") paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  const cell::WorkCell cell = cell::LoadWorkCell("");
  const BoardRegion cell_region = BoardRegion::FromWorkCell(cell);
  const calib::CheckerboardDetector corners(cell.board);
  BallDetector detector(classes);
  int on = 0, off = 0;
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
      const bool on_board = b.region == BallRegion::kOnBoard;
      on += on_board;
      off += !on_board;
      fmt::print(
          "  {}: {} {} at ({:.0f}, {:.0f}) r {:.1f} px {:.1f} mm, LCh ({:.1f}, {:.1f}, "
          "{:.1f}) distance {:.2f}, outline {:.2f}, edges {:.2f}, fill {:.2f}, confidence {:.2f}\n",
          path.filename().string(), classes.Name(b.color), BallRegionName(b.region),
          b.center_px.x(), b.center_px.y(), b.radius_px, b.radius_mm, b.lch.lightness, b.lch.chroma,
          b.lch.hue_deg, b.color_distance, b.outline_fraction, b.edge_fraction,
          testing::FillRatio(b), b.confidence);
    }
  }
  fmt::print("{} real images in {}: {} false balls on the board, {} off it\n", paths.size(),
             dir.string(), on, off);
  return 0;
}

// Learns colour classes from the twin's fully visible balls of `scenes` scenes (labels from the
// truth, white balance as Detect does it) and writes them to `out`.
int RunLearnColors(int scenes, uint64_t seed, const std::string& out) {
  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  const BoardRegion region = BoardRegion::FromWorkCell(twin.cell());
  BallDetector balancer(LoadColorClasses(""));
  std::vector<ColorExample> examples;
  for (int i = 0; i < scenes; ++i) {
    sim::BallSceneOptions options;
    options.balls = kMinBalls + static_cast<int>((seed + i) % (kMaxBalls - kMinBalls + 1));
    const sim::Scene scene = sim::SampleBallScene(twin, options, seed + i);
    const sim::SyntheticImage shot = twin.Render(scene, sim::RenderOptions{}, seed + i);
    ColorExample ex;
    ex.image_bgr = shot.image;
    ex.gains_bgr = balancer.BalanceWhite(shot.image, &region).white_gains_bgr;
    ex.name = fmt::format("scene {}", i);
    for (size_t b = 0; b < shot.truth.balls.size(); ++b) {
      const datasets::BallTruth& t = shot.truth.balls[b];
      if (t.visible_fraction < testing::kCompleteVisibleFraction) continue;
      ex.balls.push_back({t.color, "twin", t.silhouette_px, "", fmt::format("balls[{}]", b)});
    }
    examples.push_back(std::move(ex));
  }
  ColorLearningSummary summary;
  const ColorClasses classes = LearnColorClasses(examples, {}, {}, &summary);
  WriteFileAtomically(out, ColorClassesYaml(classes, fmt::format("# twin scenes {}..{}\n", seed,
                                                                 seed + scenes - 1)));
  fmt::print("{}\nwrote {}\n", summary.BriefReport(), out);
  return 0;
}

int Run(int argc, char** argv) {
  int scenes = 200;
  uint64_t seed = 20261213;
  bool no_region = false;
  bool verbose = false;
  std::string write_dir;
  std::string colors;
  std::string real_images;
  std::string learn_colors;
  bool plain = false;
  CLI::App app{"Ball detection accuracy on the digital twin"};
  app.add_option("--scenes", scenes, "Number of scenes")->capture_default_str();
  app.add_option("--seed", seed, "First scene seed")->capture_default_str();
  app.add_flag("--no-region", no_region, "Detect without the work cell's board region");
  app.add_flag("--verbose", verbose, "Print every problem");
  app.add_option("--write", write_dir,
                 "Folder for the image and overlay of every scene with a problem or a centre "
                 "error above 1 px");
  app.add_option("--colors", colors, "Colour classes (default: the built-in colors.yaml)");
  app.add_option("--real-images", real_images,
                 "Instead of twin scenes: count the false balls in a folder of real images "
                 "without balls (e.g. ../shared/datasets/rbe3001-2021-a/images)");
  app.add_flag("--plain", plain,
               "Scenes without the lab's variety (10 mm balls in the default colours, tint +-0.15, "
               "no distractors)");
  app.add_option("--learn-colors", learn_colors,
                 "Instead of scoring: learn colour classes from the scenes' fully visible balls "
                 "and write them to this file");
  CLI11_PARSE(app, argc, argv);
  ConfigureLogging(verbose);
  if (!learn_colors.empty()) return RunLearnColors(scenes, seed, learn_colors);
  const ColorClasses classes = LoadColorClasses(colors);
  if (!real_images.empty()) return RunRealImages(real_images, classes);

  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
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
  Stopwatch watch;
  for (int i = 0; i < scenes; ++i) {
    sim::BallSceneOptions options =
        plain ? sim::BallSceneOptions{} : sim::BallSceneOptions::LabVariety();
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
    if (verbose) {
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
  fmt::print("edge fraction of found balls: min {:.3f}  p0.5 {:.3f}  p1 {:.3f}\n",
             testing::Percentile(total.edge_fractions, 0.0),
             testing::Percentile(total.edge_fractions, 0.005),
             testing::Percentile(total.edge_fractions, 0.01));
  std::vector<double> evidence;
  for (size_t i = 0; i < total.edge_fractions.size(); ++i) {
    evidence.push_back(total.edge_fractions[i] * total.outline_fractions[i]);
  }
  fmt::print("outline x edge fraction of found balls: min {:.3f}  p0.5 {:.3f}  p1 {:.3f}\n",
             testing::Percentile(evidence, 0.0), testing::Percentile(evidence, 0.005),
             testing::Percentile(evidence, 0.01));
  fmt::print("outline fraction of found balls: min {:.3f}  p0.5 {:.3f}  p1 {:.3f}\n",
             testing::Percentile(total.outline_fractions, 0.0),
             testing::Percentile(total.outline_fractions, 0.005),
             testing::Percentile(total.outline_fractions, 0.01));
  PrintTwinColours(total, classes);
  if (!total.radius_mm_ratios.empty()) {
    fmt::print(
        "measured / true radius [mm] of found balls: min {:.3f}  p0.5 {:.3f}  p50 {:.3f}  p99.5 "
        "{:.3f}  max {:.3f}\n",
        testing::Percentile(total.radius_mm_ratios, 0.0),
        testing::Percentile(total.radius_mm_ratios, 0.005),
        testing::Percentile(total.radius_mm_ratios, 0.5),
        testing::Percentile(total.radius_mm_ratios, 0.995),
        testing::Percentile(total.radius_mm_ratios, 1.0));
  }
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
