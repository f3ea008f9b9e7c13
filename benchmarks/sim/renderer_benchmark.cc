// Render time of the twin (goal: an 800x600 image in <= 150 ms on one core with 4x4
// supersampling), the ground truth, and the full-supersampling reference.
//   renderer_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/ground_truth.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"

namespace pickplace::sim {
namespace {

constexpr uint64_t kSeed = 20261213;

const Twin& LabTwin() {
  static const Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

void Report(benchmark::State& state, const RenderStats& stats) {
  state.counters["rays"] = static_cast<double>(stats.rays);
  state.counters["supersampled_px"] = static_cast<double>(stats.supersampled_pixels);
  state.counters["analytic_px"] = static_cast<double>(stats.analytic_pixels);
}

// The lab scene: 12 balls, the arm at rest, default camera effects (blur, vignetting, noise).
void BM_RenderLabScene(benchmark::State& state) {
  const Scene scene = SampleBallScene(LabTwin(), BallSceneOptions(), kSeed);
  RenderOptions options;
  options.supersampling = static_cast<int>(state.range(0));
  RenderStats stats;
  for (auto _ : state) {
    const RenderOutput out = LabTwin().renderer().Render(scene, options, kSeed);
    stats = out.stats;
    benchmark::DoNotOptimize(out.image.data);
  }
  Report(state, stats);
}
BENCHMARK(BM_RenderLabScene)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

// A hand-held calibration board, sharp and noise-free (the corner-accuracy images).
void BM_RenderCalibrationViewSharp(benchmark::State& state) {
  const Scene scene = SampleCalibrationView(LabTwin(), CalibrationViewOptions(), kSeed);
  RenderStats stats;
  for (auto _ : state) {
    const RenderOutput out = LabTwin().renderer().Render(scene, RenderOptions::Sharp(), kSeed);
    stats = out.stats;
    benchmark::DoNotOptimize(out.image.data);
  }
  Report(state, stats);
}
BENCHMARK(BM_RenderCalibrationViewSharp)->Unit(benchmark::kMillisecond)->UseRealTime();

// The reference: 4x4 rays in every pixel.
void BM_RenderLabSceneFullSupersampling(benchmark::State& state) {
  const Scene scene = SampleBallScene(LabTwin(), BallSceneOptions(), kSeed);
  RenderOptions options;
  options.adaptive = false;
  RenderStats stats;
  for (auto _ : state) {
    const RenderOutput out = LabTwin().renderer().Render(scene, options, kSeed);
    stats = out.stats;
    benchmark::DoNotOptimize(out.image.data);
  }
  Report(state, stats);
}
BENCHMARK(BM_RenderLabSceneFullSupersampling)->Unit(benchmark::kMillisecond)->UseRealTime();

// Truth of a 12-ball scene (corners, silhouettes, visible fractions).
void BM_GroundTruthLabScene(benchmark::State& state) {
  const Scene scene = SampleBallScene(LabTwin(), BallSceneOptions(), kSeed);
  for (auto _ : state) {
    const datasets::ImageTruth truth = ComputeTruth(scene, LabTwin().lens());
    benchmark::DoNotOptimize(truth.balls.data());
  }
}
BENCHMARK(BM_GroundTruthLabScene)->Unit(benchmark::kMillisecond)->UseRealTime();

// Building the per-lens ray table (once per camera).
void BM_BuildRenderer(benchmark::State& state) {
  for (auto _ : state) {
    const Renderer renderer(LabTwin().lens());
    benchmark::DoNotOptimize(&renderer);
  }
}
BENCHMARK(BM_BuildRenderer)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace pickplace::sim

BENCHMARK_MAIN();
