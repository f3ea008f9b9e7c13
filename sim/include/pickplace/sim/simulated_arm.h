// The simulated arm: it answers the real arm's packets (driver/protocol.h) and moves as a servo
// arm does, in the twin's work cell with its balls.
//
//   SimulatedArm arm(model, cell, balls);                  // at rest at options.initial_q
//   Packet reply;
//   arm.Handle(Encode(Request{SetpointCommand{1000, SetpointMode::kSinusoidal, {30, 20, -10}}}),
//              &reply);
//   arm.AdvanceTo(1.5);                                    // simulated time [s]
//   arm.record().setpoints;                                // every setpoint it was sent
//
// What it models, at the firmware's control rate (tick_s):
// - The firmware's interpolation of each 1848 setpoint from its current setpoint to the target
//   over duration_ms, linear or sinusoidal (1 - cos) / 2; the reported setpoint is the
//   interpolated one.
// - Per joint a position servo: acceleration = w^2 (r - q) + 2 zeta w (ff r' - q'), the setpoint r
//   with its velocity r' fed forward by a fraction ff, saturated at the servo's acceleration and
//   velocity limits (the robot file's nominal limits times a factor). The steady lag at speed v
//   is 2 zeta (1 - ff) v / w (0.29 deg at 90 deg/s with the defaults); encoder noise on the
//   reported positions and velocities.
// - The gripper: its byte sets the jaws' opening (closed .. open command of the robot file), which
//   moves at a constant rate (a full stroke in gripper_stroke_s). A ball whose centre is within
//   grasp_capture_mm of the tool point when the closing jaws reach its diameter is held where it
//   is: it moves rigidly with the tool frame until the jaws open past its diameter, then drops
//   (ball_drop.h).
// - Contacts, from the arm's collision volumes (motion/arm_collision_model.h) with no margins:
//   the table, the plate, the bins, the cell's obstacles and injected ones block the arm (a step
//   that would make a body penetrate one is not taken; the joints whose own step is free still
//   move), balls on the board do not (the arm passes through them; the contact is recorded).
//   The held ball blocks too (against the cell; other balls are not in its way). Touching means
//   overlapping by more than a micrometre: a ball resting on the board does not touch it. Checks
//   are skipped while no body can have moved as far as the clearance last measured, so they cost
//   nothing far from things.
// - Faults to inject: a joint that stalls (stops moving for good) a given time after the first
//   setpoint, and spherical obstacles the planner does not know.
// It refuses nothing a real arm would take (setpoints outside the limits are driven to, and
// recorded as such); it records every setpoint, gripper command, contact and ball event.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/driver/protocol.h"
#include "pickplace/motion/arm_collision_model.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/motion/shape_distance.h"
#include "pickplace/sim/ball_drop.h"
#include "pickplace/sim/scene.h"

namespace pickplace::sim {

using motion::JointVector;

// The largest ball the arm is made to hold (the sweep bounds of its contact checks cover it) [mm].
inline constexpr double kLargestBallRadiusMm = 16.0;

struct SimulatedArmOptions {
  double tick_s = 0.001;               // the firmware's control period [s]
  double natural_frequency_hz = 10.0;  // servo bandwidth [Hz]
  double damping_ratio = 1.0;          // servo damping (1: critically damped)
  double velocity_feedforward = 0.9;   // fraction of the setpoint's velocity fed forward, [0, 1]
  // The servo's own velocity and acceleration limits: the robot file's nominal ones times these.
  double velocity_limit_scale = 1.5;
  double acceleration_limit_scale = 1.5;
  double encoder_noise_deg = 0.02;    // standard deviation of reported positions [deg]
  double velocity_noise_deg_s = 0.5;  // standard deviation of reported velocities [deg/s]
  double gripper_stroke_s = 0.5;      // jaws' travel from fully open to closed [s]
  double jaw_open_width_mm = 40.0;    // distance between the jaws when fully open [mm]
  double grasp_capture_mm = 6.0;      // a ball this close to the tool point is caught [mm]
  JointVector initial_q = JointVector::Zero();  // where the arm rests at time 0 [rad]
  int initial_gripper_command = 180;            // the gripper byte at time 0 (open on the lab arms)
  // Fault injection: joint `stall_joint` (0-based; -1 none) stops moving for good stall_after_s
  // [s] after the first 1848 setpoint.
  int stall_joint = -1;
  double stall_after_s = 0.0;
  // Bodies the arm collides with that the work cell does not list [mm, base frame].
  std::vector<motion::Sphere> obstacles;
  uint64_t seed = 1;  // encoder noise

  bool IsValid(std::string* why) const;
};

// One 1848 setpoint as received.
struct SetpointEvent {
  double t_s = 0.0;                     // arrival [s]
  JointVector q = JointVector::Zero();  // target [rad]
  double duration_s = 0.0;              // [s]
  driver::SetpointMode mode = driver::SetpointMode::kLinear;
  unsigned limit_violations = 0;  // bit j: the target is outside joint j's limits
};

struct GripperEvent {
  double t_s = 0.0;
  int command = 0;  // the byte
};

// A body touching something, from the first step it did to the first it did not (a blocking
// contact that pauses for up to 20 ms, as joints slide along what blocks them, goes on).
struct ContactEvent {
  double start_s = 0.0;
  double end_s = -1.0;  // -1 while it lasts
  motion::ArmBody body = motion::ArmBody::kGripper;
  std::string object;     // "table", "bin red wall +x", "injected obstacle 0", "ball 3 (red)"
  bool blocking = false;  // the arm was stopped by it (balls do not block)
  double min_distance_mm = 0.0;  // deepest it got (<= 0), or would have got where blocked [mm]
  JointVector q = JointVector::Zero();  // where it started [rad]
};

enum class BallEventKind { kGrasped, kReleased, kMovedByHand };
const char* ToString(BallEventKind kind);

struct BallEvent {
  double t_s = 0.0;
  int ball = -1;  // index into balls()
  BallEventKind kind = BallEventKind::kGrasped;
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();  // grasped: where; released: where it rests
  std::string where;                                 // released: BallRest::Describe()
};

struct ArmRecord {
  std::vector<SetpointEvent> setpoints;
  std::vector<GripperEvent> gripper;
  std::vector<ContactEvent> contacts;
  std::vector<BallEvent> balls;
  int packets = 0;    // requests handled
  int unknown = 0;    // with an id the arm does not know (answered 99)
  int malformed = 0;  // of a known id with a payload that does not decode (ignored, echoed)
  double stall_start_s = -1.0;  // when the injected stall began, -1: not (yet)

  // Setpoints with a target outside the joint limits.
  int LimitViolations() const;
  // Contacts with anything but balls (i.e. collisions).
  int Collisions() const;
};

class SimulatedArm {
 public:
  // Throws pickplace::Error on invalid options.
  SimulatedArm(motion::RobotModel model, cell::WorkCell cell, std::vector<Ball> balls = {},
               SimulatedArmOptions options = {});

  // The device side of one packet at the current time: fills *reply and returns true, or false
  // (no reply) for a packet that is not kPacketSize long.
  bool Handle(std::span<const uint8_t> request, driver::Packet* reply);
  // Runs the firmware and the physics up to time t_s [s], rounded up to a whole tick.
  void AdvanceTo(double t_s);
  double time_s() const { return time_s_; }

  // Truth.
  const JointVector& position() const { return q_; }
  const JointVector& velocity() const { return qd_; }
  JointVector setpoint() const;
  double gripper_opening() const { return opening_; }  // 0 closed .. 1 open
  const std::vector<Ball>& balls() const { return balls_; }
  int held_ball() const { return held_; }  // index into balls(), or -1
  bool stalled() const { return stalled_; }
  const ArmRecord& record() const { return record_; }
  const motion::RobotModel& model() const { return model_; }
  const cell::WorkCell& cell() const { return cell_; }
  const SimulatedArmOptions& options() const { return options_; }

  // Poses the arm and puts the balls where they are now, for rendering the scene.
  void PoseScene(Scene* scene) const;

  // The world changed by a hand (a person's move, a knock): ball `ball`, not held, comes to rest
  // where it lands from p_base (ball_drop.h); recorded as a ball event. Throws pickplace::Error
  // for a ball index out of range or the held ball.
  void MoveBall(int ball, const Eigen::Vector3d& p_base);
  // A new ball put into the cell, at rest where it lands from ball.p_base; returns its index.
  // Throws pickplace::Error for a radius outside (0, kLargestBallRadiusMm].
  int AddBall(Ball ball);

 private:
  struct Interpolation {
    JointVector from = JointVector::Zero();
    JointVector to = JointVector::Zero();
    double t0 = 0.0;
    double duration = 0.0;
    driver::SetpointMode mode = driver::SetpointMode::kLinear;
  };
  void Tick();
  // The interpolated setpoint and its velocity at time t.
  void SetpointAt(double t, JointVector* r, JointVector* rd) const;
  // The closest pair of the arm (and the held ball) and anything that blocks it, at q.
  motion::ClearanceReport WorldContact(const JointVector& q) const;
  // Whether a body would overlap something that blocks it at q.
  bool Blocked(const JointVector& q) const;
  // Opens and closes the (non-blocking) ball contacts at q.
  void UpdateContacts(const JointVector& q);
  // The held ball's centre at q.
  Eigen::Vector3d HeldCenter(const JointVector& q) const;
  void UpdateGripper();
  double ReportedNoise(double sigma);
  Eigen::Vector3d ToolPoint(const JointVector& q) const;

  motion::RobotModel model_;
  cell::WorkCell cell_;
  std::vector<Ball> balls_;
  SimulatedArmOptions options_;
  motion::ArmCollisionModel arm_;
  motion::CollisionChecker contact_;  // the cell and injected obstacles, margins zero
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  double time_s_ = 0.0;
  JointVector q_ = JointVector::Zero();
  JointVector qd_ = JointVector::Zero();
  JointVector effort_ = JointVector::Zero();
  JointVector velocity_limit_ = JointVector::Zero();      // [rad/s]
  JointVector acceleration_limit_ = JointVector::Zero();  // [rad/s^2]
  Interpolation interpolation_;
  double first_setpoint_s_ = -1.0;
  bool stalled_ = false;
  double opening_ = 1.0;  // 0 closed .. 1 open
  double opening_target_ = 1.0;
  int held_ = -1;
  Eigen::Vector3d held_offset_ = Eigen::Vector3d::Zero();  // the held ball's centre in T4 [mm]

  // Contact checks: the configuration of the last exact check, the clearance found there, and
  // per joint a bound on how fast any point of any body moves [mm/rad].
  JointVector checked_q_ = JointVector::Zero();
  double safe_mm_ = -1.0;
  JointVector sweep_rate_ = JointVector::Zero();
  // Ongoing contacts as indices into record_.contacts, -1 none: per body the blocking one (the
  // pair that decided a blocked step), per ball and body the ball contacts.
  std::vector<int> active_world_;
  std::vector<int> active_ball_;
  ArmRecord record_;
};

// A robot description with the collision margins set to zero: the bodies as they are, for
// physical contact rather than planning clearance.
motion::RobotModel ContactModel(const motion::RobotModel& model);

}  // namespace pickplace::sim
