// The arm link's speed: the packet codec; one request/reply round trip over loopback UDP to the
// simulated arm's server (median and p99 against the real arm's 2 ms); streaming a 2 s trajectory
// at 500 Hz over UDP (the timing jitter of the control cycles); and the same trajectory run
// in-process on the simulated clock (goal: under 20 ms of wall time for the 2 s).
//   arm_link_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/units.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/driver/udp_transport.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/sim/arm_server.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/simulated_arm.h"

namespace pickplace {
namespace {

using motion::JointVector;

// The protocol notes' round trip on the real arm (USB HID) [us]: the peer of the UDP figures.
constexpr double kRealArmRoundTripUs = 2000.0;
constexpr double kStreamingRateHz = 500.0;
constexpr double kTrajectoryS = 2.0;
// Round trips measured per benchmark run.
constexpr int kRoundTrips = 4000;

const motion::RobotModel& Robot() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}
const cell::WorkCell& Cell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}
const motion::CollisionChecker& Checker() {
  static const motion::CollisionChecker checker(Robot(), motion::MakeCollisionWorld(Cell()));
  return checker;
}

// Exactly 2 s, rest to rest (one quintic segment), every joint moving: over the board and out.
const motion::JointTrajectory& TwoSecondTrajectory() {
  static const motion::JointTrajectory trajectory = [] {
    const JointVector delta(DegToRad(-60.0), DegToRad(40.0), DegToRad(-30.0));
    motion::TrajectorySegment s;
    s.duration = kTrajectoryS;
    const double t = kTrajectoryS;
    for (int j = 0; j < 3; ++j) {
      // q = q0 + delta (10 u^3 - 15 u^4 + 6 u^5), u = tau / T.
      s.c[j][3] = 10.0 * delta[j] / (t * t * t);
      s.c[j][4] = -15.0 * delta[j] / (t * t * t * t);
      s.c[j][5] = 6.0 * delta[j] / (t * t * t * t * t);
    }
    return motion::JointTrajectory({s});
  }();
  return trajectory;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// The simulated arm served over UDP on loopback in a thread of this process.
class ServedArm {
 public:
  ServedArm()
      : arm_(Robot(), Cell()),
        server_(&arm_, sim::ArmServerOptions()),
        thread_([this] { server_.Run(stop_); }) {}
  ~ServedArm() {
    stop_.store(true);
    thread_.join();
  }
  int port() const { return server_.port(); }

 private:
  sim::SimulatedArm arm_;
  sim::ArmServer server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void BM_CodecPositionsReply(benchmark::State& state) {
  driver::PositionsReport r{{1.0f, 2.0f, 3.0f}, {4.0f, 5.0f, 6.0f}};
  for (auto _ : state) {
    const driver::Packet p = driver::Encode(driver::Reply{r});
    driver::Reply back;
    benchmark::DoNotOptimize(driver::DecodeReply(p, &back));
    r.position_deg[0] += 1e-3f;
  }
}
BENCHMARK(BM_CodecPositionsReply);

void BM_UdpRoundTrip(benchmark::State& state) {
  ServedArm served;
  driver::UdpTransport udp("127.0.0.1", served.port());
  std::array<driver::Exchange, 1> x;
  x[0].request = driver::Encode(driver::Request{driver::PositionsQuery{}});
  std::vector<double> us;
  us.reserve(kRoundTrips);
  int lost = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (driver::Transact(udp, x, udp.clock().NowS() + 0.1) != driver::LinkStatus::kOk) ++lost;
    us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  state.counters["median_us"] = Percentile(us, 0.5);
  state.counters["p99_us"] = Percentile(us, 0.99);
  state.counters["real_arm_us"] = kRealArmRoundTripUs;
  state.counters["lost"] = lost;
}
BENCHMARK(BM_UdpRoundTrip)->Iterations(kRoundTrips)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The 2 s trajectory streamed at 500 Hz: how regular the control cycles are (the spacing of the
// position requests), how well the arm followed, and the cycle budget against the real arm's
// round trip.
void BM_UdpStreaming500Hz(benchmark::State& state) {
  ServedArm served;
  driver::UdpTransport udp("127.0.0.1", served.port());
  driver::DriverOptions options;
  options.control_rate_hz = kStreamingRateHz;
  driver::ArmDriver driver(udp, Robot(), options);
  const double period_us = 1e6 / kStreamingRateHz;
  std::vector<double> jitter_us;
  double rms_deg = 0.0, missed = 0.0, late_max_us = 0.0;
  int runs = 0;
  for (auto _ : state) {
    // Back to the start (not timed).
    state.PauseTiming();
    const driver::ExecutionSummary back = driver.MoveTo(JointVector::Zero(), Checker());
    if (!back.ok()) state.SkipWithError(back.BriefReport().c_str());
    state.ResumeTiming();
    driver::ExecutionLog log;
    const driver::ExecutionSummary s = driver.Execute(TwoSecondTrajectory(), Checker(), &log);
    if (!s.ok()) {
      state.SkipWithError(s.BriefReport().c_str());
      break;
    }
    for (size_t i = 1; i < log.samples.size(); ++i) {
      jitter_us.push_back((log.samples[i].t_s - log.samples[i - 1].t_s) * 1e6 - period_us);
    }
    rms_deg = std::max(rms_deg, RadToDeg(s.rms_error.maxCoeff()));
    missed += s.replies_missed;
    late_max_us = std::max(late_max_us, s.max_cycle_late_s * 1e6);
    ++runs;
  }
  if (jitter_us.empty()) return;
  std::vector<double> abs_jitter(jitter_us.size());
  std::transform(jitter_us.begin(), jitter_us.end(), abs_jitter.begin(),
                 [](double v) { return std::abs(v); });
  double sum_sq = 0.0;
  for (double v : jitter_us) sum_sq += v * v;
  state.counters["jitter_rms_us"] = std::sqrt(sum_sq / jitter_us.size());
  state.counters["jitter_median_us"] = Percentile(abs_jitter, 0.5);
  state.counters["jitter_p99_us"] = Percentile(abs_jitter, 0.99);
  state.counters["late_max_us"] = late_max_us;
  state.counters["missed_per_run"] = missed / std::max(runs, 1);
  state.counters["worst_joint_rms_deg"] = rms_deg;
  state.counters["period_us"] = period_us;
  state.counters["real_arm_us"] = kRealArmRoundTripUs;
}
BENCHMARK(BM_UdpStreaming500Hz)->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();

// In-process on the simulated clock: the 2 s trajectory (certification, 500 Hz streaming and
// monitoring, the simulated arm's 1 kHz physics and settling at the end), from a fresh arm.
void BM_InProcessTwoSecondTrajectory(benchmark::State& state) {
  driver::DriverOptions options;
  options.control_rate_hz = static_cast<double>(state.range(0));
  double simulated_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::SimulatedArm arm(Robot(), Cell());
    sim::InProcessTransport link(&arm);
    driver::ArmDriver driver(link, Robot(), options);
    state.ResumeTiming();
    const driver::ExecutionSummary s = driver.Execute(TwoSecondTrajectory(), Checker());
    if (!s.ok()) {
      state.SkipWithError(s.BriefReport().c_str());
      break;
    }
    simulated_s = arm.time_s();
  }
  state.counters["simulated_s"] = simulated_s;
}
BENCHMARK(BM_InProcessTwoSecondTrajectory)
    ->Arg(200)
    ->Arg(500)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace pickplace

BENCHMARK_MAIN();
