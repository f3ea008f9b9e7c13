// What `pickplace arm` and `pickplace plan --execute` share: the --arm flag (sim, udp:HOST:PORT,
// hid), a driver on the arm it names, and how an execution is reported.
//
//   ArmLink arm = ConnectArm("udp:127.0.0.1:5000", model, cell, q_start, driver_options);
//   const driver::ExecutionSummary s = arm.driver->Execute(trajectory, checker);
//   PrintExecution(s, ctx);
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../command.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/driver/transport.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/sim/twin_link.h"

namespace pickplace::app {

// The --arm flag's help text.
inline constexpr const char* kArmFlagHelp =
    "The arm: sim (the simulated arm in-process, starting at rest), udp:HOST:PORT (one speaking "
    "the protocol over UDP, e.g. pickplace armsim), or hid (the lab arm on USB, 16c0:0486)";

struct ArmLink {
  std::unique_ptr<sim::SimulatedArm> sim;  // --arm sim only
  std::unique_ptr<driver::Transport> transport;
  std::unique_ptr<driver::ArmDriver> driver;
};

// Connects to the arm `spec` names; the simulated arm starts at rest at `sim_start_q` [rad] in
// `cell` with `sim_balls`. Throws pickplace::Error naming the spec when it is malformed or the
// device cannot be opened.
ArmLink ConnectArm(const std::string& spec, const motion::RobotModel& model,
                   const cell::WorkCell& cell, const motion::JointVector& sim_start_q,
                   const driver::DriverOptions& options = {},
                   std::vector<sim::Ball> sim_balls = {});
// How the twin's camera poses the arm it draws (--camera sim): watching the in-process simulated
// arm, or asking the one behind udp:HOST:PORT, through `*remote` (made here, kept by the caller).
// Throws pickplace::Error for any other arm.
sim::TwinCamera::Poser TwinCameraPoser(const std::string& arm_spec, const ArmLink& arm,
                                       const motion::RobotModel& model,
                                       std::unique_ptr<sim::RemoteTwin>* remote);
// The host and port of a udp:HOST:PORT spec; throws pickplace::Error naming it when malformed.
std::pair<std::string, int> ParseUdpSpec(const std::string& spec);

// "Q1,Q2,Q3" [deg] as radians; throws pickplace::Error naming `what` and the text.
motion::JointVector ParseJointsDeg(const std::string& text, const std::string& what);

// An execution as JSON (degrees, seconds).
nlohmann::json ExecutionJson(const driver::ExecutionSummary& s, const motion::RobotModel& model);
// As lines for a person: status, duration, per joint RMS and max tracking error, the fault.
void PrintExecution(const driver::ExecutionSummary& s, const motion::RobotModel& model);

// Before printing: the exit code an execution deserves. 0 success; 1 (by throwing
// pickplace::Error) for a refusal of bad input (outside the limits, too fast, a gripper byte out
// of range) and an arm that never answered; 3 for what a valid request may meet (not certified,
// not at the start, a fault, a stop).
void CheckExecution(const driver::ExecutionSummary& s, const std::string& command,
                    const CommandContext& ctx);

}  // namespace pickplace::app
