// Camera model kernels: Project, Project with both Jacobians, Unproject and construction, per
// model in double, plus the runtime Camera (variant dispatch) and Jet autodiff for comparison.
// One call per iteration over rays / pixels spread across the lab camera's 800x600 image.
//
//   build/benchmarks/calib/camera_models_benchmark --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <random>
#include <vector>

#include "pickplace/camera/camera.h"
#include "pickplace/camera/camera_models.h"

namespace pickplace::calib {
namespace {

constexpr int kImageWidth = 800;
constexpr int kImageHeight = 600;
constexpr int kNumSamples = 4096;  // power of two: cheap index wrap

// The lab lens in each model (config/lab_camera*.yaml; the pinhole is a wide-angle lens).
template <typename Model>
typename Model::Params LabParams();
template <>
camera::KannalaBrandt4<double>::Params LabParams<camera::KannalaBrandt4<double>>() {
  camera::KannalaBrandt4<double>::Params p;
  p << 879.84246380970785, 879.84246991175144, 475.74976136205066, 303.84099506346462,
      -0.22305830943012855, -0.075159926760129961, 0.09051706452788276, 0.022041182304865126;
  return p;
}
template <>
camera::Scaramuzza<double>::Params LabParams<camera::Scaramuzza<double>>() {
  camera::Scaramuzza<double>::Params p;
  p << 880.2157293357864, -0.0006773908341204888, 2.6109319807089123e-07, -8.466936624575033e-10,
      475.7495399809116, 303.84101743762136, 1.0, 0.0, 0.0;
  return p;
}
template <>
camera::PinholeRadtan<double>::Params LabParams<camera::PinholeRadtan<double>>() {
  camera::PinholeRadtan<double>::Params p;
  p << 512.4, 513.0, 398.7, 301.1, -0.31, 0.12, 0.0011, -0.00052, -0.021;
  return p;
}

// Random pixels over the image and their rays (scaled to a depth of 300 mm).
template <typename Model>
struct Samples {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
  explicit Samples(const Model& model) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> x(-0.5, kImageWidth - 0.5);
    std::uniform_real_distribution<double> y(-0.5, kImageHeight - 0.5);
    while (static_cast<int>(pixels.size()) < kNumSamples) {
      const Eigen::Vector2d uv(x(rng), y(rng));
      Eigen::Vector3d ray;
      if (!model.Unproject(uv, &ray)) continue;
      pixels.push_back(uv);
      points.push_back(300.0 * ray);
    }
  }
};

template <typename Model>
void BM_Project(benchmark::State& state) {
  const Model model(LabParams<Model>());
  const Samples<Model> samples(model);
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector2d uv;
    benchmark::DoNotOptimize(model.Project(samples.points[i], &uv));
    benchmark::DoNotOptimize(uv);
    i = (i + 1) & (kNumSamples - 1);
  }
}

template <typename Model>
void BM_ProjectWithJacobians(benchmark::State& state) {
  const Model model(LabParams<Model>());
  const Samples<Model> samples(model);
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J_p;
    Eigen::Matrix<double, 2, Model::kNumParams> J_params;
    benchmark::DoNotOptimize(model.Project(samples.points[i], &uv, &J_p, &J_params));
    benchmark::DoNotOptimize(uv);
    benchmark::DoNotOptimize(J_p);
    benchmark::DoNotOptimize(J_params);
    i = (i + 1) & (kNumSamples - 1);
  }
}

// The same Jacobians by Ceres autodiff: a Jet over the point and the parameters.
template <typename Model>
void BM_ProjectJet(benchmark::State& state) {
  constexpr int kDims = 3 + Model::kNumParams;
  using Jet = ceres::Jet<double, kDims>;
  using JetModel = camera::ModelWithScalar<Model, Jet>;
  const typename Model::Params params = LabParams<Model>();
  const Samples<Model> samples{Model(params)};
  typename JetModel::Params params_jet;
  for (int k = 0; k < Model::kNumParams; ++k) params_jet[k] = Jet(params[k], 3 + k);
  int i = 0;
  for (auto _ : state) {
    // Built per call, as a Ceres residual does from its parameter blocks.
    const JetModel model(params_jet);
    const Eigen::Vector3d& p = samples.points[i];
    const Eigen::Matrix<Jet, 3, 1> p_jet(Jet(p[0], 0), Jet(p[1], 1), Jet(p[2], 2));
    Eigen::Matrix<Jet, 2, 1> uv;
    benchmark::DoNotOptimize(model.Project(p_jet, &uv));
    benchmark::DoNotOptimize(uv);
    i = (i + 1) & (kNumSamples - 1);
  }
}

template <typename Model>
void BM_Unproject(benchmark::State& state) {
  const Model model(LabParams<Model>());
  const Samples<Model> samples(model);
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector3d ray;
    benchmark::DoNotOptimize(model.Unproject(samples.pixels[i], &ray));
    benchmark::DoNotOptimize(ray);
    i = (i + 1) & (kNumSamples - 1);
  }
}

// Construction computes the model's field-of-view limit; a Ceres residual pays it per call.
template <typename Model>
void BM_Construct(benchmark::State& state) {
  typename Model::Params params = LabParams<Model>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(params);
    const Model model(params);
    benchmark::DoNotOptimize(model.MaxIncidenceAngle());
  }
}

// The runtime Camera: std::variant dispatch per call (Visit once outside a loop avoids it).
template <typename Model>
void BM_CameraProject(benchmark::State& state) {
  const camera::Camera camera(Model(LabParams<Model>()), kImageWidth, kImageHeight);
  const Samples<Model> samples{Model(LabParams<Model>())};
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector2d uv;
    benchmark::DoNotOptimize(camera.Project(samples.points[i], &uv));
    benchmark::DoNotOptimize(uv);
    i = (i + 1) & (kNumSamples - 1);
  }
}

#define PICKPLACE_CAMERA_BENCHMARKS(Model)            \
  BENCHMARK_TEMPLATE(BM_Project, Model);              \
  BENCHMARK_TEMPLATE(BM_ProjectWithJacobians, Model); \
  BENCHMARK_TEMPLATE(BM_ProjectJet, Model);           \
  BENCHMARK_TEMPLATE(BM_Unproject, Model);            \
  BENCHMARK_TEMPLATE(BM_Construct, Model);            \
  BENCHMARK_TEMPLATE(BM_CameraProject, Model)

PICKPLACE_CAMERA_BENCHMARKS(camera::KannalaBrandt4<double>);
PICKPLACE_CAMERA_BENCHMARKS(camera::Scaramuzza<double>);
PICKPLACE_CAMERA_BENCHMARKS(camera::PinholeRadtan<double>);

}  // namespace
}  // namespace pickplace::calib

BENCHMARK_MAIN();
