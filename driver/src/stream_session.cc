#include "pickplace/driver/stream_session.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "internal/control_cycle.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"

namespace pickplace::driver {
namespace {

using internal::DegTriple;
using internal::IsUnknownCommandReply;
using internal::kJumpSlackRad;
using internal::kMinDurationPeriods;
using internal::kMinReplyWaitPeriods;
using internal::SetpointPacket;
using motion::JointTrajectory;

const Packet kPositionsQuery = Encode(Request{PositionsQuery{}});

// A joint slower than this needs no braking [rad/s].
constexpr double kAtRestRadS = 1e-12;

}  // namespace

bool StreamOptions::IsValid(std::string* why) const {
  const auto positive = [&](double v, const char* name) {
    if (v > 0.0 && std::isfinite(v)) return true;
    *why = fmt::format("stream.{} must be > 0, got {}", name, v);
    return false;
  };
  if (!positive(join_position_tolerance_rad, "join_position_tolerance_rad") ||
      !positive(join_velocity_tolerance_rad_s, "join_velocity_tolerance_rad_s") ||
      !positive(end_velocity_tolerance_rad_s, "end_velocity_tolerance_rad_s")) {
    return false;
  }
  if (log_capacity < 0) {
    *why = fmt::format("stream.log_capacity must be >= 0, got {}", log_capacity);
    return false;
  }
  if (!(brake_acceleration_scale > 0.0 && brake_acceleration_scale <= 1.0)) {
    *why = fmt::format("stream.brake_acceleration_scale must be in (0, 1], got {}",
                       brake_acceleration_scale);
    return false;
  }
  return true;
}

const char* ToString(SessionState state) {
  switch (state) {
    case SessionState::kIdle:
      return "idle";
    case SessionState::kRunning:
      return "running";
    case SessionState::kFaulted:
      return "faulted";
    case SessionState::kStopped:
      return "stopped";
  }
  return "?";
}

StreamSession::StreamSession(ArmDriver& driver, const motion::CollisionChecker& checker,
                             StreamOptions options)
    : driver_(&driver), checker_(&checker), options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("stream session: " + why);
}

StreamSession::~StreamSession() = default;

double StreamSession::now_s() const { return driver_->transport().clock().NowS() - t0_; }

bool StreamSession::Start(ExecutionLog* log) {
  driver_->stop_requested_.store(false);
  summary_ = ExecutionSummary();
  count_ = 0;
  head_ = 0;
  replacements_ = refusals_ = 0;
  ArmState state;
  if (const LinkOutcome read = driver_->ReadState(&state); !read.ok()) {
    summary_.termination = ExecutionTermination::kFaulted;
    summary_.fault.kind = read.result == LinkResult::kRejected    ? FaultKind::kRejected
                          : read.result == LinkResult::kMalformed ? FaultKind::kMalformedReply
                          : read.result == LinkResult::kIoError   ? FaultKind::kLinkError
                                                                  : FaultKind::kWatchdog;
    summary_.fault.message = summary_.message = read.message;
    state_ = SessionState::kFaulted;
    return false;
  }
  if (!driver_->model().WithinLimits(state.setpoint, motion::kJointLimitTolerance)) {
    summary_.termination = ExecutionTermination::kRefused;
    summary_.refusal = Refusal::kOutsideLimits;
    summary_.message =
        fmt::format("the arm's setpoint {} is outside the joint limits", DegTriple(state.setpoint));
    state_ = SessionState::kFaulted;
    return false;
  }
  hold_q_ = state.setpoint;
  monitor_ =
      std::make_unique<internal::ExecutionMonitor>(driver_->model(), driver_->options().monitor);
  log_ = log;
  if (log_ != nullptr) {
    log_->samples.clear();
    log_->samples.reserve(static_cast<size_t>(options_.log_capacity));
  }
  t0_ = driver_->transport().clock().NowS();
  previous_ = t0_;
  cycle_ = 0;
  reference_s_ = 0.0;
  last_reply_s_ = 0.0;
  state_ = SessionState::kRunning;
  return true;
}

motion::JointVector StreamSession::PositionAt(double t) const {
  for (int i = count_ - 1; i >= 0; --i) {
    const Slot& s = slot(i);
    if (t >= s.start_s) return s.trajectory.Position(t - s.start_s);
  }
  return hold_q_;
}

ReferenceState StreamSession::ReferenceAt(double t) const {
  ReferenceState r;
  r.t_s = t;
  r.q = hold_q_;
  for (int i = count_ - 1; i >= 0; --i) {
    const Slot& s = slot(i);
    if (t >= s.start_s) {
      const motion::TrajectorySample sample = s.trajectory.Sample(t - s.start_s);
      r.q = sample.q;
      r.qd = sample.qd;
      break;
    }
  }
  return r;
}

double StreamSession::RestTimeS() const {
  if (count_ == 0) return reference_s_;
  const Slot& last = slot(count_ - 1);
  return std::max(reference_s_, last.start_s + last.trajectory.duration());
}

void StreamSession::Promote() {
  while (count_ >= 2 && slot(1).start_s <= reference_s_) {
    hold_q_ = slot(0).trajectory.End();
    head_ = (head_ + 1) % kMaxQueued;
    --count_;
  }
}

void StreamSession::Fail(const Fault& fault) {
  summary_.termination = ExecutionTermination::kFaulted;
  summary_.fault = fault;
  summary_.message = fault.message;
  state_ = SessionState::kFaulted;
  driver_->Hold(&summary_);
}

bool StreamSession::Step() {
  if (state_ != SessionState::kRunning) return false;
  ArmDriver& d = *driver_;
  Clock& clock = d.transport().clock();
  const DriverOptions& o = d.options();
  const double period = 1.0 / o.control_rate_hz;
  const double lead = o.setpoint_lead_periods * period;
  const double duration = std::max(lead, kMinDurationPeriods * period);

  double scheduled = t0_ + cycle_ * period;
  const double wall = clock.NowS();
  if (wall > scheduled + period) {
    cycle_ = static_cast<long>((wall - t0_) / period);  // late: skip the missed cycles
    scheduled = t0_ + cycle_ * period;
  }
  clock.SleepUntilS(scheduled);
  ++cycle_;
  const double now = clock.NowS();
  const double now_s = now - t0_;
  reference_s_ += std::min(now - previous_, lead);
  previous_ = now;
  summary_.max_cycle_late_s = std::max(summary_.max_cycle_late_s, now - scheduled);
  ++summary_.cycles;
  if (d.stop_requested_.load()) {
    summary_.termination = ExecutionTermination::kStopped;
    summary_.message = "stopped on request";
    state_ = SessionState::kStopped;
    d.Hold(&summary_);
    return false;
  }
  Promote();

  // The firmware should be at the reference now: the target is `lead` ahead, reached in as long.
  const double target_s = reference_s_ + lead;
  const motion::JointVector target_q = PositionAt(target_s);
  const motion::JointVector from_q = PositionAt(reference_s_);
  if (!internal::CheckSetpoint(d.model(), o.safety, from_q, target_q, duration, target_s,
                               &summary_)) {
    state_ = SessionState::kFaulted;
    d.Hold(&summary_);
    return false;
  }

  std::array<Exchange, 2> x;
  x[0].request = SetpointPacket(target_q, duration, SetpointMode::kLinear);
  x[1].request = kPositionsQuery;
  const double reply_deadline = std::min(
      now + o.reply_timeout_s, std::max(scheduled + period, now + kMinReplyWaitPeriods * period));
  Transact(d.transport(), x, reply_deadline);
  ++summary_.setpoints_sent;
  if (!x[0].answered) {
    ++summary_.replies_missed;
  } else if (IsUnknownCommandReply(x[0].reply)) {
    Fail({FaultKind::kRejected, -1, now_s, 0.0, 0.0,
          "the arm does not know command 1848 (answered 99)"});
    return false;
  }
  if (!x[1].answered) {
    ++summary_.replies_missed;
  } else {
    ArmState state = d.last_state_;
    LinkOutcome outcome;
    if (!d.DecodePositions(x[1], &state, &outcome)) {
      Fail({outcome.result == LinkResult::kRejected ? FaultKind::kRejected
                                                    : FaultKind::kMalformedReply,
            -1, now_s, 0.0, 0.0, outcome.message});
      return false;
    }
    d.last_state_ = state;
    last_reply_s_ = now_s;
    // Measured when asked, against the reference at this cycle's time on its clock.
    const double t_m = state.time_s - t0_;
    const motion::JointVector ref = from_q;
    if (log_ != nullptr && log_->samples.size() < log_->samples.capacity()) {
      log_->samples.push_back({t_m, ref, state.position, state.setpoint});
    }
    Fault f;
    if (!monitor_->Add(t_m, ref, state.position, state.setpoint, &f)) {
      Fail(f);
      return false;
    }
  }
  const MonitorOptions& mo = o.monitor;
  if (now_s - last_reply_s_ > mo.watchdog_s) {
    const std::string& err = d.transport().last_error();
    Fail({FaultKind::kWatchdog, -1, now_s, now_s - last_reply_s_, mo.watchdog_s,
          fmt::format("no positions from {} for {:.0f} ms at t = {:.3f} s (watchdog {:.0f} ms){}",
                      d.transport().Describe(), (now_s - last_reply_s_) * 1e3, now_s,
                      mo.watchdog_s * 1e3, err.empty() ? "" : "; last error: " + err)});
    return false;
  }
  return true;
}

bool StreamSession::RunUntil(double t_s) {
  if (state_ != SessionState::kRunning) return false;
  const double period = 1.0 / driver_->options().control_rate_hz;
  while (state_ == SessionState::kRunning && cycle_ * period <= t_s) {
    if (!Step()) return false;
  }
  driver_->transport().clock().SleepUntilS(t0_ + t_s);
  return state_ == SessionState::kRunning;
}

void StreamSession::Refuse(Refusal refusal, std::string message, ReplaceOutcome* outcome) {
  outcome->accepted = false;
  outcome->refusal = refusal;
  outcome->message = std::move(message);
  ++refusals_;
}

ReplaceOutcome StreamSession::Replace(const JointTrajectory& trajectory, double start_s) {
  ReplaceOutcome out;
  if (state_ != SessionState::kRunning) {
    Refuse(Refusal::kInvalidInput, fmt::format("the session is not running ({})", ToString(state_)),
           &out);
    return out;
  }
  if (trajectory.empty() || !std::isfinite(start_s)) {
    Refuse(Refusal::kInvalidInput, "an empty trajectory or a non-finite start time", &out);
    return out;
  }
  if (start_s < reference_s_) {
    Refuse(Refusal::kStartMismatch,
           fmt::format("the replacement starts at t = {:.4f} s, before the reference clock "
                       "(t = {:.4f} s): too late",
                       start_s, reference_s_),
           &out);
    return out;
  }
  const motion::TrajectorySample first = trajectory.Sample(0.0);
  const motion::TrajectorySample last = trajectory.Sample(trajectory.duration());
  if (!first.q.allFinite() || !first.qd.allFinite() || !last.qd.allFinite()) {
    Refuse(Refusal::kInvalidInput, "the trajectory has non-finite values", &out);
    return out;
  }
  const double end_speed = last.qd.cwiseAbs().maxCoeff();
  if (end_speed > options_.end_velocity_tolerance_rad_s) {
    Refuse(Refusal::kInvalidInput,
           fmt::format("the trajectory ends moving at {:.3f} deg/s; a streamed trajectory ends at "
                       "rest",
                       RadToDeg(end_speed)),
           &out);
    return out;
  }
  const ReferenceState at = ReferenceAt(start_s);
  const double dq = (first.q - at.q).cwiseAbs().maxCoeff();
  const double dqd = (first.qd - at.qd).cwiseAbs().maxCoeff();
  if (dq > options_.join_position_tolerance_rad || dqd > options_.join_velocity_tolerance_rad_s) {
    Refuse(Refusal::kStartMismatch,
           fmt::format("the replacement starts at {} moving ({:.3f}, {:.3f}, {:.3f}) deg/s; the "
                       "reference at t = {:.4f} s is at {} moving ({:.3f}, {:.3f}, {:.3f}) deg/s",
                       DegTriple(first.q), RadToDeg(first.qd[0]), RadToDeg(first.qd[1]),
                       RadToDeg(first.qd[2]), start_s, DegTriple(at.q), RadToDeg(at.qd[0]),
                       RadToDeg(at.qd[1]), RadToDeg(at.qd[2])),
           &out);
    return out;
  }
  // The expensive check last: the limits, the exact peaks and the certification.
  const ExecutionSummary checked = driver_->CheckTrajectory(trajectory, *checker_);
  if (!checked.ok()) {
    Refuse(checked.refusal, checked.message, &out);
    return out;
  }
  // What starts at or after start_s is dropped; the rest stays queued before it.
  int keep = count_;
  while (keep > 0 && slot(keep - 1).start_s >= start_s) --keep;
  if (keep == kMaxQueued) {
    Refuse(Refusal::kInvalidInput, fmt::format("{} trajectories are queued already", kMaxQueued),
           &out);
    return out;
  }
  Slot& s = queue_[(head_ + keep) % kMaxQueued];
  s.trajectory = trajectory;
  s.start_s = start_s;
  count_ = keep + 1;
  ++replacements_;
  out.accepted = true;
  return out;
}

ReplaceOutcome StreamSession::BrakeToRest(double start_s) {
  const ReferenceState at = ReferenceAt(start_s);
  double duration = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double a = options_.brake_acceleration_scale * driver_->model().joint(j).max_acceleration;
    duration = std::max(duration, std::abs(at.qd[j]) / a);
  }
  if (duration <= kAtRestRadS) {
    // At rest already: a hold there.
    duration = 1.0 / driver_->options().control_rate_hz;
  }
  // Each joint at constant deceleration over the common duration: q0 + v0 t - v0 t^2 / (2 T).
  motion::TrajectorySegment segment;
  segment.duration = duration;
  for (int j = 0; j < kNumJoints; ++j) {
    segment.c[j][0] = at.q[j];
    segment.c[j][1] = at.qd[j];
    segment.c[j][2] = -at.qd[j] / (2.0 * duration);
  }
  return Replace(JointTrajectory({segment}), start_s);
}

ExecutionSummary StreamSession::summary() const {
  ExecutionSummary s = summary_;
  if (monitor_) {
    s.samples = monitor_->samples();
    s.rms_error = monitor_->rms();
    s.max_error = monitor_->max();
  }
  s.elapsed_s = state_ == SessionState::kIdle ? 0.0 : previous_ - t0_;
  s.final_position = driver_->last_state().position;
  s.nominal_duration_s = reference_s_;
  return s;
}

ExecutionSummary StreamSession::Stop() {
  if (state_ == SessionState::kRunning) {
    state_ = SessionState::kStopped;
    driver_->Hold(&summary_);
  }
  return summary();
}

}  // namespace pickplace::driver
