// A streaming session: the arm follows a trajectory that may be replaced while it runs (a moving
// target's retargets), with the safety checks and the monitoring of ArmDriver::Execute.
//
//   StreamSession stream(driver, checker);
//   stream.Start();                                       // holds the arm at its setpoint
//   while (tracking) {
//     stream.RunUntil(t_next_s);                          // control cycles, monitored
//     const ReferenceState from = stream.ReferenceAt(stream.reference_time_s() + 0.01);
//     const ReplaceOutcome r = stream.Replace(PlanFrom(from), from.t_s);   // or refused
//   }
//   stream.BrakeToRest(stream.reference_time_s());        // decelerate within the limits
//   stream.RunUntil(stream.now_s() + 0.5);
//   stream.Stop();                                        // hold where the arm is
//
// The reference is a queue of trajectories on the session's reference clock, each taking over at
// its start time; before the first and after the last's end the reference holds still. A
// replacement is checked before it is queued, and refused (the reference unchanged) otherwise:
// - ArmDriver's checks: finite, within the joint limits, velocity and acceleration peaks within
//   the limits (exact), certified collision-free by the session's checker (continuously);
// - it starts where the reference is at its start time, position and velocity (so the reference
//   stays continuous in velocity, and its acceleration within the limits on either side);
// - it starts no earlier than the reference clock now (a late plan is refused, not jumped to);
// - it ends at rest: a session that gets no further replacement stops within the limits.
// Each control cycle streams the reference setpoint_lead_periods ahead as a linear 1848 setpoint
// (checked against the limits and the jump the velocity limits allow, as Execute does), reads the
// positions and monitors path tolerance, stall and watchdog; a fault or RequestStop() holds the
// last measured position and ends the session. The reference clock follows the transport's
// clock, slowed down when a cycle is late rather than jumping ahead (as Execute's). Step() and
// RunUntil() allocate nothing (the log is reserved at Start; replacements reuse the queue's
// storage when it is large enough). Single-threaded, except ArmDriver::RequestStop().
#pragma once

#include <array>
#include <memory>
#include <string>

#include "pickplace/driver/arm_driver.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::driver {

namespace internal {
class ExecutionMonitor;
}  // namespace internal

struct StreamOptions {
  // A replacement starts where the reference is at its start time: each joint within this [rad]
  // ...
  double join_position_tolerance_rad = 1e-6;
  // ... and with the reference's velocity within this [rad/s] (a step in velocity would be an
  // unbounded acceleration).
  double join_velocity_tolerance_rad_s = 1e-4;
  // Every trajectory ends at rest: each joint slower than this at its end [rad/s].
  double end_velocity_tolerance_rad_s = 1e-6;
  // Monitored cycles a log given to Start() keeps (reserved there; later ones are dropped).
  int log_capacity = 12000;
  // BrakeToRest() uses this fraction of each joint's acceleration limit, (0, 1].
  double brake_acceleration_scale = 0.9;

  bool IsValid(std::string* why) const;
};

// Where the reference is at time t_s of the session's reference clock.
struct ReferenceState {
  double t_s = 0.0;                                      // [s]
  motion::JointVector q = motion::JointVector::Zero();   // [rad]
  motion::JointVector qd = motion::JointVector::Zero();  // [rad/s]
};

struct ReplaceOutcome {
  bool accepted = false;
  Refusal refusal = Refusal::kNone;  // why not
  std::string message;               // empty when accepted
  bool ok() const { return accepted; }
};

enum class SessionState {
  kIdle,     // not started
  kRunning,  // streaming
  kFaulted,  // monitoring stopped it, or a streamed setpoint was refused; the arm holds
  kStopped,  // Stop() or RequestStop(); the arm holds
};
const char* ToString(SessionState state);

class StreamSession {
 public:
  // `driver` and `checker` must outlive the session. Throws pickplace::Error on invalid options.
  StreamSession(ArmDriver& driver, const motion::CollisionChecker& checker,
                StreamOptions options = {});
  ~StreamSession();
  StreamSession(const StreamSession&) = delete;
  StreamSession& operator=(const StreamSession&) = delete;

  // Reads the arm and starts holding its setpoint (the first control cycle runs at once). Returns
  // false with summary() saying why when the arm does not answer or its setpoint is outside the
  // joint limits. `log` (may be null) receives the monitored cycles.
  bool Start(ExecutionLog* log = nullptr);

  // One control cycle: waits until it is due, streams, reads, monitors. False once the session is
  // not running (it faulted, or was stopped).
  bool Step();
  // Control cycles until session time t_s [s], then waits until t_s; false once not running.
  bool RunUntil(double t_s);

  // Replaces the reference from reference time `start_s` on by `trajectory` (its time 0 at
  // start_s), after the checks above; trajectories queued to start at or after start_s are
  // dropped. On a refusal the reference is unchanged.
  ReplaceOutcome Replace(const motion::JointTrajectory& trajectory, double start_s);
  // Replaces the reference from `start_s` on by a stop: every joint decelerating at once, at
  // brake_acceleration_scale of its limit, to rest (certified like any replacement).
  ReplaceOutcome BrakeToRest(double start_s);
  // The reference at reference time t_s (>= reference_time_s() for what is still to come).
  ReferenceState ReferenceAt(double t_s) const;
  // Reference time at which the queued reference comes to rest for good (its last trajectory's
  // end), or the reference clock now when it holds already [s].
  double RestTimeS() const;

  // Stops streaming and holds the last measured position; returns the session's summary.
  ExecutionSummary Stop();

  SessionState state() const { return state_; }
  bool running() const { return state_ == SessionState::kRunning; }
  // Seconds since Start() on the transport's clock.
  double now_s() const;
  // The reference clock [s]: now_s() less the time late cycles held it back.
  double reference_time_s() const { return reference_s_; }
  // The last positions read.
  const ArmState& arm_state() const { return driver_->last_state(); }
  // Cycles, setpoints, replies missed, tracking statistics, the fault and the hold so far;
  // status kSucceeded while running without fault; nominal_duration_s is the reference time
  // streamed, elapsed_s the session time of the last cycle.
  ExecutionSummary summary() const;
  int replacements() const { return replacements_; }  // accepted
  int refusals() const { return refusals_; }          // refused
  const StreamOptions& options() const { return options_; }

 private:
  // At most this many trajectories queued (the running one included).
  static constexpr int kMaxQueued = 4;
  struct Slot {
    motion::JointTrajectory trajectory;
    double start_s = 0.0;  // reference time of its t = 0 [s]
  };

  const Slot& slot(int i) const { return queue_[(head_ + i) % kMaxQueued]; }
  // The reference's position at reference time t.
  motion::JointVector PositionAt(double t) const;
  // Drops the trajectories a later one has taken over from.
  void Promote();
  void Fail(const Fault& fault);
  void Refuse(Refusal refusal, std::string message, ReplaceOutcome* outcome);

  ArmDriver* driver_;
  const motion::CollisionChecker* checker_;
  StreamOptions options_;
  SessionState state_ = SessionState::kIdle;
  ExecutionSummary summary_;
  ExecutionLog* log_ = nullptr;

  std::array<Slot, kMaxQueued> queue_;
  int head_ = 0;
  int count_ = 0;
  motion::JointVector hold_q_ = motion::JointVector::Zero();  // the reference before the queue

  // Clock: origin, the cycle count, the previous cycle's time, the reference clock.
  double t0_ = 0.0;
  long cycle_ = 0;
  double previous_ = 0.0;
  double reference_s_ = 0.0;
  double last_reply_s_ = 0.0;  // session time of the last position reply [s]
  int replacements_ = 0;
  int refusals_ = 0;
  // The cycles' checks (stall history, statistics), made at Start().
  std::unique_ptr<internal::ExecutionMonitor> monitor_;
};

}  // namespace pickplace::driver
