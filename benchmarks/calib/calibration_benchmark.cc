// The calibration solve against cv::fisheye::calibrate on the same synthetic KB4 corners
// (Google Benchmark; read the medians). calibration_table prints the ratio.
//   BM_Calibrate/n         ours: initialisation + Levenberg-Marquardt (DENSE_SCHUR), n images
//   BM_OpenCvFisheye/n     cv::fisheye::calibrate + CALIB_RECOMPUTE_EXTRINSIC, n images
//   BM_CalibrateWithUncertainty/n  ours with outlier rejection, robust loss and covariance
#include <benchmark/benchmark.h>

#include <map>

#include "calibration_benchmark_support.h"

namespace pickplace::calib {
namespace {

// Views per argument are generated once and reused by every benchmark: the first seeded set
// OpenCV can run on (its InitExtrinsics asserts on some sets; calibration_table counts them).
const std::vector<CalibrationView>& Views(int n) {
  constexpr int kMaxSets = 8;
  static std::map<int, std::vector<CalibrationView>> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    bench::SyntheticViewOptions o;
    o.views = n;
    std::vector<CalibrationView> views;
    for (int set = 0; set < kMaxSets; ++set) {
      views = bench::SyntheticViews(bench::LabKb4Camera(), cell::Board{}, o, 11 + set);
      if (bench::OpenCvFisheyeCalibrate(cell::Board{}, views).ok) break;
    }
    it = cache.emplace(n, std::move(views)).first;
  }
  return it->second;
}

void BM_Calibrate(benchmark::State& state) {
  const std::vector<CalibrationView>& views = Views(static_cast<int>(state.range(0)));
  const CalibrationOptions o = bench::ComparableOptions();
  CalibrationSummary s;
  for (auto _ : state)
    benchmark::DoNotOptimize(Calibrate(cell::Board{}, bench::kWidth, bench::kHeight, views, o, &s));
  state.counters["rms_px"] = s.rms_px;
}
BENCHMARK(BM_Calibrate)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_CalibrateWithUncertainty(benchmark::State& state) {
  const std::vector<CalibrationView>& views = Views(static_cast<int>(state.range(0)));
  CalibrationOptions o;
  CalibrationSummary s;
  for (auto _ : state)
    benchmark::DoNotOptimize(Calibrate(cell::Board{}, bench::kWidth, bench::kHeight, views, o, &s));
  state.counters["rms_px"] = s.rms_px;
}
BENCHMARK(BM_CalibrateWithUncertainty)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_OpenCvFisheye(benchmark::State& state) {
  const std::vector<CalibrationView>& views = Views(static_cast<int>(state.range(0)));
  bench::OpenCvResult r;
  for (auto _ : state) {
    r = bench::OpenCvFisheyeCalibrate(cell::Board{}, views);
    if (!r.ok) {
      state.SkipWithError(r.error.c_str());
      break;
    }
  }
  state.counters["rms_px"] = r.rms_px;
}
BENCHMARK(BM_OpenCvFisheye)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickplace::calib

BENCHMARK_MAIN();
