// Ball detection speed (goals: <= 3 ms median per 800x600 frame and <= 10 ms per 1920x1080 frame
// with the board region, one core, all colours at once), with a full-frame cv::cvtColor to HSV as
// the yardstick. Frames are the twin's with the lab's variety (sim::BallSceneOptions::LabVariety);
// the 1920x1080 frames are the same scaled by 1.8 and widened with mirrored borders, their board
// region from the checkerboard found in them.
//   ball_detector_benchmark --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "pickplace/calib/checkerboard_detector.h"

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/vision/ball_detector.h"

namespace pickplace::vision {
namespace {

constexpr uint64_t kSeed = 20261213;
// Frames cycled through, so the benchmark sees varied scenes (4-16 balls).
constexpr int kFrames = 8;
constexpr int kMinBalls = 4;
constexpr int kBallsPerFrameStep = 2;

// The 1080p frames: scale and width.
constexpr double kFullHdScale = 1.8;
constexpr int kFullHdWidth = 1920;

struct Workload {
  cell::WorkCell cell = cell::LoadWorkCell("");
  std::vector<cv::Mat> frames;
  std::vector<cv::Mat> full_hd;
  std::vector<std::optional<BoardRegion>> full_hd_regions;
  Workload() {
    const sim::Twin twin(cell, motion::RobotModel::Load());
    const calib::CheckerboardDetector corners(cell.board);
    for (int i = 0; i < kFrames; ++i) {
      sim::BallSceneOptions options = sim::BallSceneOptions::LabVariety();
      options.balls = kMinBalls + kBallsPerFrameStep * i;
      const sim::Scene scene = sim::SampleBallScene(twin, options, kSeed + i);
      frames.push_back(twin.Render(scene, sim::RenderOptions{}, kSeed + i).image);
      cv::Mat big;
      cv::resize(frames.back(), big, cv::Size(), kFullHdScale, kFullHdScale, cv::INTER_LINEAR);
      const int pad = (kFullHdWidth - big.cols) / 2;
      cv::copyMakeBorder(big, big, 0, 0, pad, kFullHdWidth - big.cols - pad, cv::BORDER_REFLECT);
      std::string why;
      std::optional<BoardRegion> region;
      if (const calib::CornerDetection c = corners.Detect(big); c.ok()) {
        region = BoardRegion::FromCorners(cell.board, c, &why);
      }
      full_hd.push_back(big);
      full_hd_regions.push_back(std::move(region));
    }
  }
};

const Workload& Frames() {
  static const Workload workload;
  return workload;
}

void BM_DetectBalls(benchmark::State& state) {
  const Workload& w = Frames();
  const BoardRegion region = BoardRegion::FromWorkCell(w.cell);
  BallDetector detector(LoadColorClasses(""));
  const bool with_region = state.range(0) != 0;
  size_t i = 0, balls = 0;
  for (auto _ : state) {
    const BallDetectionResult r =
        detector.Detect(w.frames[i++ % w.frames.size()], with_region ? &region : nullptr);
    balls += r.balls.size();
    benchmark::DoNotOptimize(r.balls.data());
  }
  state.counters["balls_per_frame"] =
      benchmark::Counter(static_cast<double>(balls) / state.iterations());
}
BENCHMARK(BM_DetectBalls)->ArgName("region")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// 1920x1080 frames with the board region found in them (the frames without one are skipped).
void BM_DetectBallsFullHd(benchmark::State& state) {
  const Workload& w = Frames();
  BallDetector detector(LoadColorClasses(""));
  std::vector<size_t> usable;
  for (size_t i = 0; i < w.full_hd.size(); ++i) {
    if (w.full_hd_regions[i]) usable.push_back(i);
  }
  if (usable.empty()) {
    state.SkipWithError("no board region found in the 1920x1080 frames");
    return;
  }
  size_t i = 0, balls = 0;
  for (auto _ : state) {
    const size_t k = usable[i++ % usable.size()];
    const BallDetectionResult r = detector.Detect(w.full_hd[k], &*w.full_hd_regions[k]);
    balls += r.balls.size();
    benchmark::DoNotOptimize(r.balls.data());
  }
  state.counters["balls_per_frame"] =
      benchmark::Counter(static_cast<double>(balls) / state.iterations());
  state.counters["frames"] = static_cast<double>(usable.size());
}
BENCHMARK(BM_DetectBallsFullHd)->Unit(benchmark::kMillisecond);

// The per-pixel class of the whole frame (what --mask costs).
void BM_ClassifyPixels(benchmark::State& state) {
  const Workload& w = Frames();
  const BallDetector detector(LoadColorClasses(""));
  size_t i = 0;
  for (auto _ : state) {
    cv::Mat labels = detector.ClassifyPixels(w.frames[i++ % w.frames.size()]);
    benchmark::DoNotOptimize(labels.data);
  }
}
BENCHMARK(BM_ClassifyPixels)->Unit(benchmark::kMillisecond);

// The yardstick: OpenCV's full-frame BGR -> HSV conversion alone.
void BM_CvtColorHsv(benchmark::State& state) {
  const Workload& w = Frames();
  cv::Mat hsv;
  size_t i = 0;
  for (auto _ : state) {
    cv::cvtColor(w.frames[i++ % w.frames.size()], hsv, cv::COLOR_BGR2HSV);
    benchmark::DoNotOptimize(hsv.data);
  }
}
BENCHMARK(BM_CvtColorHsv)->Unit(benchmark::kMillisecond);

// Building the detector: the RGB -> class lookup table from the colour file (once per run).
void BM_BuildDetector(benchmark::State& state) {
  const ColorClasses classes = LoadColorClasses("");
  for (auto _ : state) {
    BallDetector detector(classes);
    benchmark::DoNotOptimize(&detector);
  }
}
BENCHMARK(BM_BuildDetector)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickplace::vision

BENCHMARK_MAIN();
