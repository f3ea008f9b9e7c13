// Following a moving ball with the arm: each camera frame is detected, the ball located on the
// board, filtered (BallFilter: gating, so a missed or false detection does not jerk the arm), and
// the arm retargeted from where its reference is at the time the new trajectory takes over (its
// position and velocity, not rest) to hover above where the ball will be when it gets there
// (PlanIntercept), within the velocity and acceleration limits. Every new trajectory goes through
// the driver's streaming session, which certifies it collision-free and within the limits before
// it is queued, and refuses it otherwise (the previous one then goes on).
//
//   Tracker tracker(cell, model, colors, TrackOptions{});
//   const TrackSummary s = tracker.Run(camera, driver, hooks);   // camera: vision::FrameSource
//   fmt::print("{}\n", s.BriefReport());
//
// Frames. Triggered (the simulated clock): the tracker exposes a frame every 1 / rate_hz from the
// session's start; its image is available latency_s later, when it is processed; on the
// simulated clock the processing takes no arm time, and the new trajectory takes over
// retarget_lead_s after the image arrived (the budget the compute, timed on the wall clock, is
// measured against). Free-running (real time): a thread grabs frames as the camera gives them;
// a frame counts as exposed when it was asked for or latency_s before it arrived, whichever is
// earlier; the main thread runs the control cycles and processes the newest frame; a trajectory
// takes over retarget_lead_s after its frame's processing began (a plan that takes longer is
// refused as late).
//
// The seed's approach (TrackStrategy::kSeedCubic), the peer of the benchmark: at each detection,
// once the arm is at rest, a rest-to-rest cubic to above the detected ball (no filter, no
// prediction), the fastest within the same limits; detections while it moves wait for its end
// (a cubic from rest cannot take over from a moving arm within the limits).
//
// Figures: the error of a frame is the horizontal distance between the tool point (from the
// joint angles the arm reported at the frame's exposure) and the ball (the twin's truth when the
// hooks give it, else the filtered estimate). The ball is reached at the first frame, from the
// first detection's exposure on, whose error is within reach_threshold_mm; RMS and max are over
// the frames from then on.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/driver/stream_session.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/tasks/ball_filter.h"
#include "pickplace/tasks/intercept.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/color_classes.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::tasks {

enum class TrackStrategy {
  kIntercept,  // filter, predict, retarget from the moving state (this project's)
  kSeedCubic,  // the seed's: a rest-to-rest cubic to each detection
};
const char* ToString(TrackStrategy strategy);  // "intercept", "seed-cubic"
// Parses one of those names; false for anything else.
bool ParseTrackStrategy(std::string_view name, TrackStrategy* strategy);

enum class FrameTiming {
  kTriggered,    // the tracker exposes frames at rate_hz (the simulated clock)
  kFreeRunning,  // the camera runs on its own, grabbed in a thread (real time)
};

// The detector's options for tracking: the defaults with a shorter visible outline accepted.
vision::BallDetectorOptions TrackingDetectorOptions();
// The filter's options for tracking: the defaults trusting the detections more and letting the
// ball change velocity faster (see TrackOptions::filter).
BallFilterOptions TrackingFilterOptions();
// The intercept's options for tracking: the defaults hovering kTrackingHoverHeightMm high.
inline constexpr double kTrackingHoverHeightMm = 60.0;
InterceptOptions TrackingInterceptOptions();

struct TrackOptions {
  TrackStrategy strategy = TrackStrategy::kIntercept;
  FrameTiming timing = FrameTiming::kTriggered;
  // How long the tracking runs, from the session's start [s].
  double duration_s = 4.0;
  // Frames per second (triggered) [Hz].
  double rate_hz = 30.0;
  // From a frame's exposure to its image being available [s].
  double latency_s = 0.05;
  // A new trajectory takes over this long after its image is processed (see the header) [s].
  double retarget_lead_s = 0.01;
  // The ball counts as reached within this horizontal distance of the tool point [mm].
  double reach_threshold_mm = 5.0;
  // Track balls of this colour class only; empty: any colour.
  std::string color;
  // Before the ball appears, the arm hovers above this board point (base frame x, y) [mm].
  Eigen::Vector2d ready_ball_base_mm = Eigen::Vector2d(90.0, 0.0);
  // The detector. The gripper hovering above the ball hides most of it from the overhead camera:
  // what shows is an arc of its outline, so the tracker accepts a shorter one than sorting does
  // (the detector then finds the centre the visible arc agrees on, with the radius known: a
  // fixed_radius_mm left unset becomes the tracked ball's radius).
  vision::BallDetectorOptions detector = TrackingDetectorOptions();
  // The ball's filter: noise, gating. The located ball scatters by 0.1-0.3 mm on the twin, and a
  // ball that stops within a quarter of a second or rolls round a 25 mm circle at 50 mm/s
  // outruns the default's constant-velocity prior by more than the 5 mm goal: the tracking
  // default takes a 0.5 mm detection noise and a 5000 mm^2/s^3 acceleration density.
  BallFilterOptions filter = TrackingFilterOptions();
  // Hover height, the share of the limits, the follow time (the seed's cubic uses the same
  // hover height and limit scale). The tracking default hovers higher than InterceptOptions':
  // under the lab camera, the gripper 30-35 mm above the ball's centre hides it completely once
  // it is reached; from 45 mm on an arc of its outline shows in every frame, but the centre the
  // detector finds from that arc is off by up to 2 mm at 50 mm; from 60 mm by well under 1 mm.
  InterceptOptions intercept = TrackingInterceptOptions();
  // How the session checks replacements.
  driver::StreamOptions stream;

  bool IsValid(std::string* why) const;
};

// One camera frame of the run (the track log's row: docs/REPORT.md).
struct TrackFrame {
  double t_s = 0.0;  // exposure, from the session's start [s]
  bool detected = false;
  Eigen::Vector3d detected_base = Eigen::Vector3d::Zero();  // the located ball [mm]
  bool filtered = false;                                    // the filter has the ball
  Eigen::Vector3d filtered_base = Eigen::Vector3d::Zero();  // its estimate at t_s [mm]
  bool predicted = false;                                   // a trajectory was planned
  // Where the plan meets the ball (the seed's: the detection) [mm].
  Eigen::Vector3d predicted_base = Eigen::Vector3d::Zero();
  Eigen::Vector3d ee_base = Eigen::Vector3d::Zero();  // the tool point at t_s [mm]
  std::optional<Eigen::Vector3d> true_base;           // the twin's ball at t_s [mm]
  double error_mm = 0.0;                    // horizontal |ee - ball|, NaN when the ball is unknown
  std::optional<double> ball_clearance_mm;  // the arm's bodies from the true ball [mm]
  double compute_ms = 0.0;                  // photo to new setpoint: detect ... replace [ms]
  double grab_ms = 0.0;                     // the camera's (the twin's rendering) [ms]
  bool replaced = false;                    // the session took the new trajectory
  std::string note;                         // the filter's or the session's word when not plain
};

enum class TrackTermination {
  kCompleted,    // ran for duration_s; the arm braked and holds
  kDriverFault,  // the session faulted (message says why); the arm holds
  kCameraFault,  // no frame from the camera
};
const char* ToString(TrackTermination termination);

struct TrackSummary {
  TrackTermination termination = TrackTermination::kCompleted;
  std::string message;
  TrackStrategy strategy = TrackStrategy::kIntercept;
  std::vector<TrackFrame> frames;
  std::optional<double> first_detection_s;  // exposure of the first frame with the ball [s]
  std::optional<double> reached_s;          // exposure of the first frame within the threshold
  std::optional<double> time_to_reach_s;    // reached_s - first_detection_s [s]
  double rms_error_mm = 0.0;                // over the frames from reached_s on [mm]
  double max_error_mm = 0.0;
  // Over the frames while the twin's ball moved, from reached_s on (NaN without truth) [mm].
  double max_error_moving_mm = 0.0;
  int detections = 0;
  int replacements = 0;            // trajectories the session took
  int refusals = 0;                // and refused
  double compute_median_ms = 0.0;  // over the frames processed
  double compute_p90_ms = 0.0;
  double compute_max_ms = 0.0;
  double grab_median_ms = 0.0;
  std::optional<double> min_ball_clearance_mm;  // over the frames (the twin)
  driver::ExecutionSummary stream;              // the session: cycles, tracking, fault, hold
  double wall_time_s = 0.0;

  bool ok() const { return termination == TrackTermination::kCompleted; }
  // "completed (intercept): reached in 0.62 s, then RMS 0.8 mm, max 2.1 mm; ..."
  std::string BriefReport() const;
};

struct TrackHooks {
  // A line a person can follow.
  std::function<void(const std::string& line)> progress;
  // Called once the session has started, with the transport clock's time of its t = 0 (the
  // twin's ball starts rolling then).
  std::function<void(double clock_origin_s)> started;
  // The twin's truth: the ball's centre at session time t [mm]; empty off the twin.
  std::function<std::optional<Eigen::Vector3d>(double t_s)> ball_truth;
  // Whether the twin's ball is moving at session time t (for max_error_moving_mm).
  std::function<bool(double t_s)> ball_moving;
  // Every processed frame with what was detected in it (outside the compute time).
  std::function<void(const vision::Frame& frame, const vision::BallDetectionResult& detected)>
      photo;
};

class Tracker {
 public:
  // Throws pickplace::Error for invalid options, or when the ready pose is out of reach.
  Tracker(cell::WorkCell cell, motion::RobotModel model, vision::ColorClasses colors,
          TrackOptions options = {});
  ~Tracker();

  // Moves the arm to the ready pose (if it is not there), then tracks for duration_s.
  TrackSummary Run(vision::FrameSource& camera, driver::ArmDriver& arm,
                   const TrackHooks& hooks = {});

  // The arm hovering above options.ready_ball_base_mm [rad].
  const motion::JointVector& ready_q() const { return ready_q_; }
  const TrackOptions& options() const { return options_; }
  const cell::WorkCell& cell() const { return cell_; }
  // The tracked ball's radius: its colour class's fixed one, else the cell's for the colour [mm].
  double ball_radius_mm() const { return radius_mm_; }

 private:
  cell::WorkCell cell_;
  motion::RobotModel model_;
  vision::ColorClasses colors_;
  TrackOptions options_;
  motion::JointVector ready_q_ = motion::JointVector::Zero();
  double radius_mm_ = 0.0;
};

// The arm's ready pose for `options`: the tool point hover_height_mm above a ball of `radius_mm`
// at ready_ball_base_mm, nearest the zero configuration. Throws pickplace::Error when it is out
// of reach.
motion::JointVector TrackReadyPose(const motion::RobotModel& model, const cell::WorkCell& cell,
                                   const TrackOptions& options, double radius_mm);

// `trajectory` followed by a stop: from its end state, every joint decelerating at once at
// `acceleration_scale` of its limit, to rest (nothing appended when it ends at rest).
motion::JointTrajectory WithStop(const motion::JointTrajectory& trajectory,
                                 const motion::RobotModel& model, double acceleration_scale);

}  // namespace pickplace::tasks
