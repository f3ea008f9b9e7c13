#include "pickplace/driver/arm_driver.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "internal/control_cycle.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/motion_plan.h"

namespace pickplace::driver {
namespace {

// Slots of a control cycle's exchanges: a setpoint or gripper command, then the position query.
constexpr int kMaxExchanges = 2;
using internal::DegTriple;
using internal::IsUnknownCommandReply;
using internal::kJumpSlackRad;
using internal::kMinDurationPeriods;
using internal::kMinReplyWaitPeriods;
using internal::kStallHistory;
using internal::SetpointPacket;
// A sinusoidal move q0 + d (1 - cos(pi u)) / 2 over T peaks at pi/2 d/T in velocity and
// pi^2/2 d/T^2 in acceleration; a linear one moves at d/T.
constexpr double kSinusoidalVelocityFactor = std::numbers::pi / 2.0;
constexpr double kSinusoidalAccelerationFactor = std::numbers::pi * std::numbers::pi / 2.0;

double Deg(double rad) { return RadToDeg(rad); }

bool AllFinite(const JointVector& v) { return v.allFinite(); }

JointVector FromDeg(const MotorFloats& v) {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q[j] = DegToRad(static_cast<double>(v[j]));
  return q;
}

const Packet kPositionsQuery = Encode(Request{PositionsQuery{}});
const Packet kVelocitiesQuery = Encode(Request{VelocitiesQuery{}});

}  // namespace

// ---------------------------------------------------------------------------------------------
// Names and options.

const char* ToString(LinkResult result) {
  switch (result) {
    case LinkResult::kOk:
      return "ok";
    case LinkResult::kNoReply:
      return "no reply";
    case LinkResult::kIoError:
      return "i/o error";
    case LinkResult::kRejected:
      return "rejected";
    case LinkResult::kMalformed:
      return "malformed reply";
  }
  return "?";
}

const char* ToString(ExecutionTermination status) {
  switch (status) {
    case ExecutionTermination::kSucceeded:
      return "succeeded";
    case ExecutionTermination::kRefused:
      return "refused";
    case ExecutionTermination::kFaulted:
      return "faulted";
    case ExecutionTermination::kStopped:
      return "stopped";
  }
  return "?";
}

const char* ToString(Refusal refusal) {
  switch (refusal) {
    case Refusal::kNone:
      return "none";
    case Refusal::kInvalidInput:
      return "invalid input";
    case Refusal::kOutsideLimits:
      return "outside the joint limits";
    case Refusal::kOverVelocity:
      return "over the velocity limit";
    case Refusal::kOverAcceleration:
      return "over the acceleration limit";
    case Refusal::kNotCertified:
      return "not certified collision-free";
    case Refusal::kStartMismatch:
      return "does not start where the arm is";
    case Refusal::kGripperRange:
      return "gripper command out of range";
  }
  return "?";
}

const char* ToString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kNone:
      return "none";
    case FaultKind::kWatchdog:
      return "watchdog";
    case FaultKind::kLinkError:
      return "link error";
    case FaultKind::kRejected:
      return "command rejected";
    case FaultKind::kMalformedReply:
      return "malformed reply";
    case FaultKind::kPathTolerance:
      return "path tolerance";
    case FaultKind::kStall:
      return "stall";
    case FaultKind::kGoalNotReached:
      return "goal not reached";
  }
  return "?";
}

bool SafetyOptions::IsValid(std::string* why) const {
  if (!(limit_tolerance >= 0.0 && limit_tolerance < 1.0)) {
    *why = fmt::format("safety.limit_tolerance must be in [0, 1), got {}", limit_tolerance);
    return false;
  }
  if (!(start_tolerance_rad > 0.0 && std::isfinite(start_tolerance_rad))) {
    *why = fmt::format("safety.start_tolerance_rad must be > 0, got {}", start_tolerance_rad);
    return false;
  }
  return true;
}

bool MonitorOptions::IsValid(std::string* why) const {
  const auto positive = [&](double v, const char* name) {
    if (v > 0.0 && std::isfinite(v)) return true;
    *why = fmt::format("monitor.{} must be > 0, got {}", name, v);
    return false;
  };
  for (int j = 0; j < kNumJoints; ++j) {
    if (!positive(path_tolerance_rad[j], "path_tolerance_rad") ||
        !positive(goal_tolerance_rad[j], "goal_tolerance_rad")) {
      return false;
    }
  }
  if (!positive(settle_time_s, "settle_time_s") ||
      !positive(goal_time_margin_s, "goal_time_margin_s") ||
      !positive(stall_window_s, "stall_window_s") ||
      !positive(stall_min_travel_rad, "stall_min_travel_rad") ||
      !positive(stall_min_error_rad, "stall_min_error_rad") ||
      !positive(watchdog_s, "watchdog_s")) {
    return false;
  }
  if (!(duration_scale >= 1.0 && std::isfinite(duration_scale))) {
    *why = fmt::format("monitor.duration_scale must be >= 1, got {}", duration_scale);
    return false;
  }
  if (!(stall_follow_ratio > 0.0 && stall_follow_ratio < 1.0)) {
    *why = fmt::format("monitor.stall_follow_ratio must be in (0, 1), got {}", stall_follow_ratio);
    return false;
  }
  return true;
}

bool DriverOptions::IsValid(std::string* why) const {
  if (!(control_rate_hz > 0.0 && std::isfinite(control_rate_hz))) {
    *why = fmt::format("control_rate_hz must be > 0, got {}", control_rate_hz);
    return false;
  }
  if (!(setpoint_lead_periods >= 1.0 && std::isfinite(setpoint_lead_periods))) {
    *why = fmt::format("setpoint_lead_periods must be >= 1, got {}", setpoint_lead_periods);
    return false;
  }
  if (!(reply_timeout_s > 0.0 && std::isfinite(reply_timeout_s))) {
    *why = fmt::format("reply_timeout_s must be > 0, got {}", reply_timeout_s);
    return false;
  }
  if (!(gripper_open_s >= 0.0 && std::isfinite(gripper_open_s)) ||
      !(gripper_close_s >= 0.0 && std::isfinite(gripper_close_s))) {
    *why = fmt::format("gripper_open_s and gripper_close_s must be >= 0, got {} and {}",
                       gripper_open_s, gripper_close_s);
    return false;
  }
  if (stop_attempts < 1) {
    *why = fmt::format("stop_attempts must be >= 1, got {}", stop_attempts);
    return false;
  }
  if (!safety.IsValid(why) || !monitor.IsValid(why)) return false;
  if (monitor.stall_window_s * control_rate_hz > kStallHistory - 2) {
    *why = fmt::format(
        "monitor.stall_window_s {} s at {} Hz spans more than the {} cycles stall detection "
        "keeps",
        monitor.stall_window_s, control_rate_hz, kStallHistory - 2);
    return false;
  }
  return true;
}

bool MoveOptions::IsValid(std::string* why) const {
  if (!(duration_s >= 0.0 && std::isfinite(duration_s))) {
    *why = fmt::format("move duration must be >= 0 s, got {}", duration_s);
    return false;
  }
  if (!(speed_scale > 0.0 && speed_scale <= 1.0)) {
    *why = fmt::format("move speed_scale must be in (0, 1], got {}", speed_scale);
    return false;
  }
  return true;
}

std::string ExecutionSummary::BriefReport() const {
  if (termination == ExecutionTermination::kRefused && samples == 0) {
    return fmt::format("refused ({}): {}", ToString(refusal), message);
  }
  std::string head;
  switch (termination) {
    case ExecutionTermination::kSucceeded:
      head = "succeeded";
      break;
    case ExecutionTermination::kRefused:
      head = fmt::format("refused mid-run ({}): {};", ToString(refusal), message);
      break;
    case ExecutionTermination::kFaulted:
      head = fmt::format("faulted ({}): {};", ToString(fault.kind), message);
      break;
    case ExecutionTermination::kStopped:
      head = "stopped on request;";
      break;
  }
  std::string text = fmt::format(
      "{} {:.3f} s ({:.3f} s nominal), tracking RMS {:.3f} {:.3f} {:.3f} deg, max {:.3f} {:.3f} "
      "{:.3f} deg, {} cycles, {} replies missed",
      head, elapsed_s, nominal_duration_s, Deg(rms_error[0]), Deg(rms_error[1]), Deg(rms_error[2]),
      Deg(max_error[0]), Deg(max_error[1]), Deg(max_error[2]), cycles, replies_missed);
  if (termination != ExecutionTermination::kSucceeded) {
    text += held ? fmt::format("; holding at {}", DegTriple(hold_position))
                 : std::string("; the hold was not acknowledged");
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// What the arm should be doing at time t of a run.

struct ArmDriver::Reference {
  ReferenceKind kind = ReferenceKind::kHold;
  const motion::JointTrajectory* trajectory = nullptr;  // kTrajectory
  JointVector from = JointVector::Zero();  // kFirmwareMove: start; kHold: the held position
  JointVector to = JointVector::Zero();    // kFirmwareMove: target
  SetpointMode mode = SetpointMode::kLinear;
  double duration_s = 0.0;   // nominal [s]
  int gripper_command = -1;  // kHold: the byte to send first

  // Where the arm should be at run time t [s]; a firmware move started at move_t0_s.
  JointVector Position(double t, double move_t0_s) const {
    switch (kind) {
      case ReferenceKind::kTrajectory:
        return trajectory->Position(t);
      case ReferenceKind::kFirmwareMove: {
        const double u = duration_s > 0.0 ? std::clamp((t - move_t0_s) / duration_s, 0.0, 1.0)
                                          : (t >= move_t0_s ? 1.0 : 0.0);
        const double f =
            mode == SetpointMode::kLinear ? u : 0.5 * (1.0 - std::cos(std::numbers::pi * u));
        return from + (to - from) * f;
      }
      case ReferenceKind::kHold:
        return from;
    }
    return from;
  }
  JointVector End() const {
    return kind == ReferenceKind::kTrajectory ? trajectory->End()
                                              : (kind == ReferenceKind::kHold ? from : to);
  }
};

// ---------------------------------------------------------------------------------------------

ArmDriver::ArmDriver(Transport& transport, motion::RobotModel model, DriverOptions options)
    : transport_(&transport), model_(std::move(model)), options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("arm driver: " + why);
}

bool ArmDriver::DecodePositions(const Exchange& x, ArmState* state, LinkOutcome* outcome) {
  if (IsUnknownCommandReply(x.reply)) {
    *outcome = {LinkResult::kRejected, "the arm does not know command 1910 (answered 99)"};
    return false;
  }
  Reply reply;
  const DecodeStatus status = DecodeReply(x.reply, &reply);
  const auto* positions = std::get_if<PositionsReport>(&reply);
  if (status != DecodeStatus::kOk || positions == nullptr) {
    *outcome = {LinkResult::kMalformed,
                fmt::format("the positions reply does not decode: {}", ToString(status))};
    return false;
  }
  state->time_s = x.sent_s;
  state->position = FromDeg(positions->position_deg);
  state->setpoint = FromDeg(positions->setpoint_deg);
  return true;
}

LinkOutcome ArmDriver::Query(std::span<Exchange> exchanges, double give_up_s) {
  Clock& clock = transport_->clock();
  for (;;) {
    const double now = clock.NowS();
    const LinkStatus status =
        Transact(*transport_, exchanges, std::min(now + options_.reply_timeout_s, give_up_s));
    if (status == LinkStatus::kOk) return {};
    if (clock.NowS() >= give_up_s) {
      if (status == LinkStatus::kIoError) {
        return {LinkResult::kIoError,
                fmt::format("{} fails: {}", transport_->Describe(), transport_->last_error())};
      }
      return {LinkResult::kNoReply,
              fmt::format(
                  "{} did not answer within {:.0f} ms{}", transport_->Describe(),
                  options_.monitor.watchdog_s * 1e3,
                  transport_->last_error().empty() ? "" : " (" + transport_->last_error() + ")")};
    }
    // An I/O error may be passing (a refused datagram while a server starts): wait a timeout.
    if (status == LinkStatus::kIoError) clock.SleepUntilS(now + options_.reply_timeout_s);
  }
}

LinkOutcome ArmDriver::ReadState(ArmState* state) {
  std::array<Exchange, 1> x;
  x[0].request = kPositionsQuery;
  const double give_up = transport_->clock().NowS() + options_.monitor.watchdog_s;
  LinkOutcome outcome = Query(x, give_up);
  if (!outcome.ok()) return outcome;
  ArmState read = last_state_;
  if (!DecodePositions(x[0], &read, &outcome)) return outcome;
  last_state_ = read;
  *state = read;
  return outcome;
}

LinkOutcome ArmDriver::ReadVelocities(ArmState* state) {
  std::array<Exchange, 2> x;
  x[0].request = kPositionsQuery;
  x[1].request = kVelocitiesQuery;
  const double give_up = transport_->clock().NowS() + options_.monitor.watchdog_s;
  LinkOutcome outcome = Query(x, give_up);
  if (!outcome.ok()) return outcome;
  ArmState read = last_state_;
  if (!DecodePositions(x[0], &read, &outcome)) return outcome;
  if (IsUnknownCommandReply(x[1].reply)) {
    return {LinkResult::kRejected, "the arm does not know command 1822 (answered 99)"};
  }
  Reply reply;
  const DecodeStatus status = DecodeReply(x[1].reply, &reply);
  const auto* v = std::get_if<VelocitiesReport>(&reply);
  if (status != DecodeStatus::kOk || v == nullptr) {
    return {LinkResult::kMalformed,
            fmt::format("the velocities reply does not decode: {}", ToString(status))};
  }
  read.velocity = FromDeg(v->velocity_deg_s);
  read.velocity_setpoint = FromDeg(v->velocity_setpoint_deg_s);
  for (int j = 0; j < kNumJoints; ++j) read.effort[j] = v->effort[j];
  last_state_ = read;
  *state = read;
  return outcome;
}

ExecutionSummary ArmDriver::Refuse(Refusal refusal, std::string message, double nominal_s) const {
  ExecutionSummary s;
  s.termination = ExecutionTermination::kRefused;
  s.refusal = refusal;
  s.message = std::move(message);
  s.nominal_duration_s = nominal_s;
  s.final_position = last_state_.position;
  return s;
}

namespace {

ExecutionSummary LinkFault(const LinkOutcome& outcome, const JointVector& position) {
  ExecutionSummary s;
  s.termination = ExecutionTermination::kFaulted;
  switch (outcome.result) {
    case LinkResult::kRejected:
      s.fault.kind = FaultKind::kRejected;
      break;
    case LinkResult::kMalformed:
      s.fault.kind = FaultKind::kMalformedReply;
      break;
    case LinkResult::kIoError:
      s.fault.kind = FaultKind::kLinkError;
      break;
    default:
      s.fault.kind = FaultKind::kWatchdog;
      break;
  }
  s.fault.message = outcome.message;
  s.message = outcome.message;
  s.final_position = position;
  return s;
}

}  // namespace

ExecutionSummary ArmDriver::CheckTrajectory(const motion::JointTrajectory& trajectory,
                                            const motion::CollisionChecker& checker) const {
  const double nominal = trajectory.duration();
  if (trajectory.empty()) return Refuse(Refusal::kInvalidInput, "the trajectory is empty", 0.0);
  const motion::TrajectoryPeaks peaks = trajectory.Peaks();
  JointVector lo, hi;
  trajectory.PositionRange(&lo, &hi);
  if (!std::isfinite(nominal) || !AllFinite(lo) || !AllFinite(hi) || !AllFinite(peaks.velocity) ||
      !AllFinite(peaks.acceleration)) {
    return Refuse(Refusal::kInvalidInput, "the trajectory has non-finite values", nominal);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const motion::JointSpec& spec = model_.joint(j);
    if (lo[j] < spec.min - motion::kJointLimitTolerance ||
        hi[j] > spec.max + motion::kJointLimitTolerance) {
      return Refuse(Refusal::kOutsideLimits,
                    fmt::format("{} reaches {:.2f} .. {:.2f} deg, outside its limits {:.2f} .. "
                                "{:.2f} deg",
                                spec.name, Deg(lo[j]), Deg(hi[j]), Deg(spec.min), Deg(spec.max)),
                    nominal);
    }
    const double slack = 1.0 + options_.safety.limit_tolerance;
    if (peaks.velocity[j] > spec.max_velocity * slack) {
      return Refuse(Refusal::kOverVelocity,
                    fmt::format("{} peaks at {:.1f} deg/s, over its limit {:.1f} deg/s", spec.name,
                                Deg(peaks.velocity[j]), Deg(spec.max_velocity)),
                    nominal);
    }
    if (peaks.acceleration[j] > spec.max_acceleration * slack) {
      return Refuse(Refusal::kOverAcceleration,
                    fmt::format("{} peaks at {:.1f} deg/s^2, over its limit {:.1f} deg/s^2",
                                spec.name, Deg(peaks.acceleration[j]), Deg(spec.max_acceleration)),
                    nominal);
    }
  }
  double last_valid = 0.0;
  if (!motion::IsTrajectoryValid(checker, trajectory, &last_valid)) {
    return Refuse(Refusal::kNotCertified,
                  "the collision checker does not certify the trajectory: " +
                      motion::DescribeFirstCollision(checker, trajectory, last_valid),
                  nominal);
  }
  ExecutionSummary s;
  s.nominal_duration_s = nominal;
  return s;
}

ExecutionSummary ArmDriver::Execute(const motion::JointTrajectory& trajectory,
                                    const motion::CollisionChecker& checker, ExecutionLog* log) {
  const double nominal = trajectory.duration();
  if (ExecutionSummary checked = CheckTrajectory(trajectory, checker); !checked.ok()) {
    return checked;
  }
  ArmState state;
  if (const LinkOutcome read = ReadState(&state); !read.ok()) {
    return LinkFault(read, last_state_.position);
  }
  const JointVector start = trajectory.Start();
  const double start_off = (state.position - start).cwiseAbs().maxCoeff();
  const double setpoint_off = (state.setpoint - start).cwiseAbs().maxCoeff();
  if (start_off > options_.safety.start_tolerance_rad ||
      setpoint_off > options_.safety.start_tolerance_rad) {
    return Refuse(Refusal::kStartMismatch,
                  fmt::format("the trajectory starts at {}, the arm is at {} (setpoint {}); "
                              "tolerance {:.2f} deg",
                              DegTriple(start), DegTriple(state.position),
                              DegTriple(state.setpoint), Deg(options_.safety.start_tolerance_rad)),
                  nominal);
  }
  Reference reference;
  reference.kind = ReferenceKind::kTrajectory;
  reference.trajectory = &trajectory;
  reference.from = state.setpoint;
  reference.duration_s = nominal;
  return Run(reference, log);
}

ExecutionSummary ArmDriver::MoveTo(const JointVector& q, const motion::CollisionChecker& checker,
                                   const MoveOptions& move, ExecutionLog* log) {
  std::string why;
  if (!move.IsValid(&why)) throw Error("arm driver: " + why);
  if (!AllFinite(q)) return Refuse(Refusal::kInvalidInput, "the target is not finite", 0.0);
  for (int j = 0; j < kNumJoints; ++j) {
    const motion::JointSpec& spec = model_.joint(j);
    if (q[j] < spec.min - motion::kJointLimitTolerance ||
        q[j] > spec.max + motion::kJointLimitTolerance) {
      return Refuse(Refusal::kOutsideLimits,
                    fmt::format("{} target {:.2f} deg is outside its limits {:.2f} .. {:.2f} deg",
                                spec.name, Deg(q[j]), Deg(spec.min), Deg(spec.max)),
                    0.0);
    }
  }
  ArmState state;
  if (const LinkOutcome read = ReadState(&state); !read.ok()) {
    return LinkFault(read, last_state_.position);
  }
  const JointVector from = state.setpoint;
  if (!model_.WithinLimits(from, motion::kJointLimitTolerance)) {
    return Refuse(Refusal::kOutsideLimits,
                  fmt::format("the arm's setpoint {} is outside the joint limits", DegTriple(from)),
                  0.0);
  }
  const bool sinusoidal = move.mode == SetpointMode::kSinusoidal;
  const double velocity_factor = sinusoidal ? kSinusoidalVelocityFactor : 1.0;
  double duration = move.duration_s;
  const JointVector delta = (q - from).cwiseAbs();
  if (duration == 0.0) {
    duration = 1.0 / options_.control_rate_hz;
    for (int j = 0; j < kNumJoints; ++j) {
      const motion::JointSpec& spec = model_.joint(j);
      duration =
          std::max(duration, velocity_factor * delta[j] / (move.speed_scale * spec.max_velocity));
      if (sinusoidal) {
        duration = std::max(duration, std::sqrt(kSinusoidalAccelerationFactor * delta[j] /
                                                (move.speed_scale * spec.max_acceleration)));
      }
    }
  }
  const double slack = 1.0 + options_.safety.limit_tolerance;
  for (int j = 0; j < kNumJoints; ++j) {
    const motion::JointSpec& spec = model_.joint(j);
    const double velocity = velocity_factor * delta[j] / duration;
    if (velocity > spec.max_velocity * slack) {
      return Refuse(
          Refusal::kOverVelocity,
          fmt::format("{} would move {:.2f} deg in {:.3f} s, peaking at {:.1f} deg/s "
                      "(limit {:.1f} deg/s)",
                      spec.name, Deg(delta[j]), duration, Deg(velocity), Deg(spec.max_velocity)),
          duration);
    }
    const double acceleration = kSinusoidalAccelerationFactor * delta[j] / (duration * duration);
    if (sinusoidal && acceleration > spec.max_acceleration * slack) {
      return Refuse(Refusal::kOverAcceleration,
                    fmt::format("{} would move {:.2f} deg in {:.3f} s, peaking at {:.1f} deg/s^2 "
                                "(limit {:.1f} deg/s^2)",
                                spec.name, Deg(delta[j]), duration, Deg(acceleration),
                                Deg(spec.max_acceleration)),
                    duration);
    }
  }
  if (!checker.IsMotionValid(from, q)) {
    const motion::ClearanceReport end = checker.Clearance(q);
    return Refuse(
        Refusal::kNotCertified,
        fmt::format("the straight move from {} to {} is not collision-free{}", DegTriple(from),
                    DegTriple(q),
                    end.clearance <= 0.0 ? " (at its end: " + checker.Describe(end) + ")" : ""),
        duration);
  }
  Reference reference;
  reference.kind = ReferenceKind::kFirmwareMove;
  reference.from = from;
  reference.to = q;
  reference.mode = move.mode;
  reference.duration_s = duration;
  return Run(reference, log);
}

ExecutionSummary ArmDriver::Home(const motion::CollisionChecker& checker, const MoveOptions& move) {
  return MoveTo(JointVector::Zero(), checker, move);
}

ExecutionSummary ArmDriver::SetGripper(int command, double wait_s) {
  const motion::GripperSpec& g = model_.gripper();
  if (command < g.min_command || command > g.max_command) {
    return Refuse(Refusal::kGripperRange,
                  fmt::format("gripper command {} is outside {}'s range {} .. {}", command,
                              model_.name(), g.min_command, g.max_command),
                  wait_s);
  }
  if (!(wait_s >= 0.0 && std::isfinite(wait_s))) {
    return Refuse(Refusal::kInvalidInput, fmt::format("gripper wait {} s is not >= 0", wait_s),
                  0.0);
  }
  ArmState state;
  if (const LinkOutcome read = ReadState(&state); !read.ok()) {
    return LinkFault(read, last_state_.position);
  }
  Reference reference;
  reference.kind = ReferenceKind::kHold;
  reference.from = state.position;
  reference.duration_s = wait_s;
  reference.gripper_command = command;
  return Run(reference, nullptr);
}

ExecutionSummary ArmDriver::OpenGripper() {
  return SetGripper(model_.gripper().open_command, options_.gripper_open_s);
}

ExecutionSummary ArmDriver::CloseGripper() {
  return SetGripper(model_.gripper().closed_command, options_.gripper_close_s);
}

void ArmDriver::Hold(ExecutionSummary* summary) {
  // The hold asks for no motion (the arm is there), so the setpoint jump check does not apply.
  JointVector q = last_state_.position;
  for (int j = 0; j < kNumJoints; ++j) {
    q[j] = std::clamp(q[j], model_.joint(j).min, model_.joint(j).max);
  }
  summary->hold_position = q;
  std::array<Exchange, 1> x;
  x[0].request = SetpointPacket(q, 0.0, SetpointMode::kLinear);
  Clock& clock = transport_->clock();
  for (int attempt = 0; attempt < options_.stop_attempts; ++attempt) {
    ++summary->setpoints_sent;
    if (Transact(*transport_, x, clock.NowS() + options_.reply_timeout_s) == LinkStatus::kOk) {
      summary->held = !IsUnknownCommandReply(x[0].reply);
      return;
    }
    ++summary->replies_missed;
  }
}

LinkOutcome ArmDriver::Stop() {
  ArmState state;
  ReadState(&state);  // the latest position if the arm answers; the last known one otherwise
  ExecutionSummary summary;
  Hold(&summary);
  if (summary.held) return {};
  return {LinkResult::kNoReply,
          fmt::format("the hold setpoint {} was not acknowledged in {} attempts",
                      DegTriple(summary.hold_position), options_.stop_attempts)};
}

ExecutionSummary ArmDriver::Run(const Reference& reference, ExecutionLog* log) {
  stop_requested_.store(false);
  Clock& clock = transport_->clock();
  const MonitorOptions& mo = options_.monitor;
  const double period = 1.0 / options_.control_rate_hz;
  const double min_duration = kMinDurationPeriods * period;
  const double nominal = reference.duration_s;
  const double deadline = nominal * mo.duration_scale + mo.goal_time_margin_s;
  const JointVector goal = reference.End();
  const bool streaming = reference.kind == ReferenceKind::kTrajectory;

  if (log != nullptr) {
    log->samples.clear();
    log->samples.reserve(static_cast<size_t>(std::ceil(deadline / period)) + 16);
  }

  ExecutionSummary s;
  s.nominal_duration_s = nominal;
  internal::ExecutionMonitor monitor(model_, mo);
  const auto finish = [&](ExecutionTermination status) { s.termination = status; };
  const auto fault = [&](const Fault& f) {
    s.termination = ExecutionTermination::kFaulted;
    s.fault = f;
    s.message = f.message;
  };

  // The last acknowledged target's trajectory time; whether any setpoint was acknowledged.
  double confirmed_s = 0.0;
  bool streamed = false;
  const double lead = options_.setpoint_lead_periods * period;
  bool command_acked = false;  // the move's setpoint or the gripper byte
  double move_t0 = 0.0;        // run time the firmware move's (last) send went out [s]
  double last_reply = 0.0;     // run time of the last position reply [s]
  bool done = false;

  // The trajectory's own clock runs with the wall's, but a late cycle advances it by at most the
  // setpoint lead (what the firmware had to go on): when the driver falls behind, the trajectory
  // slows down for a moment (the allowed duration scaling covers it) instead of asking the arm to
  // catch up.
  double trajectory_s = 0.0;
  const double t0 = clock.NowS();
  double previous = t0;
  double now_s = 0.0;
  for (long k = 0; !done; ++k) {
    double scheduled = t0 + k * period;
    const double wall = clock.NowS();
    if (wall > scheduled + period) {
      k = static_cast<long>((wall - t0) / period);  // late: skip the missed cycles
      scheduled = t0 + k * period;
    }
    clock.SleepUntilS(scheduled);
    const double now = clock.NowS();
    now_s = now - t0;
    trajectory_s += std::min(now - previous, lead);
    previous = now;
    s.max_cycle_late_s = std::max(s.max_cycle_late_s, now - scheduled);
    ++s.cycles;
    if (stop_requested_.load()) {
      finish(ExecutionTermination::kStopped);
      s.message = "stopped on request";
      break;
    }

    // This cycle's exchanges: a command, if one is due, then the positions.
    std::array<Exchange, kMaxExchanges> x;
    int n = 0;
    int command = -1;
    double target_s = 0.0;
    JointVector target_q = JointVector::Zero();
    if (streaming && confirmed_s < nominal) {
      // The firmware should be at the trajectory's position now (at the arm's setpoint before
      // the first is in): the target is `lead` ahead, reached in as long.
      target_s = std::min(trajectory_s + lead, nominal);
      double duration = std::max(target_s - trajectory_s, min_duration);
      target_q = reference.trajectory->Position(target_s);
      const JointVector from_q =
          streamed ? reference.trajectory->Position(trajectory_s) : reference.from;
      if (!streamed) {
        // The first setpoint also covers the firmware setpoint's offset from the start (within
        // the start tolerance): it takes as long as the velocity limits need for that.
        for (int j = 0; j < kNumJoints; ++j) {
          duration =
              std::max(duration, std::abs(target_q[j] - from_q[j]) / model_.joint(j).max_velocity);
        }
      }
      if (!internal::CheckSetpoint(model_, options_.safety, from_q, target_q, duration, target_s,
                                   &s)) {
        done = true;
        break;
      }
      command = n;
      x[n++].request = SetpointPacket(target_q, duration, SetpointMode::kLinear);
    } else if (reference.kind == ReferenceKind::kFirmwareMove && !command_acked) {
      command = n;
      move_t0 = now_s;
      x[n++].request = SetpointPacket(reference.to, nominal, reference.mode);
    } else if (reference.kind == ReferenceKind::kHold && !command_acked) {
      command = n;
      x[n++].request =
          Encode(Request{GripperCommand{static_cast<uint8_t>(reference.gripper_command)}});
    }
    const int query = n;
    x[n++].request = kPositionsQuery;

    // A cycle waits for its replies within its period (and the reply timeout): a lost packet
    // costs one cycle's information, not the rate.
    const double reply_deadline =
        std::min(now + options_.reply_timeout_s,
                 std::max(scheduled + period, now + kMinReplyWaitPeriods * period));
    Transact(*transport_, std::span<Exchange>(x.data(), n), reply_deadline);
    if (command >= 0) {
      if (PacketId(x[command].request) == static_cast<uint32_t>(CommandId::kSetSetpoints)) {
        ++s.setpoints_sent;
      }
      if (!x[command].answered) {
        ++s.replies_missed;
      } else if (IsUnknownCommandReply(x[command].reply)) {
        fault({FaultKind::kRejected, -1, now_s, 0.0, 0.0,
               fmt::format("the arm does not know command {} (answered 99)",
                           PacketId(x[command].request))});
        break;
      } else if (streaming) {
        confirmed_s = target_s;
        streamed = true;
      } else {
        command_acked = true;
      }
    }
    if (!x[query].answered) {
      ++s.replies_missed;
    } else {
      ArmState state = last_state_;
      LinkOutcome outcome;
      if (!DecodePositions(x[query], &state, &outcome)) {
        fault({outcome.result == LinkResult::kRejected ? FaultKind::kRejected
                                                       : FaultKind::kMalformedReply,
               -1, now_s, 0.0, 0.0, outcome.message});
        break;
      }
      last_state_ = state;
      last_reply = now_s;
      // Measured when asked: against the firmware's own move at that wall time, against a
      // streamed trajectory at this cycle's time on its clock (a driver held up between the
      // cycle's start and its send has not sent the setpoints for the time since).
      const double t_m = state.time_s - t0;
      const double ref_t = streaming ? trajectory_s : t_m;
      const JointVector ref = reference.Position(ref_t, move_t0);
      if (log != nullptr && log->samples.size() < log->samples.capacity()) {
        log->samples.push_back({t_m, ref, state.position, state.setpoint});
      }
      Fault f;
      if (!monitor.Add(t_m, ref, state.position, state.setpoint, &f)) {
        fault(f);
        break;
      }
      const bool commanded = streaming ? confirmed_s >= nominal : command_acked;
      const double end_s =
          reference.kind == ReferenceKind::kFirmwareMove ? move_t0 + nominal : nominal;
      if (commanded && ref_t >= end_s && monitor.Settled(t_m, goal, state.position)) {
        finish(ExecutionTermination::kSucceeded);
        break;
      }
    }
    if (now_s - last_reply > mo.watchdog_s) {
      const std::string& err = transport_->last_error();
      fault({FaultKind::kWatchdog, -1, now_s, now_s - last_reply, mo.watchdog_s,
             fmt::format("no positions from {} for {:.0f} ms at t = {:.3f} s (watchdog {:.0f} "
                         "ms){}",
                         transport_->Describe(), (now_s - last_reply) * 1e3, now_s,
                         mo.watchdog_s * 1e3, err.empty() ? "" : "; last error: " + err)});
      break;
    }
    if (now_s > deadline) {
      const JointVector off = (goal - last_state_.position).cwiseAbs();
      int worst = 0;
      off.maxCoeff(&worst);
      fault({FaultKind::kGoalNotReached, worst, now_s, off[worst], mo.goal_tolerance_rad[worst],
             fmt::format("not settled at the goal by t = {:.3f} s ({:.3f} s x {:.2f} + {:.2f} "
                         "s): {} is {:.2f} deg off (tolerance {:.2f} deg)",
                         now_s, nominal, mo.duration_scale, mo.goal_time_margin_s,
                         model_.joint(worst).name, Deg(off[worst]),
                         Deg(mo.goal_tolerance_rad[worst]))});
      break;
    }
  }
  s.elapsed_s = clock.NowS() - t0;
  s.samples = monitor.samples();
  s.rms_error = monitor.rms();
  s.max_error = monitor.max();
  s.final_position = last_state_.position;
  // A refusal of the very first setpoint sent nothing: there is nothing to stop.
  const bool nothing_sent =
      s.termination == ExecutionTermination::kRefused && s.setpoints_sent == 0;
  if (s.termination != ExecutionTermination::kSucceeded && !nothing_sent) Hold(&s);
  return s;
}

}  // namespace pickplace::driver
