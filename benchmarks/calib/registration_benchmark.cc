// Speed of the localization chain: one ball pixel -> base (with and without the silhouette
// correction), the registration from 8 board images, and the joint refinement. Medians:
//   registration_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "pickplace/testing/registration_twin_data.h"

namespace {

using namespace pickplace;

testing::TwinData& Data() {
  static testing::TwinData data({}, 1);
  return data;
}

void BM_Locate(benchmark::State& state) {
  const cell::WorkCell& cell = Data().true_cell();
  calib::LocalizationOptions options;
  options.silhouette_correction = state.range(0) != 0;
  const calib::BallLocalizer localizer(cell, options);
  const std::vector<testing::TwinBall> balls = Data().GridBalls();
  size_t i = 0;
  for (auto _ : state) {
    const testing::TwinBall& b = balls[i++ % balls.size()];
    benchmark::DoNotOptimize(localizer.Locate(b.observation.pixel, b.observation.radius_mm));
  }
}
BENCHMARK(BM_Locate)->Arg(0)->Arg(1)->ArgName("silhouette");

void BM_RegisterCamera(benchmark::State& state) {
  const cell::WorkCell& cell = Data().true_cell();
  const std::vector<calib::CalibrationView> views = Data().BoardViews();
  for (auto _ : state) {
    calib::RegistrationSummary s;
    benchmark::DoNotOptimize(
        calib::RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &s));
  }
}
BENCHMARK(BM_RegisterCamera)->Unit(benchmark::kMillisecond);

void BM_RefineJointly(benchmark::State& state) {
  const cell::WorkCell& cell = Data().true_cell();
  calib::JointRefinementData data;
  data.board_views = Data().BoardViews();
  for (const testing::TwinBall& b : Data().GridBalls()) data.balls.push_back(b.observation);
  for (const testing::TwinBall& b : Data().GripperBalls()) data.balls.push_back(b.observation);
  calib::JointRefinementOptions options;
  options.estimate_radial_correction = state.range(0) != 0;
  for (auto _ : state) {
    calib::JointRefinementSummary s;
    benchmark::DoNotOptimize(calib::RefineJointly(cell, data, options, &s));
  }
}
BENCHMARK(BM_RefineJointly)->Arg(0)->Arg(1)->ArgName("correction")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
