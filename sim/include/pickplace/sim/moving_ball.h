// The twin's moving ball: one ball rolling on the board along a seeded path (a function of
// time), where the arm can hover above it, and a twin camera pose that puts it there in every
// frame.
//
//   const BallPath path = MakeBallPath(cell, model, BallMotionOptions{...}, ready_q);
//   MovingBall ball(path, "red", cell.BallRadius("red"));
//   TwinCamera camera(twin, twin.EmptyScene(),
//                     ball.Poser(TwinCamera::Watching(&arm), [&] { return arm.time_s(); }));
//   ball.set_origin_s(arm.time_s());            // the path's t = 0 on that clock
//
// The motions (all at the given speed, their accelerations bounded by acceleration_mm_s2):
// - line: to and fro along a straight chord of the area through the start, turning at its ends
//   (slowing down to rest and speeding up again);
// - circle: round a circle inside the area (its centripetal acceleration bounded on its own);
// - walk: a random walk, the heading's rate a bounded random process, turning back inwards near
//   the area's edge;
// - stop-go: the line, stopping for a while every so often.
// The area: ball centres on the board's squares (board_margin_mm inside their edge), where the
// tool point hover_height_mm above the ball has an inverse kinematics solution within the joint
// limits that the collision checker finds clear of the cell by area_clearance_mm. The start also
// lies where the arm gets from its ready pose quickly: every joint within
// start_max_joint_travel_rad of it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/twin_camera.h"

namespace pickplace::sim {

enum class BallMotionKind { kLine, kCircle, kWalk, kStopGo };
const char* ToString(BallMotionKind kind);  // "line", "circle", "walk", "stop-go"
// Parses one of those names; false for anything else.
bool ParseBallMotionKind(std::string_view name, BallMotionKind* kind);

struct BallMotionOptions {
  BallMotionKind kind = BallMotionKind::kLine;
  double speed_mm_s = 50.0;  // the ball's speed while it rolls [mm/s], > 0
  uint64_t seed = 1;         // the path's randomness
  double duration_s = 5.0;   // the path is made this long; after it the ball rests [s]
  double radius_mm = 10.0;   // the ball's radius [mm]
  // The tool point must be able to hover this far above the ball's centre everywhere [mm].
  double hover_height_mm = 30.0;
  // The hover configuration keeps this much clearance beyond the collision checker's margins
  // [mm]: the arm's plans run a little past the ball, and must stay certifiable there.
  double area_clearance_mm = 5.0;
  // Ball centres stay this far inside the edge of the board's squares [mm].
  double board_margin_mm = 15.0;
  // The start lies where the hover configuration is within this of the ready pose, each joint
  // [rad] (40 deg: a rest-to-rest move of 40 deg takes 0.7-0.8 s at the lab arm's limits).
  double start_max_joint_travel_rad = 0.69813170079773183;
  // The ball's acceleration when it turns, slows down or speeds up [mm/s^2].
  double acceleration_mm_s2 = 200.0;
  // A circle's centripetal acceleration speed^2 / radius stays within this [mm/s^2] ...
  double circle_max_acceleration_mm_s2 = 400.0;
  // ... and its radius is drawn from this range [mm].
  double circle_min_radius_mm = 25.0;
  double circle_max_radius_mm = 60.0;
  // A line's chord through the area is at least this long [mm].
  double min_chord_mm = 80.0;
  // Walk: the heading's rate is a random process that changes over this time [s] ...
  double walk_turn_time_s = 0.8;
  // Stop-go: rolling for a time drawn from this range [s] ...
  double go_min_s = 0.6;
  double go_max_s = 1.5;
  // ... then at rest for a time drawn from this one [s].
  double stop_min_s = 0.3;
  double stop_max_s = 1.0;
  // The path is sampled this often (and linearly interpolated between samples) [s].
  double sample_period_s = 0.002;
  // Paths drawn before giving up (each is checked to stay in the area).
  int max_attempts = 500;

  bool IsValid(std::string* why) const;
};

// The ball's centre along its path: samples every sample_period_s from t = 0, linearly
// interpolated; before 0 and after the end it rests at the path's ends.
class BallPath {
 public:
  BallPath() = default;
  BallPath(std::vector<Eigen::Vector3d> samples_base, double sample_period_s,
           BallMotionOptions options);

  Eigen::Vector3d Position(double t_s) const;  // [mm, base frame]
  Eigen::Vector3d Velocity(double t_s) const;  // [mm/s]; zero outside the path
  double duration_s() const;
  const BallMotionOptions& options() const { return options_; }
  const std::vector<Eigen::Vector3d>& samples() const { return samples_; }
  // Largest speed and acceleration along the path (from the samples) [mm/s, mm/s^2].
  double MaxSpeed() const;
  double MaxAcceleration() const;

 private:
  std::vector<Eigen::Vector3d> samples_;
  double period_s_ = 0.002;
  BallMotionOptions options_;
};

// Where the moving ball may roll (see the header comment), answered exactly for each point.
class TrackingArea {
 public:
  TrackingArea(const cell::WorkCell& cell, const motion::RobotModel& model,
               const BallMotionOptions& options, const motion::JointVector& ready_q);

  // Whether a ball centred at board-frame (x, y) is inside the area.
  bool Contains(const Eigen::Vector2d& p_board) const;
  // Whether the start may be there: inside, and within the joint travel of the ready pose.
  bool CanStart(const Eigen::Vector2d& p_board) const;
  // The board-frame box the area lies in (the squares less the margin) [mm].
  const Eigen::Vector2d& min_board() const { return min_; }
  const Eigen::Vector2d& max_board() const { return max_; }
  // The ball's centre in the base frame for board-frame (x, y) [mm].
  Eigen::Vector3d BallCentre(const Eigen::Vector2d& p_board) const;

 private:
  bool Hover(const Eigen::Vector2d& p_board, motion::JointVector* q) const;

  const cell::WorkCell* cell_;
  const motion::RobotModel* model_;
  BallMotionOptions options_;
  motion::JointVector ready_q_;
  motion::CollisionChecker checker_;
  Eigen::Vector2d min_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_ = Eigen::Vector2d::Zero();
};

// A path of options.kind for options.seed that stays in the area. Throws pickplace::Error for
// invalid options, or when no path fits in max_attempts draws (the message says what was
// tried: e.g. a circle too large for the area at that speed).
BallPath MakeBallPath(const cell::WorkCell& cell, const motion::RobotModel& model,
                      const BallMotionOptions& options, const motion::JointVector& ready_q);

// The ball in a twin camera's frames: wraps the camera's poser so that each frame has this one
// ball where the path puts it at the frame's time on the given clock.
class MovingBall {
 public:
  MovingBall(BallPath path, std::string color, double radius_mm);

  // The clock time of the path's t = 0 [s].
  void set_origin_s(double t_s) { origin_s_ = t_s; }
  double origin_s() const { return origin_s_; }
  const BallPath& path() const { return path_; }
  // Where the ball is at `clock_s` on the clock (the poser's) [mm, base frame].
  Eigen::Vector3d PositionAt(double clock_s) const { return path_.Position(clock_s - origin_s_); }
  Ball BallAt(double clock_s) const;

  // A poser that poses the arm through `inner` (its scene has no balls: Watching an arm without
  // balls, or Asking one served without balls), then puts the ball at `clock()`'s time, which it
  // gives as the frame's time. This object must outlive the poser.
  TwinCamera::Poser Poser(TwinCamera::Poser inner, std::function<double()> clock) const;

 private:
  BallPath path_;
  std::string color_;
  double radius_mm_ = 10.0;
  double origin_s_ = 0.0;
};

}  // namespace pickplace::sim
