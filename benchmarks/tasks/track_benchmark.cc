// Following a moving ball over many seeded twin runs, in-process on the simulated arm's clock,
// this project's tracker (filter, predict, retarget from the moving state) against the seed's
// approach (a cubic from rest to each detection) on the same paths:
//
//   build/benchmarks/tasks/track_benchmark [--runs 100] [--seed 1] [--speed-mm-s 50]
//       [--motions line,circle,walk,stop-go] [--duration-s 2] [--json]
//
// Each run: the twin's ball rolls along a seeded path of the motion at the speed, the twin's
// camera renders it and the arm at 30 Hz with 50 ms latency, the tracker runs for duration_s.
// A run succeeds when the tool point comes within 5 mm (horizontal) of the ball within 1 s of
// its first detection, stays within 5 mm while the ball moves from then on, and nothing collides
// or leaves the limits (the simulator's record). Printed per motion and strategy: the success
// rate, the time to reach (median, max), the error while following (RMS median, max over the
// runs of the frames while the ball moves), the compute per frame (photo to new setpoint:
// detection, localization, filter, plan, the driver's checks; median over all frames) and the
// latency from exposure to the new trajectory taking over.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pickplace/core/statistics.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/moving_ball.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/tasks/tracker.h"

namespace pickplace {
namespace {

// The goal: within this of the ball (horizontal) [mm] ...
constexpr double kGoalMm = 5.0;
// ... within this of its first detection [s].
constexpr double kGoalReachS = 1.0;
// The twin's ball rolls this much longer than the run [s].
constexpr double kPathMarginS = 1.0;
// The tracked ball's colour.
constexpr const char* kColor = "red";

struct RunResult {
  bool ok = false;
  bool reached = false;
  double time_to_reach_s = NAN;
  double rms_mm = NAN;
  double max_moving_mm = NAN;
  int collisions = 0;
  int limit_violations = 0;
  int refusals = 0;
  std::vector<double> compute_ms;
  std::string termination;
};

RunResult RunOne(const sim::Twin& twin, const motion::RobotModel& model,
                 const vision::ColorClasses& colors, tasks::TrackStrategy strategy,
                 sim::BallMotionKind motion, double speed_mm_s, double duration_s, uint64_t seed,
                 int supersampling, const tasks::BallFilterOptions& filter) {
  tasks::TrackOptions options;
  options.filter = filter;
  options.strategy = strategy;
  options.duration_s = duration_s;
  options.color = kColor;
  options.reach_threshold_mm = kGoalMm;
  tasks::Tracker tracker(twin.cell(), model, colors, options);
  sim::BallMotionOptions ball_options;
  ball_options.kind = motion;
  ball_options.speed_mm_s = speed_mm_s;
  ball_options.seed = seed;
  ball_options.duration_s = duration_s + kPathMarginS;
  ball_options.hover_height_mm = options.intercept.hover_height_mm;
  ball_options.radius_mm = tracker.ball_radius_mm();
  sim::MovingBall ball(sim::MakeBallPath(twin.cell(), model, ball_options, tracker.ready_q()),
                       kColor, ball_options.radius_mm);

  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = tracker.ready_q();
  arm_options.seed = seed;
  sim::SimulatedArm arm(model, twin.cell(), {}, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, model);
  sim::TwinCameraOptions camera_options;
  camera_options.seed = seed;
  camera_options.render.supersampling = supersampling;
  sim::TwinCamera camera(
      twin, twin.EmptyScene(),
      ball.Poser(sim::TwinCamera::Watching(&arm), [&arm] { return arm.time_s(); }), camera_options);
  tasks::TrackHooks hooks;
  hooks.started = [&](double t0) { ball.set_origin_s(t0); };
  hooks.ball_truth = [&](double t) -> std::optional<Eigen::Vector3d> {
    return ball.path().Position(t);
  };
  hooks.ball_moving = [&](double t) { return ball.path().Velocity(t).norm() > 0.0; };
  const tasks::TrackSummary s = tracker.Run(camera, driver, hooks);

  RunResult r;
  r.termination = tasks::ToString(s.termination);
  r.collisions = arm.record().Collisions();
  r.limit_violations = arm.record().LimitViolations();
  r.refusals = s.refusals;
  r.reached = s.time_to_reach_s.has_value() && *s.time_to_reach_s <= kGoalReachS;
  if (s.time_to_reach_s) {
    r.time_to_reach_s = *s.time_to_reach_s;
    r.rms_mm = s.rms_error_mm;
    r.max_moving_mm = s.max_error_moving_mm;
  }
  for (const tasks::TrackFrame& f : s.frames) r.compute_ms.push_back(f.compute_ms);
  r.ok = s.ok() && r.reached && r.max_moving_mm <= kGoalMm && r.collisions == 0 &&
         r.limit_violations == 0;
  return r;
}

std::vector<std::string> Split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

double MaxOf(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}

int Main(int argc, char** argv) {
  int runs = 100;
  uint64_t seed = 1;
  double speed_mm_s = 50.0;
  double duration_s = 2.0;
  int supersampling = 1;
  std::string motions = "line,circle,walk,stop-go";
  std::string strategy_names = "intercept,seed-cubic";
  bool json = false;
  tasks::BallFilterOptions filter = tasks::TrackOptions().filter;
  std::vector<uint64_t> only_seeds;
  CLI::App app{"Following a moving ball over seeded twin runs, against the seed's approach"};
  app.add_option("--runs", runs, "Runs per motion type")->capture_default_str();
  app.add_option("--seed", seed, "First run's seed")->capture_default_str();
  app.add_option("--speed-mm-s", speed_mm_s, "The ball's speed [mm/s]")->capture_default_str();
  app.add_option("--duration-s", duration_s, "Each run's tracking time [s]")->capture_default_str();
  app.add_option("--motions", motions, "Comma-separated: line, circle, walk, stop-go")
      ->capture_default_str();
  app.add_option("--strategies", strategy_names, "Comma-separated: intercept, seed-cubic")
      ->capture_default_str();
  app.add_option("--supersampling", supersampling, "The twin camera's supersampling")
      ->capture_default_str();
  app.add_option("--filter-psd", filter.acceleration_psd,
                 "The ball filter's acceleration density [mm^2/s^3]")
      ->capture_default_str();
  app.add_option("--filter-sigma-mm", filter.measurement_sigma_mm,
                 "The ball filter's detection noise [mm]")
      ->capture_default_str();
  app.add_option("--seeds", only_seeds, "Run these seeds only (instead of --runs from --seed)")
      ->delimiter(',');
  app.add_flag("--json", json, "One JSON document on stdout");
  CLI11_PARSE(app, argc, argv);
  std::vector<sim::BallMotionKind> kinds;
  for (const std::string& name : Split(motions)) {
    sim::BallMotionKind kind;
    if (!sim::ParseBallMotionKind(name, &kind)) {
      fmt::print(stderr, "--motions: '{}' is not line, circle, walk or stop-go\n", name);
      return 1;
    }
    kinds.push_back(kind);
  }
  if (!only_seeds.empty()) runs = static_cast<int>(only_seeds.size());
  std::string why;
  if (!filter.IsValid(&why)) {
    fmt::print(stderr, "{}\n", why);
    return 1;
  }
  if (runs < 1 || !(speed_mm_s > 0.0) || !(duration_s > kGoalReachS) || supersampling < 1) {
    fmt::print(stderr, "--runs >= 1, --speed-mm-s > 0, --duration-s > 1, --supersampling >= 1\n");
    return 1;
  }

  const motion::RobotModel model = motion::RobotModel::Load();
  const sim::Twin twin(cell::LoadWorkCell(""), model);
  const vision::ColorClasses colors = vision::LoadColorClasses("");
  const tasks::TrackOptions defaults;
  std::vector<tasks::TrackStrategy> strategies;
  for (const std::string& name : Split(strategy_names)) {
    tasks::TrackStrategy strategy;
    if (!tasks::ParseTrackStrategy(name, &strategy)) {
      fmt::print(stderr, "--strategies: '{}' is not intercept or seed-cubic\n", name);
      return 1;
    }
    strategies.push_back(strategy);
  }
  nlohmann::json result = {{"runs_per_motion", runs},
                           {"seed", seed},
                           {"speed_mm_s", speed_mm_s},
                           {"duration_s", duration_s},
                           {"rate_hz", defaults.rate_hz},
                           {"latency_ms", defaults.latency_s * 1e3},
                           {"goal_mm", kGoalMm},
                           {"goal_reach_s", kGoalReachS},
                           {"motions", nlohmann::json::array()}};
  bool all_ok = true;
  for (sim::BallMotionKind kind : kinds) {
    nlohmann::json motion_json = {{"motion", sim::ToString(kind)}};
    for (tasks::TrackStrategy strategy : strategies) {
      int ok = 0, reached = 0, collisions = 0, violations = 0, refusals = 0;
      std::vector<double> reach_s, rms_mm, moving_mm, compute_ms;
      nlohmann::json failed = nlohmann::json::array();
      for (int k = 0; k < runs; ++k) {
        const uint64_t s = only_seeds.empty() ? seed + static_cast<uint64_t>(k) : only_seeds[k];
        const RunResult r = RunOne(twin, model, colors, strategy, kind, speed_mm_s, duration_s, s,
                                   supersampling, filter);
        ok += r.ok;
        reached += r.reached;
        collisions += r.collisions;
        violations += r.limit_violations;
        refusals += r.refusals;
        if (std::isfinite(r.time_to_reach_s)) {
          reach_s.push_back(r.time_to_reach_s);
          rms_mm.push_back(r.rms_mm);
          moving_mm.push_back(r.max_moving_mm);
        }
        compute_ms.insert(compute_ms.end(), r.compute_ms.begin(), r.compute_ms.end());
        if (!r.ok) {
          failed.push_back({{"seed", s},
                            {"time_to_reach_s", std::isfinite(r.time_to_reach_s)
                                                    ? nlohmann::json(r.time_to_reach_s)
                                                    : nlohmann::json(nullptr)},
                            {"max_error_moving_mm", std::isfinite(r.max_moving_mm)
                                                        ? nlohmann::json(r.max_moving_mm)
                                                        : nlohmann::json(nullptr)},
                            {"collisions", r.collisions},
                            {"termination", r.termination}});
        }
        if (!json) {
          fmt::print(stderr,
                     "{:8} {:10} seed {:4}: reach {:5.2f} s, following RMS {:5.2f} mm, max "
                     "{:5.2f} mm{}\n",
                     sim::ToString(kind), tasks::ToString(strategy), s, r.time_to_reach_s, r.rms_mm,
                     r.max_moving_mm, r.ok ? "" : "  <-- not within the goal");
        }
      }
      const double compute_median = compute_ms.empty() ? NAN : Median(compute_ms);
      const nlohmann::json row = {
          {"success_rate", static_cast<double>(ok) / runs},
          {"reached_within_1s", reached},
          {"time_to_reach_s_median", reach_s.empty() ? NAN : Median(reach_s)},
          {"time_to_reach_s_max", MaxOf(reach_s)},
          {"following_rms_mm_median", rms_mm.empty() ? NAN : Median(rms_mm)},
          {"following_max_moving_mm_max", MaxOf(moving_mm)},
          {"compute_ms_median", compute_median},
          {"compute_ms_p99", compute_ms.empty() ? NAN : Percentile(compute_ms, 0.99)},
          {"latency_to_takeover_ms", (defaults.latency_s + defaults.retarget_lead_s) * 1e3},
          {"collisions", collisions},
          {"limit_violations", violations},
          {"retargets_refused", refusals},
          {"failed", failed}};
      motion_json[tasks::ToString(strategy)] = row;
      if (strategy == tasks::TrackStrategy::kIntercept) all_ok = all_ok && ok == runs;
      if (!json) {
        fmt::print(
            "{:8} {:10}: success {:5.1f} % ({} runs); reach median {:.2f} s (max {:.2f}); "
            "following RMS median {:.2f} mm, max while moving {:.2f} mm; compute median "
            "{:.2f} ms (p99 {:.2f}); {} collisions, {} setpoints outside the limits, {} "
            "retargets refused\n",
            sim::ToString(kind), tasks::ToString(strategy), 100.0 * ok / runs, runs,
            row["time_to_reach_s_median"].get<double>(), row["time_to_reach_s_max"].get<double>(),
            row["following_rms_mm_median"].get<double>(),
            row["following_max_moving_mm_max"].get<double>(), compute_median,
            row["compute_ms_p99"].get<double>(), collisions, violations, refusals);
      }
    }
    result["motions"].push_back(motion_json);
  }
  if (json) {
    fmt::print("{}\n", result.dump(2));
  } else {
    fmt::print(
        "latency: exposure to the new trajectory taking over {:.0f} ms ({:.0f} ms camera, "
        "{:.0f} ms lead for the compute)\n",
        (defaults.latency_s + defaults.retarget_lead_s) * 1e3, defaults.latency_s * 1e3,
        defaults.retarget_lead_s * 1e3);
  }
  return all_ok ? 0 : 1;
}

}  // namespace
}  // namespace pickplace

int main(int argc, char** argv) { return pickplace::Main(argc, argv); }
