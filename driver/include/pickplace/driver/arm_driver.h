// The arm driver: safe motion of a real or simulated RBE3001 arm through any Transport, with the
// execution monitoring MoveIt's trajectory execution and libfranka's reflexes give a real arm.
//
//   UdpTransport udp("127.0.0.1", 5000);                  // or HidTransport, InProcessTransport
//   ArmDriver driver(udp, model);
//   const ExecutionSummary s = driver.Execute(motion.trajectory, checker);
//   if (!s.ok()) spdlog::warn("{}", s.BriefReport());    // refused, or faulted and holding
//   driver.CloseGripper();                                // waits for the jaws' closing time
//
// Safety before sending (a refusal sends nothing and names its reason): every trajectory stays
// within the joint limits and the velocity and acceleration limits (exact peaks), is certified
// collision-free by the caller's CollisionChecker (continuously, motion_plan.h's
// IsTrajectoryValid), and starts where the arm is. Each streamed setpoint is checked again: within
// the limits, and no farther from where the firmware's setpoint should be than the velocity
// limits allow over its duration. Nothing is ever clipped: a value over a limit is refused.
//
// Streaming: every control period the driver sends the trajectory's position setpoint_lead_periods
// ahead as a linear 1848 setpoint of that duration: the firmware, retargeted each period from
// where its interpolation is, runs on the trajectory, and keeps moving through a late cycle or a
// lost packet (the first setpoint also covers the firmware setpoint's offset from the start at the
// velocity limits). It reads the positions (1910) in the same exchange, and monitors:
// - path tolerance: each joint's measured position within a band around the trajectory's at the
//   measurement time (the trajectory's clock follows the wall's, slowed down when a cycle is late
//   rather than jumping ahead);
// - stall or collision: a joint whose firmware setpoint (as the arm reports it) moved at least
//   stall_min_travel over the last stall_window while the joint followed less than
//   stall_follow_ratio of it (a blocked or dead joint), caught before its error reaches the path
//   tolerance;
// - the goal: within the goal tolerance for settle_time after the trajectory's end, by
//   duration * duration_scale + goal_time_margin at the latest;
// - a watchdog: no positions for watchdog_s is a fault; a device that answers 99 (it does not
//   know a command) is one at once.
// Any fault, and RequestStop() from another thread, stops the arm holding its last measured
// position (a 1848 setpoint there, duration 0), and the summary names the reason, the joint, the
// time and the figures. No allocation per control cycle (the log, if given, is reserved first).
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "pickplace/driver/protocol.h"
#include "pickplace/driver/transport.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/trajectory.h"

namespace pickplace::driver {

using motion::JointVector;
using motion::kNumJoints;

// Checks before anything is sent.
struct SafetyOptions {
  // A trajectory's exact velocity and acceleration peaks may exceed the robot file's limits by
  // this fraction (rounding in trajectory generation), no more.
  double limit_tolerance = 1e-6;
  // The arm must be within this of a trajectory's start, each joint [rad].
  double start_tolerance_rad = 0.0174532925199432958;  // 1 deg

  bool IsValid(std::string* why) const;
};

// Execution monitoring.
struct MonitorOptions {
  // Band around the trajectory's position each joint's measured position must stay in [rad].
  JointVector path_tolerance_rad = JointVector::Constant(0.0523598775598298873);  // 3 deg
  // At the end, each joint within this of the goal [rad] ...
  JointVector goal_tolerance_rad = JointVector::Constant(0.00872664625997164788);  // 0.5 deg
  // ... continuously for this long [s].
  double settle_time_s = 0.05;
  // The whole execution, settling included, may take up to the trajectory's duration times this
  // plus goal_time_margin_s (MoveIt's allowed_execution_duration_scaling and goal margin).
  double duration_scale = 1.2;
  double goal_time_margin_s = 0.5;  // [s]
  // Stall and collision detection, over the last stall_window_s [s]: a joint whose firmware
  // setpoint moved at least stall_min_travel_rad [rad] beyond where the joint was, while the
  // joint followed less than stall_follow_ratio of that (signed, along the setpoint's direction)
  // and lags its setpoint by at least stall_min_error_rad [rad].
  double stall_window_s = 0.04;
  double stall_min_travel_rad = 0.00872664625997164788;  // 0.5 deg
  double stall_follow_ratio = 0.3;
  double stall_min_error_rad = 0.00523598775598298873;  // 0.3 deg
  // No position reply for this long is a fault [s].
  double watchdog_s = 0.1;

  bool IsValid(std::string* why) const;
};

struct DriverOptions {
  // Setpoints and position reads per second while streaming or monitoring [Hz]. 200 Hz is the
  // protocol notes' habit on the real arm (2 ms round trip + 3 ms wait); loopback UDP and the
  // in-process arm sustain 500 Hz and more.
  double control_rate_hz = 200.0;
  // Each streamed setpoint targets the trajectory this many control periods ahead, interpolated
  // by the firmware over as long, >= 1. Above 1 the firmware keeps moving through a late cycle.
  double setpoint_lead_periods = 2.0;
  // How long one exchange waits for its replies [s]; a control cycle waits at most until the
  // next one is due. Later replies are dropped, and the watchdog decides when too many are
  // missing: a link whose round trip exceeds the control period needs a lower rate.
  double reply_timeout_s = 0.01;
  // Time the gripper needs to open and to close fully [s]; the driver waits this long, arm still.
  double gripper_open_s = 0.4;
  double gripper_close_s = 0.6;
  // Attempts at sending the hold setpoint of a stop before giving up.
  int stop_attempts = 5;
  SafetyOptions safety;
  MonitorOptions monitor;

  bool IsValid(std::string* why) const;
};

// The arm as the firmware reports it.
struct ArmState {
  double time_s = 0.0;                                  // driver clock when it was asked for [s]
  JointVector position = JointVector::Zero();           // measured [rad]
  JointVector setpoint = JointVector::Zero();           // the firmware's current setpoint [rad]
  JointVector velocity = JointVector::Zero();           // measured [rad/s] (ReadVelocities only)
  JointVector velocity_setpoint = JointVector::Zero();  // [rad/s] (ReadVelocities only)
  JointVector effort = JointVector::Zero();  // the firmware's units (ReadVelocities only)
};

// A request that did or did not get its answer.
enum class LinkResult {
  kOk,
  kNoReply,    // nothing answered within the reply timeout (and its retries)
  kIoError,    // the transport failed (message says how)
  kRejected,   // the device answered 99: it does not know the command
  kMalformed,  // the reply did not decode (wrong motor count, non-finite values)
};
const char* ToString(LinkResult result);

struct LinkOutcome {
  LinkResult result = LinkResult::kOk;
  std::string message;
  bool ok() const { return result == LinkResult::kOk; }
};

enum class ExecutionStatus {
  kSucceeded,  // followed within the tolerances, settled at the goal
  kRefused,    // a safety check failed before anything was sent (refusal says which)
  kFaulted,    // monitoring stopped it (fault says why); the arm holds its position
  kStopped,    // RequestStop() stopped it; the arm holds its position
};
const char* ToString(ExecutionStatus status);

enum class Refusal {
  kNone,
  kInvalidInput,      // an empty or non-finite trajectory, a non-finite target or duration
  kOutsideLimits,     // a position outside the joint limits
  kOverVelocity,      // faster than a joint's velocity limit (trajectory, move, or setpoint jump)
  kOverAcceleration,  // more than a joint's acceleration limit
  kNotCertified,      // the collision checker does not certify the motion collision-free
  kStartMismatch,     // the trajectory does not start where the arm is
  kGripperRange,      // a gripper byte outside the robot file's command range
};
const char* ToString(Refusal refusal);

enum class FaultKind {
  kNone,
  kWatchdog,        // no position reply for watchdog_s
  kLinkError,       // the transport failed
  kRejected,        // the device does not know a command (answered 99)
  kMalformedReply,  // a reply that does not decode
  kPathTolerance,   // a joint left the band around the trajectory
  kStall,           // a joint does not follow its setpoint (stalled, or blocked by a collision)
  kGoalNotReached,  // not within the goal tolerance by the allowed duration
};
const char* ToString(FaultKind kind);

struct Fault {
  FaultKind kind = FaultKind::kNone;
  int joint = -1;       // 0-based joint, -1 when none is to blame
  double time_s = 0.0;  // from the execution's start [s]
  double value = 0.0;   // the figure that tripped (error [rad], silence [s], followed fraction)
  double limit = 0.0;   // its tolerance, in the same unit
  std::string message;  // "J2 does not follow its setpoint at t = 1.532 s (stalled or ..."
};

// One monitored cycle, for plots and reports.
struct TrackingSample {
  double t_s = 0.0;                             // from the execution's start [s]
  JointVector reference = JointVector::Zero();  // the trajectory at t [rad]
  JointVector measured = JointVector::Zero();   // [rad]
  JointVector setpoint = JointVector::Zero();   // the firmware's, as it reported it [rad]
};

// Reserved before a run and filled without reallocating (samples past the reserve are dropped).
struct ExecutionLog {
  std::vector<TrackingSample> samples;
};

struct ExecutionSummary {
  ExecutionStatus status = ExecutionStatus::kSucceeded;
  std::string message;  // the refusal's or the fault's, empty on success
  Refusal refusal = Refusal::kNone;
  Fault fault;
  double nominal_duration_s = 0.0;  // the trajectory's (or the move's, the gripper's) [s]
  double elapsed_s = 0.0;           // from the first send to settled, or to the stop [s]
  // Tracking error |reference - measured| over the monitored cycles, per joint [rad].
  JointVector rms_error = JointVector::Zero();
  JointVector max_error = JointVector::Zero();
  JointVector final_position = JointVector::Zero();  // last measured [rad]
  JointVector hold_position = JointVector::Zero();   // a stop's hold setpoint [rad]
  bool held = false;                                 // a stop's hold was acknowledged
  int cycles = 0;                                    // control cycles run
  int setpoints_sent = 0;                            // 1848 packets sent (a stop's included)
  int replies_missed = 0;                            // requests that got no reply in time
  int samples = 0;                                   // position replies monitored
  double max_cycle_late_s = 0.0;  // largest delay of a cycle past its scheduled start [s]

  bool ok() const { return status == ExecutionStatus::kSucceeded; }
  // "succeeded in 2.113 s (2.000 s nominal), RMS error 0.12 0.20 0.08 deg, max 0.31 ..."
  std::string BriefReport() const;
};

// How MoveTo() moves: one 1848 setpoint, interpolated by the firmware.
struct MoveOptions {
  SetpointMode mode = SetpointMode::kSinusoidal;
  // [s]; 0: the shortest that keeps every joint within speed_scale of its velocity limit (and,
  // sinusoidal, of its acceleration limit).
  double duration_s = 0.0;
  double speed_scale = 0.5;  // (0, 1], used when duration_s is 0

  bool IsValid(std::string* why) const;
};

class ArmDriver {
 public:
  // `transport` must outlive the driver. Throws pickplace::Error on invalid options.
  ArmDriver(Transport& transport, motion::RobotModel model, DriverOptions options = {});

  const motion::RobotModel& model() const { return model_; }
  const DriverOptions& options() const { return options_; }
  Transport& transport() { return *transport_; }

  // Positions and setpoints (1910); retried within the watchdog time.
  LinkOutcome ReadState(ArmState* state);
  // The same plus velocities and efforts (1910 and 1822).
  LinkOutcome ReadVelocities(ArmState* state);

  // Runs `trajectory` (JointTrajectory, from planning) after the safety checks, `checker`
  // certifying it collision-free in the world the caller knows. `log` (may be null) receives the
  // monitored cycles.
  ExecutionSummary Execute(const motion::JointTrajectory& trajectory,
                           const motion::CollisionChecker& checker, ExecutionLog* log = nullptr);
  // One setpoint to `q` [rad], interpolated by the firmware from its current setpoint along the
  // straight joint-space line, which `checker` must certify; monitored like a trajectory.
  ExecutionSummary MoveTo(const JointVector& q, const motion::CollisionChecker& checker,
                          const MoveOptions& move = MoveOptions(), ExecutionLog* log = nullptr);
  // MoveTo() all zeros.
  ExecutionSummary Home(const motion::CollisionChecker& checker,
                        const MoveOptions& move = MoveOptions());

  // Sends a gripper byte (refused outside the robot file's range) and waits `wait_s` [s] with the
  // arm held still and monitored.
  ExecutionSummary SetGripper(int command, double wait_s);
  ExecutionSummary OpenGripper();   // the robot file's open byte, gripper_open_s
  ExecutionSummary CloseGripper();  // its closed byte, gripper_close_s

  // Stops and holds the last measured position (clamped into the limits).
  LinkOutcome Stop();
  // Thread-safe: the running Execute / MoveTo / SetGripper stops at its next cycle and holds.
  void RequestStop() { stop_requested_.store(true); }

  // The last positions read [rad], from any call.
  const ArmState& last_state() const { return last_state_; }

 private:
  friend class StreamSession;  // stream_session.h: the same checks, monitoring and hold
  enum class ReferenceKind { kTrajectory, kFirmwareMove, kHold };
  struct Reference;

  ExecutionSummary Run(const Reference& reference, ExecutionLog* log);
  ExecutionSummary Refuse(Refusal refusal, std::string message, double nominal_s) const;
  // The checks before a trajectory is sent (finite, limits, peaks, certified): a refusal, or a
  // succeeded summary with the nominal duration.
  ExecutionSummary CheckTrajectory(const motion::JointTrajectory& trajectory,
                                   const motion::CollisionChecker& checker) const;
  // Sends the hold setpoint; fills the summary's hold fields.
  void Hold(ExecutionSummary* summary);
  LinkOutcome Query(std::span<Exchange> exchanges, double give_up_s);
  bool DecodePositions(const Exchange& x, ArmState* state, LinkOutcome* outcome);

  Transport* transport_;
  motion::RobotModel model_;
  DriverOptions options_;
  ArmState last_state_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace pickplace::driver
