// Kinematics kernels (ns per call) and the analytic side of the IK comparison with KDL
// (kdl_ik_benchmark.cc, built when KDL is found). Run with repetitions and read the medians:
//   kinematics_benchmark --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// After the results the program prints the KDL comparison and the speed ratio: on stdout after the
// console table, on stderr with --benchmark_format=json (stdout then holds the JSON alone).
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "benchmark_format.h"
#include "ik_comparison.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/jacobian.h"

namespace pickplace::motion::bench {
namespace {

// Inputs cycle through this many random cases so that branch prediction and caches see varied
// data, as in a real loop; a power of two keeps the index arithmetic out of the measurement.
constexpr size_t kNumCases = 1024;

const std::vector<JointVector>& RandomConfigurations() {
  static const std::vector<JointVector> qs = [] {
    std::mt19937_64 rng(kComparisonSeed + 1);
    std::vector<JointVector> v;
    for (size_t i = 0; i < kNumCases; ++i) v.push_back(testing::RandomWithinLimits(Rbe3001(), rng));
    return v;
  }();
  return qs;
}

const std::vector<Eigen::Vector3d>& RandomTargets() {
  static const std::vector<Eigen::Vector3d> targets = [] {
    std::vector<Eigen::Vector3d> v;
    for (const JointVector& q : RandomConfigurations()) v.push_back(ToolPosition(Rbe3001(), q));
    return v;
  }();
  return targets;
}

void BM_ToolPosition(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const std::vector<JointVector>& qs = RandomConfigurations();
  size_t i = 0;
  for (auto _ : state) {
    Eigen::Vector3d p = ToolPosition(model, qs[i++ & (kNumCases - 1)]);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_ToolPosition);

// What calibration pays per residual when it differentiates through the arm.
void BM_ToolPositionJet(benchmark::State& state) {
  using Jet = ceres::Jet<double, kNumJoints>;
  const RobotModel& model = Rbe3001();
  std::vector<Vector3<Jet>> qs;
  for (const JointVector& q : RandomConfigurations()) {
    qs.emplace_back(Jet(q[0], 0), Jet(q[1], 1), Jet(q[2], 2));
  }
  size_t i = 0;
  for (auto _ : state) {
    Vector3<Jet> p = ToolPosition(model, qs[i++ & (kNumCases - 1)]);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_ToolPositionJet);

void BM_ForwardKinematicsFrames(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const std::vector<JointVector>& qs = RandomConfigurations();
  size_t i = 0;
  for (auto _ : state) {
    LinkFrames<double> frames = ForwardKinematics(model, qs[i++ & (kNumCases - 1)]);
    benchmark::DoNotOptimize(frames);
  }
}
BENCHMARK(BM_ForwardKinematicsFrames);

// All branches (two base x two elbow), limit flags and ordering included.
void BM_SolveIk(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const std::vector<Eigen::Vector3d>& targets = RandomTargets();
  const JointVector q_current = JointVector::Zero();
  size_t i = 0;
  for (auto _ : state) {
    IkSummary ik = SolveIk(model, targets[i++ & (kNumCases - 1)], q_current);
    benchmark::DoNotOptimize(ik);
  }
}
BENCHMARK(BM_SolveIk);

void BM_GeometricJacobian(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const std::vector<JointVector>& qs = RandomConfigurations();
  size_t i = 0;
  for (auto _ : state) {
    Jacobian j = GeometricJacobian(model, qs[i++ & (kNumCases - 1)]);
    benchmark::DoNotOptimize(j);
  }
}
BENCHMARK(BM_GeometricJacobian);

void BM_LinearConditioning(benchmark::State& state) {
  std::vector<Jacobian> jacobians;
  for (const JointVector& q : RandomConfigurations()) {
    jacobians.push_back(GeometricJacobian(Rbe3001(), q));
  }
  size_t i = 0;
  for (auto _ : state) {
    Conditioning c = LinearConditioning(jacobians[i++ & (kNumCases - 1)]);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_LinearConditioning);

// Jacobian, conditioning, damping and the 3x3 solve: one control-loop step.
void BM_InverseVelocity(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const std::vector<JointVector>& qs = RandomConfigurations();
  const Eigen::Vector3d v_tool(20.0, -10.0, 5.0);  // [mm/s]
  size_t i = 0;
  for (auto _ : state) {
    IvkResult ivk = InverseVelocity(model, qs[i++ & (kNumCases - 1)], v_tool);
    benchmark::DoNotOptimize(ivk);
  }
}
BENCHMARK(BM_InverseVelocity);

struct SuccessStats {
  int solved = 0;
  int within_limits = 0;
};

// One untimed pass over the comparison set: how many targets the analytic IK solves exactly.
const SuccessStats& AnalyticStats() {
  static const SuccessStats stats = [] {
    SuccessStats s;
    const IkComparisonSet& set = ComparisonSet();
    for (const Eigen::Vector3d& target : set.targets) {
      const IkSummary ik = SolveIk(Rbe3001(), target, set.q_seed);
      const IkSolution* best = ik.Best();
      if (best == nullptr) continue;
      if ((ToolPosition(Rbe3001(), best->q) - target).norm() <= kAnalyticSuccessTolerance) {
        ++s.solved;
        ++s.within_limits;
      }
    }
    return s;
  }();
  return stats;
}

void BM_IkComparison_Analytic(benchmark::State& state) {
  const RobotModel& model = Rbe3001();
  const IkComparisonSet& set = ComparisonSet();
  size_t i = 0;
  for (auto _ : state) {
    IkSummary ik = SolveIk(model, set.targets[i], set.q_seed);
    benchmark::DoNotOptimize(ik);
    if (++i == set.targets.size()) i = 0;
  }
  const SuccessStats& stats = AnalyticStats();
  state.counters["success_rate"] = double(stats.solved) / kComparisonTargets;
  state.counters["within_limits_rate"] = double(stats.within_limits) / kComparisonTargets;
}
BENCHMARK(BM_IkComparison_Analytic);

// The reporter --benchmark_format names (console or json; the framework deprecates csv), and the
// comparison after it: per-solve medians (or single runs without repetitions) of the analytic and
// the KDL benchmark, their success rates and the ratio.
class ComparisonReporter : public benchmark::BenchmarkReporter {
 public:
  explicit ComparisonReporter(const std::string& format) : console_(format != "json") {
    if (format == "json") {
      display_ = std::make_unique<benchmark::JSONReporter>();
    } else {
      // Colours only on a terminal, as the framework's own console reporter.
      display_ = std::make_unique<benchmark::ConsoleReporter>(
          isatty(fileno(stdout)) ? benchmark::ConsoleReporter::OO_ColorTabular
                                 : benchmark::ConsoleReporter::OO_Tabular);
    }
  }

  bool ReportContext(const Context& context) override { return display_->ReportContext(context); }
  void Finalize() override { display_->Finalize(); }

  void ReportRuns(const std::vector<Run>& runs) override {
    display_->ReportRuns(runs);
    for (const Run& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Iteration || median) {
        Entry& e = entries_[run.run_name.function_name];
        if (e.from_median && !median) continue;  // a median beats single repetitions
        e.from_median = median;
        const double to_ns = 1e9 / benchmark::GetTimeUnitMultiplier(run.time_unit);
        e.ns = run.GetAdjustedRealTime() * to_ns;
        e.cpu_ns = run.GetAdjustedCPUTime() * to_ns;
        const auto counter = [&run](const char* name) {
          const auto it = run.counters.find(name);
          return it == run.counters.end() ? std::nan("") : double(it->second);
        };
        e.success_rate = counter("success_rate");
        e.within_limits_rate = counter("within_limits_rate");
        e.iterations = counter("mean_solver_iterations");
      }
    }
  }

  void PrintComparison() const {
    FILE* out = console_ ? stdout : stderr;
    const auto analytic = entries_.find(kAnalyticComparison);
    const auto kdl = entries_.find(kKdlComparison);
    if (analytic == entries_.end() || kdl == entries_.end()) {
      std::fprintf(out, "\nIK comparison: %s\n",
                   kdl == entries_.end() ? "KDL benchmark not run (KDL not found or "
                                           "filtered out)"
                                         : "analytic benchmark filtered out");
      return;
    }
    const IkComparisonSet& set = ComparisonSet();
    std::fprintf(out,
                 "\nIK comparison: %d random reachable targets, seed configuration (%.2f, %.2f, "
                 "%.2f) deg, %s\n",
                 kComparisonTargets, RadToDeg(set.q_seed[0]), RadToDeg(set.q_seed[1]),
                 RadToDeg(set.q_seed[2]),
                 analytic->second.from_median ? "median of repetitions" : "single run");
    const auto line = [out](const char* name, const Entry& e) {
      std::fprintf(
          out, "  %-16s %10.1f ns/solve (CPU %10.1f ns)  success %7.3f %%  within limits %7.3f %%",
          name, e.ns, e.cpu_ns, 100 * e.success_rate, 100 * e.within_limits_rate);
    };
    line("analytic SolveIk", analytic->second);
    std::fprintf(out, "\n");
    line("KDL LMA", kdl->second);
    std::fprintf(out, "  (%.1f iterations per solve)\n", kdl->second.iterations);
    std::fprintf(
        out, "  speed ratio KDL / analytic: %.0fx real time, %.0fx CPU time (goal >= 1000x)\n",
        kdl->second.ns / analytic->second.ns, kdl->second.cpu_ns / analytic->second.cpu_ns);
  }

 private:
  struct Entry {
    double ns = 0.0;      // real time per solve
    double cpu_ns = 0.0;  // CPU time per solve: less sensitive to other load on the machine
    double success_rate = 0.0;
    double within_limits_rate = 0.0;
    double iterations = 0.0;
    bool from_median = false;
  };
  std::unique_ptr<benchmark::BenchmarkReporter> display_;
  bool console_;
  std::map<std::string, Entry> entries_;
};

}  // namespace
}  // namespace pickplace::motion::bench

int main(int argc, char** argv) {
  const std::string format = pickplace::motion::bench::BenchmarkFormat(argc, argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  pickplace::motion::bench::ComparisonReporter reporter(format);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintComparison();
  benchmark::Shutdown();
  return 0;
}
