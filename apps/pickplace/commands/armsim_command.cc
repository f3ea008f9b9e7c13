// `pickplace armsim --listen 127.0.0.1:PORT`: the simulated arm served over UDP in real time, as
// a real arm answers its packets, for the driver, other programs and tests. Faults to inject:
// --drop P (each request and reply lost with probability P), --delay-ms D (every reply D ms
// late), --stall-joint J --stall-after-s S (joint J, 1-3, stops S seconds after the first
// setpoint), --obstacle x,y,z,r (a sphere the arm collides with that the work cell does not
// list; repeatable). Runs until SIGINT / SIGTERM (or --duration-s), then writes its record
// (--record FILE: every setpoint, contact and ball event, sim/arm_record_json.h).
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "../cli_checks.h"
#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/sim/arm_record_json.h"
#include "pickplace/sim/arm_server.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/sort_scene.h"
#include "pickplace/sim/twin.h"

namespace pickplace::app {
namespace {

struct ArmsimOptions {
  std::string listen = "127.0.0.1:0";
  std::string port_file;  // where the bound port is written (useful with port 0)
  std::string record;     // the record's JSON file
  std::string cell_file;
  std::string robot_file;
  std::string start = "0,0,0";  // [deg]
  double drop = 0.0;
  double delay_ms = 0.0;
  int stall_joint = 0;  // 1-based; 0 none
  double stall_after_s = 0.0;
  std::vector<std::string> obstacles;  // "x,y,z,r" [mm]
  double duration_s = 0.0;             // 0: until a signal
  uint64_t seed = 1;
  // The twin's balls, as pickplace sort builds them: a scene file, or a random scene.
  std::string scene_file;
  int balls = 0;  // 0: no balls
  uint64_t scene_seed = 1;
};

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int) { g_stop.store(true); }

motion::Sphere ParseObstacle(const std::string& text) {
  std::vector<double> v;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t comma = text.find(',', pos);
    const std::string item = text.substr(pos, comma == std::string::npos ? comma : comma - pos);
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(value)) {
      throw Error(fmt::format("armsim: --obstacle '{}': '{}' is not a number", text, item));
    }
    v.push_back(value);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (v.size() != 4 || !(v[3] > 0.0)) {
    throw Error(fmt::format("armsim: --obstacle '{}' needs x,y,z,r [mm] with r > 0", text));
  }
  return {Eigen::Vector3d(v[0], v[1], v[2]), v[3]};
}

void RunArmsim(const ArmsimOptions& o, const CommandContext& ctx) {
  const size_t colon = o.listen.rfind(':');
  int port = -1;
  size_t used = 0;
  try {
    if (colon != std::string::npos) port = std::stoi(o.listen.substr(colon + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (colon == std::string::npos || used == 0 || used != o.listen.size() - colon - 1) {
    throw Error(fmt::format("armsim: --listen '{}': expected HOST:PORT", o.listen));
  }
  if (o.stall_joint < 0 || o.stall_joint > motion::kNumJoints) {
    throw Error(fmt::format("armsim: --stall-joint must be 1..{}, got {}", motion::kNumJoints,
                            o.stall_joint));
  }
  if (!(o.duration_s >= 0.0) || !(o.delay_ms >= 0.0)) {
    throw Error(fmt::format("armsim: --duration-s and --delay-ms must be >= 0, got {} and {}",
                            o.duration_s, o.delay_ms));
  }
  const motion::RobotModel model = motion::RobotModel::Load(o.robot_file);
  const cell::WorkCell cell = cell::LoadWorkCell(o.cell_file);
  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = ParseJointsDeg(o.start, "armsim: --start");
  arm_options.stall_joint = o.stall_joint - 1;
  arm_options.stall_after_s = o.stall_after_s;
  for (const std::string& text : o.obstacles) arm_options.obstacles.push_back(ParseObstacle(text));
  arm_options.seed = o.seed;
  std::vector<sim::Ball> balls;
  if (!o.scene_file.empty() || o.balls > 0) {
    // The lab cell as it truly is, as pickplace sort's twin camera draws it.
    const sim::Twin twin(cell::LoadWorkCell(""), model);
    balls = (o.scene_file.empty() ? sim::SampleSortScene(twin, o.balls, o.scene_seed)
                                  : sim::ReadSortScene(twin, o.scene_file))
                .balls;
  }
  sim::SimulatedArm arm(model, cell, std::move(balls), arm_options);

  sim::ArmServerOptions server_options;
  server_options.host = o.listen.substr(0, colon);
  server_options.port = port;
  server_options.drop_probability = o.drop;
  server_options.delay_s = o.delay_ms * 1e-3;
  server_options.seed = o.seed;
  sim::ArmServer server(&arm, server_options);
  if (!o.port_file.empty()) WriteFileAtomically(o.port_file, fmt::format("{}\n", server.port()));
  fmt::print("armsim listening on {}\n", server.address());
  std::fflush(stdout);

  g_stop.store(false);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  server.Run(g_stop, o.duration_s > 0.0 ? o.duration_s : std::numeric_limits<double>::infinity());
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  const sim::ArmRecord& record = arm.record();
  nlohmann::json json = sim::ArmRecordJson(record);
  json["server"] = {{"address", server.address()},       {"received", server.stats().received},
                    {"dropped", server.stats().dropped}, {"ignored", server.stats().ignored},
                    {"replied", server.stats().replied}, {"time_s", arm.time_s()}};
  if (!o.record.empty()) WriteFileAtomically(o.record, json.dump(1) + "\n");
  if (ctx.global->json) {
    PrintJson(json["server"]);
    return;
  }
  fmt::print(
      "armsim stopped after {:.1f} s: {} packets ({} dropped), {} setpoints ({} outside the "
      "limits), {} collisions{}\n",
      arm.time_s(), server.stats().received, server.stats().dropped, record.setpoints.size(),
      record.LimitViolations(), record.Collisions(),
      o.record.empty() ? "" : fmt::format("; wrote {}", o.record));
}

}  // namespace

void RegisterArmsimCommand(CLI::App& app, const CommandContext& ctx) {
  auto o = std::make_shared<ArmsimOptions>();
  CLI::App* cmd =
      app.add_subcommand("armsim", "The simulated arm served over UDP (real time), with faults");
  cmd->add_option("--listen", o->listen, "HOST:PORT to listen on (port 0: any free one)")
      ->capture_default_str();
  cmd->add_option("--port-file", o->port_file, "Write the port listened on to this file");
  cmd->add_option("--record", o->record,
                  "Write the arm's record (setpoints, contacts, ball events) as JSON at exit");
  cmd->add_option("--cell", o->cell_file, "Work-cell file (default: the built-in lab_cell.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--robot", o->robot_file, "Robot file (default: the built-in rbe3001.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--start", o->start, "Joint angles the arm rests at to begin [deg]")
      ->capture_default_str();
  cmd->add_option("--drop", o->drop, "Probability of losing each request and each reply")
      ->capture_default_str();
  cmd->add_option("--delay-ms", o->delay_ms, "Every reply leaves this late [ms]")
      ->capture_default_str();
  cmd->add_option("--stall-joint", o->stall_joint, "Joint (1-3) that stalls; 0: none")
      ->capture_default_str();
  cmd->add_option("--stall-after-s", o->stall_after_s,
                  "The stall begins this long after the first setpoint [s]")
      ->capture_default_str();
  cmd->add_option("--obstacle", o->obstacles,
                  "A sphere x,y,z,r [mm, base frame] the arm collides with (repeatable)");
  cmd->add_option("--duration-s", o->duration_s, "Stop after this long [s] (0: at a signal)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the encoder noise and the drops")
      ->capture_default_str();
  cmd->add_option("--scene", o->scene_file, "Balls from a scene file (as pickplace sort --scene)");
  cmd->add_option("--balls", o->balls, "Balls of a random scene (as pickplace sort --balls)")
      ->check(InRange(0, kMaxSceneBalls))
      ->capture_default_str();
  cmd->add_option("--scene-seed", o->scene_seed,
                  "Seed of the random scene (as pickplace sort --seed)")
      ->capture_default_str();
  cmd->callback([o, ctx]() { RunArmsim(*o, ctx); });
}

}  // namespace pickplace::app
