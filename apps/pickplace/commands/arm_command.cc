// `pickplace arm status|home|move Q1,Q2,Q3|gripper open|close --arm sim|udp:HOST:PORT|hid`: the
// arm for a person standing at it. Every motion goes through the driver's safety checks (joint
// and velocity limits, a straight joint-space move certified collision-free in the work cell)
// and is monitored; a fault stops the arm holding its position, and the reason is printed.
// Degrees on the command line, radians inside.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "../cli_checks.h"
#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"

namespace pickplace::app {
namespace {

using motion::JointVector;

struct ArmCommandOptions {
  std::string arm = "sim";
  std::string cell_file;    // empty: the built-in lab cell
  std::string robot_file;   // empty: the built-in robot
  std::string target;       // move: "q1,q2,q3" [deg]
  std::string gripper;      // "open" or "close"
  double duration_s = 0.0;  // move: 0 from the limits
  double speed = 0.5;       // move: fraction of the velocity limits when no duration is given
  bool linear = false;      // move: linear instead of sinusoidal interpolation
  double rate_hz = driver::DriverOptions().control_rate_hz;
  double timeout_ms = driver::DriverOptions().reply_timeout_s * 1e3;
};

nlohmann::json Deg(const JointVector& v) {
  return {RadToDeg(v[0]), RadToDeg(v[1]), RadToDeg(v[2])};
}

driver::DriverOptions Driver(const ArmCommandOptions& o) {
  driver::DriverOptions d;
  d.control_rate_hz = o.rate_hz;
  d.reply_timeout_s = o.timeout_ms * 1e-3;
  std::string why;
  if (!d.IsValid(&why)) throw Error("arm: --rate / --timeout-ms: " + why);
  return d;
}

void RunStatus(const ArmCommandOptions& o, const CommandContext& ctx) {
  const motion::RobotModel model = motion::RobotModel::Load(o.robot_file);
  const cell::WorkCell cell = cell::LoadWorkCell(o.cell_file);
  ArmLink arm = ConnectArm(o.arm, model, cell, JointVector::Zero(), Driver(o));
  driver::ArmState state;
  const driver::LinkOutcome read = arm.driver->ReadVelocities(&state);
  if (!read.ok()) {
    throw Error(fmt::format("arm status: {}: {}", driver::ToString(read.result), read.message));
  }
  const Eigen::Vector3d tool = motion::ToolPosition(model, state.position);
  if (ctx.global->json) {
    PrintJson({{"arm", arm.transport->Describe()},
               {"robot", model.name()},
               {"position_deg", Deg(state.position)},
               {"setpoint_deg", Deg(state.setpoint)},
               {"velocity_deg_s", Deg(state.velocity)},
               {"velocity_setpoint_deg_s", Deg(state.velocity_setpoint)},
               {"effort", {state.effort[0], state.effort[1], state.effort[2]}},
               {"within_limits", model.WithinLimits(state.position)},
               {"tool_mm", {tool.x(), tool.y(), tool.z()}}});
    return;
  }
  fmt::print("arm          {} ({})\n", arm.transport->Describe(), model.name());
  const auto row = [](const char* what, const JointVector& v, const char* unit) {
    fmt::print("{:<12} {:9.3f} {:9.3f} {:9.3f} {}\n", what, RadToDeg(v[0]), RadToDeg(v[1]),
               RadToDeg(v[2]), unit);
  };
  row("position", state.position, "deg");
  row("setpoint", state.setpoint, "deg");
  row("velocity", state.velocity, "deg/s");
  fmt::print("tool at      {:.2f} {:.2f} {:.2f} mm{}\n", tool.x(), tool.y(), tool.z(),
             model.WithinLimits(state.position) ? "" : " (OUTSIDE the joint limits)");
}

void Report(const driver::ExecutionSummary& s, const motion::RobotModel& model,
            const std::string& command, const std::string& arm_name, const CommandContext& ctx) {
  CheckExecution(s, command, ctx);
  if (ctx.global->json) {
    nlohmann::json j = ExecutionJson(s, model);
    j["arm"] = arm_name;
    PrintJson(j);
    return;
  }
  fmt::print("arm          {}\n", arm_name);
  PrintExecution(s, model);
}

// home / move: one straight joint-space move, certified in the cell.
void RunMove(const ArmCommandOptions& o, bool home, const CommandContext& ctx) {
  const std::string command = home ? "arm home" : "arm move";
  const JointVector target = home ? JointVector::Zero() : ParseJointsDeg(o.target, command);
  if (!(o.duration_s >= 0.0) || !(o.speed > 0.0 && o.speed <= 1.0)) {
    throw Error(fmt::format("{}: --duration-s must be >= 0 and --speed in (0, 1], got {} and {}",
                            command, o.duration_s, o.speed));
  }
  const motion::RobotModel model = motion::RobotModel::Load(o.robot_file);
  const cell::WorkCell cell = cell::LoadWorkCell(o.cell_file);
  const motion::CollisionChecker checker(model, motion::MakeCollisionWorld(cell));
  ArmLink arm = ConnectArm(o.arm, model, cell, JointVector::Zero(), Driver(o));
  driver::MoveOptions move;
  move.mode = o.linear ? driver::SetpointMode::kLinear : driver::SetpointMode::kSinusoidal;
  move.duration_s = o.duration_s;
  move.speed_scale = o.speed;
  const driver::ExecutionSummary s = arm.driver->MoveTo(target, checker, move);
  Report(s, model, command, arm.transport->Describe(), ctx);
}

void RunGripper(const ArmCommandOptions& o, const CommandContext& ctx) {
  if (o.gripper != "open" && o.gripper != "close") {
    throw Error(fmt::format("arm gripper: '{}' is not open or close", o.gripper));
  }
  const motion::RobotModel model = motion::RobotModel::Load(o.robot_file);
  const cell::WorkCell cell = cell::LoadWorkCell(o.cell_file);
  ArmLink arm = ConnectArm(o.arm, model, cell, JointVector::Zero(), Driver(o));
  const driver::ExecutionSummary s =
      o.gripper == "open" ? arm.driver->OpenGripper() : arm.driver->CloseGripper();
  Report(s, model, "arm gripper", arm.transport->Describe(), ctx);
}

}  // namespace

void RegisterArmCommand(CLI::App& app, const CommandContext& ctx) {
  auto o = std::make_shared<ArmCommandOptions>();
  CLI::App* cmd = app.add_subcommand("arm", "Drive the arm: status, home, move, gripper");
  cmd->require_subcommand(1);
  cmd->fallthrough();
  cmd->add_option("--arm", o->arm, kArmFlagHelp)->capture_default_str();
  cmd->add_option("--cell", o->cell_file, "Work-cell file (default: the built-in lab_cell.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--robot", o->robot_file, "Robot file (default: the built-in rbe3001.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rate", o->rate_hz, "Control rate: position reads per second while moving [Hz]")
      ->check(InRange(kMinControlRateHz, kMaxControlRateHz, "Hz"))
      ->capture_default_str();
  cmd->add_option("--timeout-ms", o->timeout_ms, "Reply timeout of one exchange [ms]")
      ->capture_default_str();
  cmd->footer(
      "Exit status 1 for a refused target (outside the limits, too fast) or an arm that does not "
      "answer, 3 for a move that is not collision-free or a fault (the arm then holds).\n");

  CLI::App* status = cmd->add_subcommand("status", "Positions, setpoints and velocities");
  status->callback([o, ctx]() { RunStatus(*o, ctx); });

  CLI::App* home = cmd->add_subcommand("home", "Move to all joints at 0 deg");
  CLI::App* move = cmd->add_subcommand("move", "Move to joint angles Q1,Q2,Q3 [deg]");
  move->add_option("target", o->target, "Joint angles q1,q2,q3 [deg]")->required();
  for (CLI::App* m : {home, move}) {
    m->add_option("--duration-s", o->duration_s,
                  "Duration of the move [s] (0: from the velocity limits and --speed)")
        ->capture_default_str();
    m->add_option("--speed", o->speed, "Fraction of the velocity limits, when no duration")
        ->capture_default_str();
    m->add_flag("--linear", o->linear, "Linear instead of sinusoidal interpolation");
  }
  home->callback([o, ctx]() { RunMove(*o, true, ctx); });
  move->callback([o, ctx]() { RunMove(*o, false, ctx); });

  CLI::App* gripper = cmd->add_subcommand("gripper", "Open or close the gripper (and wait)");
  gripper->add_option("action", o->gripper, "open or close")->required();
  gripper->callback([o, ctx]() { RunGripper(*o, ctx); });
}

}  // namespace pickplace::app
