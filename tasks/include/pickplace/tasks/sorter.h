// Sorting the balls on the board into their colours' bins, the seed's main demonstration: take a
// photo, find and locate the balls on the board, pick the next one (an order that shortens the
// motion), place it in its bin, take another photo to see that it left the board, and repeat
// until the board is empty. Balls off the board (sorted already, or never on it) are ignored.
//
//   Sorter sorter(cell, model, colors, SortOptions{});
//   sorter.CheckSetup();                                  // bins in reach, every colour a bin
//   const SortSummary s = sorter.Run(camera, arm, hooks);   // camera: vision::FrameSource
//
// It recovers rather than stops: a missed grasp (the ball is still where it was) is retried up
// to max_attempts, then skipped with its reason; a ball that moved is located again; a ball of an
// unknown colour is left and reported; a ball out of reach or without a collision-free approach is
// skipped with the reason; a dropped ball is found again in the next photo. A driver fault stops
// the run: the driver holds the arm where it is, and the summary says why.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/color_classes.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::tasks {

struct SortOptions {
  // Attempts at one ball before it is skipped (a missed grasp leaves it on the board).
  int max_attempts = 3;
  // A ball seen within this distance of where a known ball of its colour was is that ball,
  // unmoved [mm]: localisation noise and a nudge by the jaws stay well inside it.
  double same_place_mm = 8.0;
  // Within this distance it is that ball, moved (knocked, or pushed by the gripper) [mm].
  double moved_mm = 40.0;
  // The run stops after this many photos whatever happens (a bound on the loop).
  int max_photos = 200;
  // The ball's bottom is this far above its bin's rim when it is released [mm].
  double drop_height_mm = 15.0;
  // The arm keeps this from the balls on the board, instead of the robot file's clearance from
  // the cell [mm]; negative: it may press into a neighbour by that much. A ball is light and
  // rolls aside (the next photo locates it again); with the cell's clearance the gripper housing
  // (58 mm across, its underside 11 mm above the held ball's centre) would keep any two touching
  // balls from ever being picked. The balls enter the planner's world smaller by the difference.
  double ball_clearance_mm = -2.0;
  // Pick and place motions: approach height, gripper times, the camera-clear pose, planning.
  motion::PickPlaceOptions pick_place;

  bool IsValid(std::string* why) const;
};

enum class BallOutcome { kPending, kSorted, kSkipped, kFailed };
const char* ToString(BallOutcome outcome);  // "pending", "sorted", "skipped", "failed"

// One ball the run saw on the board.
struct SortedBall {
  int id = 0;                                               // in the order first seen
  std::string color;                                        // colour class, or "unknown"
  Eigen::Vector3d detected_base = Eigen::Vector3d::Zero();  // where it was first located [mm]
  std::optional<Eigen::Vector3d> true_base;                 // the twin's truth then [mm]
  double radius_mm = 0.0;
  int attempts = 0;  // picks tried
  // Arm time from the run's start [s]: the last pick started, the gripper had the ball, it was
  // released over its bin; nullopt for what did not happen.
  std::optional<double> pick_start_s;
  std::optional<double> pick_end_s;
  std::optional<double> place_end_s;
  int first_photo = 0;  // the photo it was first seen in
  BallOutcome outcome = BallOutcome::kPending;
  std::string reason;  // why it was skipped or failed; "in its bin" when sorted
};

enum class SortTermination {
  kBoardEmpty,   // no ball left on the board that can be sorted
  kDriverFault,  // the arm faulted or refused a motion (message says which); it holds position
  kCameraFault,  // no frame from the camera
  kPhotoLimit,   // max_photos reached
};
const char* ToString(SortTermination termination);

struct SortSummary {
  SortTermination termination = SortTermination::kBoardEmpty;
  std::string message;
  std::vector<SortedBall> balls;
  int sorted = 0;
  int skipped = 0;
  int failed = 0;
  int photos = 0;
  double arm_time_s = 0.0;       // arm time from the first motion to the end [s]
  double motion_time_s = 0.0;    // of it, executing trajectories and gripper moves [s]
  double bound_time_s = 0.0;     // the same paths run time-optimally at the joint limits [s]
  double planning_time_s = 0.0;  // wall time spent planning [s]
  double wall_time_s = 0.0;
  // Balls sorted per minute of arm time.
  double BallsPerMinute() const { return arm_time_s > 0 ? 60.0 * sorted / arm_time_s : 0.0; }
  bool ok() const { return termination == SortTermination::kBoardEmpty; }
  // "board empty: 11 of 12 balls sorted, 1 skipped (unknown colour); 8.4 balls/min ..."
  std::string BriefReport() const;
};

// What the run tells its caller as it goes; every member may be empty.
struct SortHooks {
  // A line a person can follow ("ball 3 of 12: red at (120.4, -30.2) mm: picking").
  std::function<void(const std::string& line)> progress;
  // Every photo with what was detected in it (for --frames).
  std::function<void(const vision::Frame& frame, const vision::BallDetectionResult& detected)>
      photo;
  // The twin's truth: where the balls are now [mm] and their colours (nullopt off the twin).
  std::function<std::vector<std::pair<std::string, Eigen::Vector3d>>()> truth;
};

class Sorter {
 public:
  // Throws pickplace::Error for invalid options.
  Sorter(cell::WorkCell cell, motion::RobotModel model, vision::ColorClasses colors,
         SortOptions options = {});
  ~Sorter();

  // What must hold before anything moves; throws pickplace::Error naming the colour or bin: every
  // colour class has a bin, and every bin's drop point has an approach within the joint limits
  // that clears the cell holding the largest ball.
  void CheckSetup() const;

  // Sorts until the board is empty or something stops it. The arm first moves to the
  // camera-clear pose (options.pick_place.camera_clear_q), where every photo is taken.
  SortSummary Run(vision::FrameSource& camera, driver::ArmDriver& arm, const SortHooks& hooks = {});

  const cell::WorkCell& cell() const { return cell_; }
  const SortOptions& options() const { return options_; }

 private:
  cell::WorkCell cell_;
  motion::RobotModel model_;
  vision::ColorClasses colors_;
  SortOptions options_;
};

}  // namespace pickplace::tasks
