// Corner detection and subpixel refinement kernels (Google Benchmark; read the medians).
//   BM_DetectRealImage   one real 800x600 lab image (skipped without ../shared/datasets)
//   BM_DetectTwinImage   one twin calibration view, 800x600
//   BM_RefineCorner/m    one corner, method m: 0 saddle model, 1 symmetry, 2 cv::cornerSubPix
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

// The real image benchmarked: an ordinary one of the set (48 corners).
constexpr const char* kRealImage = "rbe3001-2021-a/images/Image100.png";

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

void BM_DetectRealImage(benchmark::State& state) {
  const std::optional<std::filesystem::path> data = pickplace::testing::RealDataDir();
  const cv::Mat image = data ? cv::imread((*data / kRealImage).string()) : cv::Mat();
  if (image.empty()) {
    state.SkipWithError("real datasets absent (set PICKPLACE_REAL_DATA)");
    return;
  }
  const CheckerboardDetector detector(cell::Board::Parse("7x10@25mm"));
  size_t corners = 0;
  for (auto _ : state) {
    const CornerDetection d = detector.Detect(image);
    corners = d.corners.size();
    benchmark::DoNotOptimize(d);
  }
  state.counters["corners"] = static_cast<double>(corners);
}
BENCHMARK(BM_DetectRealImage)->Unit(benchmark::kMillisecond);

void BM_DetectTwinImage(benchmark::State& state) {
  const sim::Twin& twin = LabTwin();
  const sim::Scene scene = sim::SampleCalibrationView(twin, sim::CalibrationViewOptions{}, 3);
  const cv::Mat image = twin.Render(scene, sim::RenderOptions{}, 3).image;
  const CheckerboardDetector detector(twin.cell().board);
  size_t corners = 0;
  for (auto _ : state) {
    const CornerDetection d = detector.Detect(image);
    corners = d.corners.size();
    benchmark::DoNotOptimize(d);
  }
  state.counters["corners"] = static_cast<double>(corners);
}
BENCHMARK(BM_DetectTwinImage)->Unit(benchmark::kMillisecond);

void BM_RefineCorner(benchmark::State& state) {
  // A blurred corner with 60 and 120 degree quadrants and a little noise.
  constexpr int kSize = 41;
  constexpr int kSuper = 8;
  cv::Mat fine(kSize * kSuper, kSize * kSuper, CV_32F);
  const Eigen::Vector2d c(20.3, 19.7);
  const Eigen::Vector2d na(0.0, 1.0), nb(-std::sin(1.0), std::cos(1.0));
  for (int y = 0; y < fine.rows; ++y) {
    for (int x = 0; x < fine.cols; ++x) {
      const Eigen::Vector2d d((x + 0.5) / kSuper - 0.5 - c.x(), (y + 0.5) / kSuper - 0.5 - c.y());
      fine.at<float>(y, x) = na.dot(d) * nb.dot(d) > 0 ? 40.f : 200.f;
    }
  }
  cv::Mat image, noise(kSize, kSize, CV_32F);
  cv::resize(fine, image, cv::Size(kSize, kSize), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  cv::randn(noise, 0.0, 1.0);
  image += noise;
  CornerSeed seed;
  seed.pixel = c + Eigen::Vector2d(0.3, -0.2);
  seed.edge_a = Eigen::Vector2d(1.0, 0.0);
  seed.edge_b = Eigen::Vector2d(std::cos(1.0), std::sin(1.0));
  seed.square_px = 30.0;
  CornerRefinementOptions o;
  const CornerRefinementMethod methods[] = {CornerRefinementMethod::kSaddleModel,
                                            CornerRefinementMethod::kPointSymmetry,
                                            CornerRefinementMethod::kOpenCvCornerSubPix};
  o.method = methods[state.range(0)];
  state.SetLabel(std::string(CornerRefinementMethodName(o.method)));
  for (auto _ : state) benchmark::DoNotOptimize(RefineCorner(image, seed, o));
}
BENCHMARK(BM_RefineCorner)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pickplace::calib

BENCHMARK_MAIN();
