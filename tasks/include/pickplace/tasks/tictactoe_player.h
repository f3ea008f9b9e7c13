// Tic-tac-toe against a person on the work cell's grid (the cell file's `tictactoe:` section; the
// rules and the judge are tictactoe_game.h). Each photo is read into the pieces on the grid's
// cells, in the robot's supply and elsewhere on the board, and judged against the last legal
// position: a problem (two pieces at once, a piece off the grid or moved, a robot piece disturbed,
// a wrong colour, ...) is said and waited out with further photos; the person's legal move is
// answered with the perfect reply, a robot piece taken from the supply and placed on its cell
// (pick, then place with the ball released just above the board), then a photo to see it landed.
// Until someone wins or the board is full.
//
//   TicTacToePlayer player(cell, model, colors, TicTacToeOptions{});
//   player.CheckSetup();                      // colours known; every cell and supply square
//   reached const TicTacToeSummary s = player.Run(camera, arm, hooks);   // camera:
//   vision::FrameSource s.Result();                               // "robot_wins", "draw",
//   "robot_loses", "unfinished"
//
// Photos are taken from the camera-clear pose (options.pick_place.camera_clear_q). While it waits
// for the person the robot takes a photo every photo_interval_s of the arm's clock (a person's
// time to act; on the twin the simulated clock makes it free), calling hooks.person before each:
// the twin's scripted opponent acts there. A robot piece that did not land on its cell (a missed
// grasp, a drop on the way) is placed again, the stray piece first. A driver fault stops the game.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "pickplace/calib/localization.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/driver/arm_driver.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/tasks/tictactoe_game.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/color_classes.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::tasks {

struct TicTacToeOptions {
  // Who places the first piece: Mark::kPerson or Mark::kRobot.
  Mark first = Mark::kPerson;
  // A placed piece is released with its bottom this far above the board [mm]: the gripper's
  // housing then clears the pieces on the neighbouring cells (one square away), and the ball
  // falls onto its cell.
  double drop_height_mm = 12.0;
  // A robot piece within this distance of a supply square's centre (board plane) is in the
  // supply [mm].
  double supply_radius_mm = 12.5;
  // The arm keeps this from the pieces on the board (as SortOptions::ball_clearance_mm) [mm].
  double ball_clearance_mm = 0.5;
  // Placements of one move tried before the game stops (the piece did not land on its cell).
  int max_place_attempts = 3;
  // Photos taken while waiting for a legal position or the person's move, per turn, before the
  // game stops: a bound on the wait.
  int max_wait_photos = 120;
  // Arm-clock time between two photos while waiting for the person [s].
  double photo_interval_s = 1.0;
  // Pick and place motions: approach height, gripper times, the camera-clear pose, planning.
  motion::PickPlaceOptions pick_place;

  bool IsValid(std::string* why) const;
};

enum class PieceOwner { kPerson, kRobot, kOther };
enum class PiecePlace { kCell, kSupply, kOffGrid };
const char* ToString(PieceOwner owner);  // "person", "robot", "other"
const char* ToString(PiecePlace place);  // "cell", "supply", "off_grid"

// A ball located on the board in one photo.
struct SeenPiece {
  std::string color;
  PieceOwner owner = PieceOwner::kOther;
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();  // its centre [mm]
  double radius_mm = 0.0;
  PiecePlace place = PiecePlace::kOffGrid;
  int index = -1;  // kCell: the cell 0..8; kSupply: the supply square's index
};

// What one photo shows of the game.
struct GridReading {
  GridObservation grid;           // for JudgeObservation (the supply not counted)
  std::vector<SeenPiece> pieces;  // every ball located on the board
  int supply = 0;                 // robot pieces in the supply
};

// A piece placed on the grid, in the order the game saw them.
struct GameMove {
  Mark who = Mark::kPerson;
  int cell = -1;
  int photo = -1;    // the photo that showed it on its cell
  double t_s = 0.0;  // arm time from the game's start [s]
  int attempts = 1;  // the robot's placements tried (1 for the person)
};

// A problem the robot noticed and waited out.
struct GameNotice {
  Verdict verdict = Verdict::kUnchanged;
  int cell = -1;        // the cell concerned, -1 none
  std::string message;  // JudgeObservation's: "2 pieces placed at once (cells 0 and 8)"
  int photo = -1;       // the photo it was first seen in
  double t_s = 0.0;     // arm time then [s]
  // The first photo that no longer showed it (a legal position again, or another problem); -1
  // never.
  int resolved_photo = -1;
};

enum class TicTacToeTermination {
  kGameOver,       // someone won or the board is full
  kPersonTimeout,  // no legal position or move within max_wait_photos photos
  kSupplyEmpty,    // the robot had no piece left to place
  kCannotPlace,    // no pick or place could be planned, or the piece kept missing its cell
  kDriverFault,    // the arm faulted or refused a motion; it holds position
  kCameraFault,    // no frame from the camera
};
const char* ToString(TicTacToeTermination termination);  // "game over", "person timeout", ...

struct TicTacToeSummary {
  TicTacToeTermination termination = TicTacToeTermination::kGameOver;
  std::string message;
  Position position;  // the last legal position
  Outcome outcome = Outcome::kOngoing;
  std::vector<GameMove> moves;
  std::vector<GameNotice> notices;
  int photos = 0;
  double arm_time_s = 0.0;       // arm time from the first motion to the end [s]
  double motion_time_s = 0.0;    // of it, executing trajectories and gripper moves [s]
  double planning_time_s = 0.0;  // wall time spent planning [s]
  double wall_time_s = 0.0;

  bool ok() const { return termination == TicTacToeTermination::kGameOver; }
  // "robot_wins", "draw", "robot_loses" (the person won), or "unfinished".
  const char* Result() const;
  // "game over: draw after 9 moves; 2 problems noticed; 14 photos; arm time 61.2 s; wall 1.9 s"
  std::string BriefReport() const;
};

// The position as rows of the grid: "P.R/.P./..R" (P person, R robot, . empty).
std::string ToString(const Position& p);

// What the game tells its caller as it goes; every member may be empty.
struct TicTacToeHooks {
  // A line a person can follow ("robot: cell 4", "noticed: a piece moved from cell 0 to cell 3").
  std::function<void(const std::string& line)> progress;
  // Every photo with what was detected in it (for --frames).
  std::function<void(const vision::Frame& frame, const vision::BallDetectionResult& detected)>
      photo;
  // Before each photo taken while waiting for the person, with the last legal position and the
  // judgement of the previous photo: the person's chance to act (the twin's opponent).
  std::function<void(const Position& legal, const GameJudgement& last)> person;
};

class TicTacToePlayer {
 public:
  // Throws pickplace::Error for invalid options or a cell without a tictactoe section.
  TicTacToePlayer(cell::WorkCell cell, motion::RobotModel model, vision::ColorClasses colors,
                  TicTacToeOptions options = {});
  ~TicTacToePlayer();

  // What must hold before anything moves; throws pickplace::Error naming the colour, cell or
  // square: both colours are colour classes, every supply square's piece can be picked and a
  // piece can be placed on every cell, with every other cell and square occupied.
  void CheckSetup() const;

  // Plays one game. The arm first moves to the camera-clear pose.
  TicTacToeSummary Run(vision::FrameSource& camera, driver::ArmDriver& arm,
                       const TicTacToeHooks& hooks = {});

  // The pieces a detection shows, located and sorted into cells, supply and off the grid (balls
  // the detector places off the board are left out).
  GridReading Read(const vision::BallDetectionResult& detected) const;

  // Where a piece of `radius_mm` rests on cell `cell` / supply square `slot` [mm, base frame].
  Eigen::Vector3d CellPoint(int cell, double radius_mm) const;
  Eigen::Vector3d SupplyPoint(int slot, double radius_mm) const;

  const cell::WorkCell& cell() const { return cell_; }
  const cell::TicTacToeLayout& layout() const { return *cell_.tictactoe; }
  const TicTacToeOptions& options() const { return options_; }

 private:
  cell::WorkCell cell_;
  motion::RobotModel model_;
  vision::ColorClasses colors_;
  TicTacToeOptions options_;
  calib::BallLocalizer localizer_;
};

}  // namespace pickplace::tasks
