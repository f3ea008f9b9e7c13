#include "arm_connection.h"

#include <fmt/format.h>

#include <cmath>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/driver/hid_transport.h"
#include "pickplace/driver/udp_transport.h"
#include "pickplace/sim/in_process_transport.h"

namespace pickplace::app {
namespace {

using motion::JointVector;
using motion::kNumJoints;

nlohmann::json Deg(const JointVector& v) {
  return {RadToDeg(v[0]), RadToDeg(v[1]), RadToDeg(v[2])};
}

}  // namespace

JointVector ParseJointsDeg(const std::string& text, const std::string& what) {
  JointVector q;
  size_t pos = 0;
  for (int i = 0; i < kNumJoints; ++i) {
    const size_t comma = text.find(',', pos);
    const bool last = i == kNumJoints - 1;
    if (last != (comma == std::string::npos)) {
      throw Error(
          fmt::format("{} '{}' needs {} comma-separated angles [deg]", what, text, kNumJoints));
    }
    const std::string item = text.substr(pos, last ? std::string::npos : comma - pos);
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(value)) {
      throw Error(fmt::format("{} '{}': '{}' is not a number", what, text, item));
    }
    q[i] = DegToRad(value);
    pos = comma + 1;
  }
  return q;
}

sim::TwinCamera::Poser TwinCameraPoser(const std::string& arm_spec, const ArmLink& arm,
                                       const motion::RobotModel& model,
                                       std::unique_ptr<sim::RemoteTwin>* remote) {
  if (arm.sim) return sim::TwinCamera::Watching(arm.sim.get());
  if (arm_spec.rfind("udp:", 0) == 0) {
    const auto [host, port] = ParseUdpSpec(arm_spec);
    *remote = std::make_unique<sim::RemoteTwin>(host, port, model);
    return sim::TwinCamera::Asking(remote->get());
  }
  throw Error("--camera sim: the twin's camera watches a simulated arm (--arm sim or udp:)");
}

std::pair<std::string, int> ParseUdpSpec(const std::string& spec) {
  const std::string address = spec.rfind("udp:", 0) == 0 ? spec.substr(4) : spec;
  const size_t colon = address.rfind(':');
  int port = 0;
  size_t used = 0;
  try {
    if (colon != std::string::npos) port = std::stoi(address.substr(colon + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (colon == std::string::npos || colon == 0 || used == 0 || used != address.size() - colon - 1 ||
      port < 1 || port > 65535) {
    throw Error(fmt::format("--arm '{}': expected udp:HOST:PORT (port 1-65535)", spec));
  }
  return {address.substr(0, colon), port};
}

ArmLink ConnectArm(const std::string& spec, const motion::RobotModel& model,
                   const cell::WorkCell& cell, const JointVector& sim_start_q,
                   const driver::DriverOptions& options, std::vector<sim::Ball> sim_balls) {
  ArmLink link;
  if (spec == "sim") {
    sim::SimulatedArmOptions arm;
    arm.initial_q = sim_start_q;
    link.sim = std::make_unique<sim::SimulatedArm>(model, cell, std::move(sim_balls), arm);
    link.transport = std::make_unique<sim::InProcessTransport>(link.sim.get());
  } else if (spec.rfind("udp:", 0) == 0) {
    const auto [host, port] = ParseUdpSpec(spec);
    link.transport = std::make_unique<driver::UdpTransport>(host, port);
  } else if (spec == "hid") {
    std::string why;
    std::unique_ptr<driver::HidDevice> device =
        driver::OpenHidDevice(driver::kArmVendorId, driver::kArmProductId, &why);
    if (!device) throw Error("--arm hid: " + why);
    link.transport = std::make_unique<driver::HidTransport>(std::move(device));
  } else {
    throw Error(fmt::format("--arm '{}' is not one of sim, udp:HOST:PORT, hid", spec));
  }
  link.driver = std::make_unique<driver::ArmDriver>(*link.transport, model, options);
  return link;
}

nlohmann::json ExecutionJson(const driver::ExecutionSummary& s, const motion::RobotModel& model) {
  nlohmann::json j = {
      {"status", driver::ToString(s.termination)},   {"message", s.message},
      {"nominal_duration_s", s.nominal_duration_s},  {"duration_s", s.elapsed_s},
      {"rms_error_deg", Deg(s.rms_error)},           {"max_error_deg", Deg(s.max_error)},
      {"final_position_deg", Deg(s.final_position)}, {"cycles", s.cycles},
      {"setpoints_sent", s.setpoints_sent},          {"replies_missed", s.replies_missed}};
  if (s.termination == driver::ExecutionTermination::kRefused)
    j["refusal"] = driver::ToString(s.refusal);
  if (s.termination == driver::ExecutionTermination::kFaulted) {
    j["fault"] = {{"kind", driver::ToString(s.fault.kind)},
                  {"joint", s.fault.joint >= 0 ? nlohmann::json(model.joint(s.fault.joint).name)
                                               : nlohmann::json()},
                  {"time_s", s.fault.time_s}};
  }
  if (s.termination != driver::ExecutionTermination::kSucceeded && s.setpoints_sent > 0) {
    j["held"] = s.held;
    j["hold_position_deg"] = Deg(s.hold_position);
  }
  return j;
}

void PrintExecution(const driver::ExecutionSummary& s, const motion::RobotModel& model) {
  if (s.termination == driver::ExecutionTermination::kRefused && s.samples == 0) {
    fmt::print("refused      {}: {}\n", driver::ToString(s.refusal), s.message);
    return;
  }
  fmt::print("execution    {} in {:.3f} s ({:.3f} s nominal), {} cycles, {} replies missed\n",
             driver::ToString(s.termination), s.elapsed_s, s.nominal_duration_s, s.cycles,
             s.replies_missed);
  for (int j = 0; j < kNumJoints; ++j) {
    fmt::print("  {}  tracking error RMS {:6.3f} deg, max {:6.3f} deg\n", model.joint(j).name,
               RadToDeg(s.rms_error[j]), RadToDeg(s.max_error[j]));
  }
  fmt::print("  final  q [deg] {:9.3f} {:9.3f} {:9.3f}\n", RadToDeg(s.final_position[0]),
             RadToDeg(s.final_position[1]), RadToDeg(s.final_position[2]));
  if (!s.ok()) {
    fmt::print("  reason {}\n", s.message);
    if (s.setpoints_sent > 0) {
      fmt::print("  hold   {} at ({:.2f}, {:.2f}, {:.2f}) deg\n",
                 s.held ? "acknowledged" : "NOT acknowledged", RadToDeg(s.hold_position[0]),
                 RadToDeg(s.hold_position[1]), RadToDeg(s.hold_position[2]));
    }
  }
}

void CheckExecution(const driver::ExecutionSummary& s, const std::string& command,
                    const CommandContext& ctx) {
  if (s.ok()) return;
  if (s.termination == driver::ExecutionTermination::kRefused && s.samples == 0) {
    switch (s.refusal) {
      case driver::Refusal::kInvalidInput:
      case driver::Refusal::kOutsideLimits:
      case driver::Refusal::kOverVelocity:
      case driver::Refusal::kOverAcceleration:
      case driver::Refusal::kGripperRange:
        throw Error(
            fmt::format("{}: refused ({}): {}", command, driver::ToString(s.refusal), s.message));
      default:
        break;
    }
  }
  // A link that never answered is an I/O failure.
  if (s.termination == driver::ExecutionTermination::kFaulted && s.samples == 0 &&
      (s.fault.kind == driver::FaultKind::kWatchdog ||
       s.fault.kind == driver::FaultKind::kLinkError)) {
    throw Error(fmt::format("{}: {}", command, s.message));
  }
  *ctx.exit_code = kExitNoResult;
}

}  // namespace pickplace::app
