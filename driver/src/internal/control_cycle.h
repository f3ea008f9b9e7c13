// What ArmDriver's executions and the streaming session share in a control cycle: the setpoint
// packets, the cycle's constants, and the monitor (the measured positions against the reference:
// statistics, path tolerance; stall detection against the firmware's setpoint; settling at a
// goal; fixed-size storage only).
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "pickplace/core/units.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/driver/protocol.h"

namespace pickplace::driver::internal {

// Stall detection keeps this many monitored cycles (enough for the window at the control rate:
// DriverOptions::IsValid checks).
inline constexpr int kStallHistory = 256;
// A streamed setpoint's duration is at least this fraction of the control period, so that cycles
// that bunch up after a late one do not ask the firmware for near-instant moves.
inline constexpr double kMinDurationPeriods = 0.5;
// A late cycle still waits this fraction of a period for its replies.
inline constexpr double kMinReplyWaitPeriods = 0.5;
// Absolute slack of the setpoint jump check [rad]: float32 rounding of the degrees on the wire.
inline constexpr double kJumpSlackRad = 1e-6;

inline std::string DegTriple(const JointVector& q) {
  return fmt::format("({:.2f}, {:.2f}, {:.2f}) deg", RadToDeg(q[0]), RadToDeg(q[1]),
                     RadToDeg(q[2]));
}

// The last check before a setpoint leaves: `target_q` within the joint limits, and no joint
// jumping from `from_q` faster than its velocity limit allows over `duration_s`. False with the
// refusal, naming the joint and the trajectory time `target_s`, in *s.
inline bool CheckSetpoint(const motion::RobotModel& model, const SafetyOptions& safety,
                          const JointVector& from_q, const JointVector& target_q, double duration_s,
                          double target_s, ExecutionSummary* s) {
  for (int j = 0; j < kNumJoints; ++j) {
    const motion::JointSpec& spec = model.joint(j);
    const double jump = std::abs(target_q[j] - from_q[j]);
    const double allowed =
        spec.max_velocity * duration_s * (1.0 + safety.limit_tolerance) + kJumpSlackRad;
    const bool inside = target_q[j] >= spec.min - motion::kJointLimitTolerance &&
                        target_q[j] <= spec.max + motion::kJointLimitTolerance;
    if (inside && jump <= allowed) continue;
    s->termination = ExecutionTermination::kRefused;
    s->refusal = inside ? Refusal::kOverVelocity : Refusal::kOutsideLimits;
    s->message =
        inside ? fmt::format(
                     "setpoint at t = {:.3f} s: {} would jump {:.3f} deg in {:.1f} ms "
                     "(limit {:.1f} deg/s)",
                     target_s, spec.name, RadToDeg(jump), duration_s * 1e3,
                     RadToDeg(spec.max_velocity))
               : fmt::format("setpoint at t = {:.3f} s: {} at {:.2f} deg is outside its limits",
                             target_s, spec.name, RadToDeg(target_q[j]));
    return false;
  }
  return true;
}

inline MotorFloats ToDeg(const JointVector& q) {
  MotorFloats v{};
  for (int j = 0; j < kNumJoints; ++j) v[j] = static_cast<float>(RadToDeg(q[j]));
  return v;
}

inline Packet SetpointPacket(const JointVector& q, double duration_s, SetpointMode mode) {
  return Encode(Request{SetpointCommand{static_cast<float>(duration_s * 1e3), mode, ToDeg(q)}});
}

inline bool IsUnknownCommandReply(const Packet& p) {
  return PacketId(p) == static_cast<uint32_t>(CommandId::kUnknownCommand);
}

class ExecutionMonitor {
 public:
  ExecutionMonitor(const motion::RobotModel& model, const MonitorOptions& options)
      : model_(model), o_(options) {}

  // One measurement at run time t [s]: the trajectory's position then, the measured one and the
  // firmware's setpoint; false with *fault filled when a check trips.
  bool Add(double t, const JointVector& reference, const JointVector& measured,
           const JointVector& setpoint, Fault* fault) {
    const JointVector error = reference - measured;
    sum_sq_ += error.cwiseAbs2();
    max_ = max_.cwiseMax(error.cwiseAbs());
    ++n_;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::abs(error[j]) > o_.path_tolerance_rad[j]) {
        *fault = {FaultKind::kPathTolerance,
                  j,
                  t,
                  std::abs(error[j]),
                  o_.path_tolerance_rad[j],
                  fmt::format("{} left the path tolerance at t = {:.3f} s: {:.2f} deg off the "
                              "trajectory (tolerance {:.2f} deg)",
                              model_.joint(j).name, t, RadToDeg(std::abs(error[j])),
                              RadToDeg(o_.path_tolerance_rad[j]))};
        return false;
      }
    }
    // The newest older entry at least a window back.
    const Entry* old = nullptr;
    for (int i = 0; i < count_; ++i) {
      const Entry& e = history_[(head_ + kStallHistory - 1 - i) % kStallHistory];
      if (e.t <= t - o_.stall_window_s) {
        old = &e;
        break;
      }
    }
    if (old != nullptr) {
      for (int j = 0; j < kNumJoints; ++j) {
        // Against the setpoint the firmware was following: a driver that fell behind (the
        // firmware holding its last setpoint) is not a stall.
        // Its travel counts from where the joint was, when the joint was ahead of it (coasting
        // on after the stream paused, it has nothing to follow until the setpoint passes it).
        const double dir = setpoint[j] >= old->setpoint[j] ? 1.0 : -1.0;
        const double from = dir * std::max(dir * old->setpoint[j], dir * old->measured[j]);
        const double moved = setpoint[j] - from;
        if (dir * moved < o_.stall_min_travel_rad) continue;
        const double followed = (measured[j] - old->measured[j]) / moved;
        const double behind = std::abs(setpoint[j] - measured[j]);
        if (followed < o_.stall_follow_ratio && behind >= o_.stall_min_error_rad) {
          *fault = {FaultKind::kStall,
                    j,
                    t,
                    followed,
                    o_.stall_follow_ratio,
                    fmt::format("{} does not follow its setpoint at t = {:.3f} s (stalled or "
                                "blocked): it moved {:.2f} of the setpoint's {:.2f} deg in "
                                "{:.0f} ms, {:.2f} deg behind",
                                model_.joint(j).name, t, followed, RadToDeg(std::abs(moved)),
                                (t - old->t) * 1e3, RadToDeg(behind))};
          return false;
        }
      }
    }
    history_[head_] = {t, setpoint, measured};
    head_ = (head_ + 1) % kStallHistory;
    count_ = std::min(count_ + 1, kStallHistory);
    return true;
  }

  // Whether the arm has been within the goal tolerance of `goal` for the settle time at t.
  bool Settled(double t, const JointVector& goal, const JointVector& measured) {
    const bool within =
        ((goal - measured).cwiseAbs().array() <= o_.goal_tolerance_rad.array()).all();
    if (!within) {
      settled_since_ = -1.0;
      return false;
    }
    if (settled_since_ < 0.0) settled_since_ = t;
    return t - settled_since_ >= o_.settle_time_s;
  }

  int samples() const { return n_; }
  JointVector rms() const {
    return n_ > 0 ? JointVector((sum_sq_ / n_).cwiseSqrt()) : JointVector::Zero();
  }
  const JointVector& max() const { return max_; }

 private:
  struct Entry {
    double t = 0.0;
    JointVector setpoint = JointVector::Zero();
    JointVector measured = JointVector::Zero();
  };
  const motion::RobotModel& model_;
  const MonitorOptions& o_;
  std::array<Entry, kStallHistory> history_{};
  int head_ = 0;
  int count_ = 0;
  JointVector sum_sq_ = JointVector::Zero();
  JointVector max_ = JointVector::Zero();
  int n_ = 0;
  double settled_since_ = -1.0;
};

}  // namespace pickplace::driver::internal
