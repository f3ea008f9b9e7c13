// The sorting run over many seeded twin scenes, in-process on the simulated arm's clock:
//
//   build/benchmarks/tasks/sort_benchmark [--scenes 100] [--seed 1] [--min-balls 8]
//                                         [--max-balls 16] [--json]
//
// Each scene: 8-16 balls of 4-6 colours, some touching, some already off the board, light
// 60-140 %. Checked from the simulator's truth and record: every ball that was on the board ends
// in its colour's bin or is reported skipped with a reason, nothing collides, no setpoint leaves
// the limits. Printed: the success rate, balls per minute of arm time against the bound the
// joint limits allow along the same paths (time-optimal, tasks/time_optimal.h), and wall time per
// scene (rendering, detection, planning and the simulation on one core).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "pickplace/core/statistics.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/sort_scene.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/tasks/sorter.h"

namespace pickplace {
namespace {

struct SceneResult {
  int balls_on_board = 0;
  int in_own_bin = 0;
  int skipped_with_reason = 0;
  int left_behind = 0;  // on the board or elsewhere, not reported
  int collisions = 0;
  int limit_violations = 0;
  bool ok = false;
  double arm_s = 0.0, motion_s = 0.0, bound_s = 0.0, wall_s = 0.0;
  int sorted = 0;
  std::string termination;
};

const cell::Bin* BinHolding(const cell::WorkCell& cell, const Eigen::Vector3d& p) {
  for (const cell::Bin& bin : cell.bins) {
    const Eigen::Vector2d d = (p.head<2>() - bin.center_mm).cwiseAbs();
    if (d.x() < 0.5 * bin.size_mm.x() && d.y() < 0.5 * bin.size_mm.y() &&
        p.z() < cell.table_z_mm + bin.size_mm.z()) {
      return &bin;
    }
  }
  return nullptr;
}

SceneResult RunScene(const sim::Twin& twin, const motion::RobotModel& model, int balls,
                     uint64_t seed, std::mt19937_64& rng) {
  sim::BallSceneOptions options = sim::SortSceneOptions(balls);
  std::vector<std::string> colors{"red", "orange", "yellow", "green", "blue", "purple"};
  std::shuffle(colors.begin(), colors.end(), rng);
  colors.resize(std::uniform_int_distribution<int>(4, 6)(rng));
  options.colors = colors;
  const sim::Scene scene = sim::SampleBallScene(twin, options, seed);

  tasks::SortOptions sort_options;
  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = sort_options.pick_place.camera_clear_q;
  arm_options.seed = seed;
  sim::SimulatedArm arm(model, twin.cell(), scene.balls, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, model);
  sim::TwinCameraOptions camera_options;
  camera_options.seed = seed;
  sim::TwinCamera camera(twin, scene, sim::TwinCamera::Watching(&arm), camera_options);
  tasks::Sorter sorter(twin.cell(), model, vision::LoadColorClasses(""), sort_options);
  const Stopwatch wall;
  const tasks::SortSummary s = sorter.Run(camera, driver);

  SceneResult r;
  r.wall_s = wall.ElapsedSeconds();
  r.arm_s = s.arm_time_s;
  r.motion_s = s.motion_time_s;
  r.bound_s = s.bound_time_s;
  r.sorted = s.sorted;
  r.termination = tasks::ToString(s.termination);
  r.collisions = arm.record().Collisions();
  r.limit_violations = arm.record().LimitViolations();
  const cell::WorkCell& cell = twin.cell();
  // Skipped balls, by where the run saw them.
  std::vector<Eigen::Vector3d> skipped;
  for (const tasks::SortedBall& b : s.balls) {
    if (b.outcome != tasks::BallOutcome::kSorted && !b.reason.empty()) {
      skipped.push_back(b.detected_base);
    }
  }
  for (size_t i = 0; i < scene.balls.size(); ++i) {
    const sim::Ball& before = scene.balls[i];
    if (!cell.IsOverBoard(before.p_base) || before.p_base.z() < cell.table_z_mm + before.radius_mm)
      continue;
    ++r.balls_on_board;
    const cell::Bin* bin = BinHolding(cell, arm.balls()[i].p_base);
    if (bin != nullptr && bin->color == before.color) {
      ++r.in_own_bin;
      continue;
    }
    const bool reported = std::any_of(skipped.begin(), skipped.end(), [&](const auto& p) {
      return (p - arm.balls()[i].p_base).norm() < 20.0;
    });
    (reported ? r.skipped_with_reason : r.left_behind)++;
    if (reported) continue;
    // A ball left without a reason is a failure: say where it went and what happened to it.
    const Eigen::Vector3d& now = arm.balls()[i].p_base;
    fmt::print(
        stderr,
        "  left: ball {} ({}) from ({:.0f}, {:.0f}, {:.0f}) now at ({:.0f}, {:.0f}, {:.0f})\n", i,
        before.color, before.p_base.x(), before.p_base.y(), before.p_base.z(), now.x(), now.y(),
        now.z());
    for (const auto& e : arm.record().balls) {
      if (e.ball == static_cast<int>(i)) {
        fmt::print(stderr, "    {} at {:.1f} s: {}\n", sim::ToString(e.kind), e.t_s, e.where);
      }
    }
  }
  r.ok = r.collisions == 0 && r.limit_violations == 0 && r.left_behind == 0 &&
         s.termination == tasks::SortTermination::kBoardEmpty;
  return r;
}

int Main(int argc, char** argv) {
  int scenes = 100;
  uint64_t seed = 1;
  int min_balls = 8, max_balls = 16;
  bool json = false;
  CLI::App app{"The sorting run over seeded twin scenes"};
  app.add_option("--scenes", scenes)->capture_default_str();
  app.add_option("--seed", seed, "First scene's seed")->capture_default_str();
  app.add_option("--min-balls", min_balls)->capture_default_str();
  app.add_option("--max-balls", max_balls)->capture_default_str();
  app.add_flag("--json", json, "One JSON document on stdout");
  CLI11_PARSE(app, argc, argv);

  const motion::RobotModel model = motion::RobotModel::Load();
  const sim::Twin twin(cell::LoadWorkCell(""), model);
  std::mt19937_64 rng(seed);
  std::vector<double> wall, per_ball_ratio, bpm, bound_bpm, wall12;
  int ok = 0, on_board = 0, in_bin = 0, skipped = 0, left = 0, collisions = 0, violations = 0;
  nlohmann::json rows = nlohmann::json::array();
  for (int k = 0; k < scenes; ++k) {
    const int balls = std::uniform_int_distribution<int>(min_balls, max_balls)(rng);
    const SceneResult r = RunScene(twin, model, balls, seed + k, rng);
    ok += r.ok;
    on_board += r.balls_on_board;
    in_bin += r.in_own_bin;
    skipped += r.skipped_with_reason;
    left += r.left_behind;
    collisions += r.collisions;
    violations += r.limit_violations;
    wall.push_back(r.wall_s);
    if (balls == 12) wall12.push_back(r.wall_s);
    if (r.arm_s > 0) {
      bpm.push_back(60.0 * r.sorted / r.arm_s);
      // The bound: the same moves at the limits, gripper waits included, nothing else.
      const double bound_arm_s = r.arm_s - r.motion_s + r.bound_s;
      bound_bpm.push_back(60.0 * r.sorted / bound_arm_s);
      per_ball_ratio.push_back(bound_arm_s / r.arm_s);
    }
    rows.push_back({{"seed", seed + k},
                    {"balls", balls},
                    {"on_board", r.balls_on_board},
                    {"in_own_bin", r.in_own_bin},
                    {"skipped", r.skipped_with_reason},
                    {"left_behind", r.left_behind},
                    {"collisions", r.collisions},
                    {"limit_violations", r.limit_violations},
                    {"termination", r.termination},
                    {"arm_s", r.arm_s},
                    {"bound_s", r.bound_s},
                    {"motion_s", r.motion_s},
                    {"wall_s", r.wall_s},
                    {"ok", r.ok}});
    if (!json) {
      fmt::print(stderr,
                 "scene {:3d} (seed {}): {:2d} balls, {:2d} on the board: {:2d} in their bin, "
                 "{} skipped, {} left; {} collisions; arm {:.0f} s; wall {:.2f} s{}\n",
                 k, seed + k, balls, r.balls_on_board, r.in_own_bin, r.skipped_with_reason,
                 r.left_behind, r.collisions, r.arm_s, r.wall_s, r.ok ? "" : "  <-- FAILED");
    }
  }
  const double ratio = Median(per_ball_ratio);
  nlohmann::json result = {
      {"scenes", scenes},
      {"success_rate", static_cast<double>(ok) / scenes},
      {"balls_on_board", on_board},
      {"in_own_bin", in_bin},
      {"skipped_with_reason", skipped},
      {"left_behind", left},
      {"collisions", collisions},
      {"limit_violations", violations},
      {"balls_per_minute_median", Median(bpm)},
      {"bound_balls_per_minute_median", Median(bound_bpm)},
      {"throughput_ratio_median", ratio},
      {"throughput_ratio_min",
       per_ball_ratio.empty() ? 0.0
                              : *std::min_element(per_ball_ratio.begin(), per_ball_ratio.end())},
      {"wall_s_median", Median(wall)},
      {"wall_s_max", wall.empty() ? 0.0 : *std::max_element(wall.begin(), wall.end())},
      {"wall_s_12_balls_max",
       wall12.empty() ? 0.0 : *std::max_element(wall12.begin(), wall12.end())},
      {"rows", rows}};
  if (json) {
    fmt::print("{}\n", result.dump(2));
  } else {
    fmt::print(
        "{} scenes: success {:.1f} % ({} of {} balls on the board in their bin, {} skipped "
        "with a reason, {} left behind); {} collisions, {} setpoints outside the limits\n",
        scenes, 100.0 * ok / scenes, in_bin, on_board, skipped, left, collisions, violations);
    fmt::print(
        "throughput: median {:.2f} balls/min of arm time, {:.2f} at the limits' bound: "
        "ratio median {:.2f} (min {:.2f})\n",
        Median(bpm), Median(bound_bpm), ratio, result["throughput_ratio_min"].get<double>());
    fmt::print("wall time per scene: median {:.2f} s, max {:.2f} s; 12-ball scenes max {:.2f} s\n",
               Median(wall), result["wall_s_max"].get<double>(),
               result["wall_s_12_balls_max"].get<double>());
  }
  return ok == scenes ? 0 : 1;
}

}  // namespace
}  // namespace pickplace

int main(int argc, char** argv) { return pickplace::Main(argc, argv); }
