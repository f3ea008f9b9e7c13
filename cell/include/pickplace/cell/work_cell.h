// The work cell in the robot's base frame: where the board, the camera, the bins and the
// obstacles are, and how large the balls of each colour are. One file (`cell.yaml`, default
// config/lab_cell.yaml) describes it for the twin, registration, localization and planning.
//
//   WorkCell cell = LoadWorkCell("");            // the built-in lab cell
//   WorkCell mine = ReadWorkCellFile("cell.yaml");
//   WriteWorkCellFile("out/cell.yaml", cell);    // self-contained: the camera is written inline
//
// File format (all lengths mm, poses as 4x4 rows, see config/lab_cell.yaml for a commented one):
//   version: 2                     # 1 is still read when it has no radial_correction
//   board: {squares_rows: 7, squares_cols: 10, square_mm: 25, margin_mm: 20}
//   base_T_board: [[...], [...], [...], [0, 0, 0, 1]]
//   plate: {min_mm: [x, y], max_mm: [x, y], thickness_mm: 6, corner_radius_mm: 12}  # board frame
//   camera: lab_camera.yaml        # a camera file (relative to this file, else built in), or a map
//   base_T_camera: [[...], ...]
//   table_z_mm: -6                 # table top in the base frame
//   ball_radius_mm: {default: 10, red: 10}
//   bins: [{color: red, center_mm: [x, y], size_mm: [x, y, z], wall_mm: 3}]
//   obstacles: [{name: mast, shape: cylinder, base_T_obstacle: ..., radius_mm: 12, length_mm: 300},
//               {name: wall, shape: box, base_T_obstacle: ..., size_mm: [x, y, z]},
//               {name: post, shape: sphere, base_T_obstacle: ..., radius_mm: 20}]
//   radial_correction: {center_px: [u, v], max_radius_px: R, coefficients_px: [...]}  # optional
//   tictactoe: {origin_square: [4, 4], cell_squares: 1, person_color: blue, robot_color: red,
//               supply_squares: [[8, 5], ...]}                                    # optional
// Unknown keys are rejected (a typo must not silently fall back to a default).
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplace/camera/camera.h"
#include "pickplace/camera/radial_correction.h"
#include "pickplace/cell/board.h"
#include "pickplace/core/yaml.h"

namespace pickplace::cell {

// The white plate the printed board is glued to; it moves with the board.
struct BoardPlate {
  Eigen::Vector2d min_mm{-60.0, -60.0};  // plate extent in the board frame, lower x and y [mm]
  Eigen::Vector2d max_mm{285.0, 185.0};  // plate extent in the board frame, upper x and y [mm]
  double thickness_mm = 6.0;             // plate thickness below the printed face [mm]
  double corner_radius_mm = 12.0;        // rounding of the plate's corners in x-y [mm]
};

// An open-topped box standing on the table that sorted balls of one colour are dropped into.
struct Bin {
  std::string color;                          // colour class whose balls go here
  Eigen::Vector2d center_mm{0.0, 0.0};        // centre of the footprint, base x-y [mm]
  Eigen::Vector3d size_mm{60.0, 60.0, 30.0};  // outer size along base x, y and height [mm]
  double wall_mm = 3.0;                       // wall and floor thickness [mm]
};

enum class ObstacleShape { kBox, kCylinder, kSphere };
std::string_view ObstacleShapeName(ObstacleShape shape);  // "box", "cylinder", "sphere"

// A fixed obstacle (camera mast, wall, clamp). The shape is centred on base_T_obstacle's origin;
// a cylinder's axis is that frame's z.
struct Obstacle {
  std::string name;
  ObstacleShape shape = ObstacleShape::kBox;
  Eigen::Isometry3d base_T_obstacle = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size_mm{10.0, 10.0, 10.0};  // box: full extents along its x, y, z [mm]
  double radius_mm = 10.0;                    // cylinder and sphere radius [mm]
  double length_mm = 10.0;                    // cylinder length along its z [mm]
};

// A 3 x 3 tic-tac-toe grid on the board and the squares where the robot's pieces wait, in board
// squares (board.h: square (c, r) spans board x in [(c - 1) s, c s] and y in [(r - 1) s, r s]).
// Cells are numbered row by row: cell 0 at origin_square, columns along board x, rows along y.
struct TicTacToeLayout {
  // The most pieces the robot places in one game (when it starts): the supply holds at least this.
  static constexpr int kMaxRobotPieces = 5;

  Eigen::Vector2i origin_square{4, 4};  // [column, row] of the square in cell 0's outer corner
  int cell_squares = 1;                 // a cell's side [squares]
  std::string person_color = "blue";    // colour class of the person's pieces
  std::string robot_color = "red";      // colour class of the robot's pieces
  // [column, row] of each square off the grid where one robot piece waits, taken in this order.
  std::vector<Eigen::Vector2i> supply_squares;

  // Centre of grid cell `cell` (0..8) in the board frame [mm].
  Eigen::Vector2d CellCenter(const Board& board, int cell) const;
  // The cell whose area holds board-frame point p (its x and y), or -1 when p is off the grid.
  int CellAt(const Board& board, const Eigen::Vector2d& p_board) const;
  // Centre of supply slot `slot` in the board frame [mm].
  Eigen::Vector2d SupplyCenter(const Board& board, int slot) const;
  // True when the square lies in the grid.
  bool InGrid(const Eigen::Vector2i& square) const;
};

struct WorkCell {
  // Every other field starts at its default; the camera has none.
  explicit WorkCell(camera::Camera cell_camera) : camera(std::move(cell_camera)) {}

  Board board;
  Eigen::Isometry3d base_T_board = Eigen::Isometry3d::Identity();
  BoardPlate plate;
  camera::Camera camera;
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();
  double table_z_mm = -6.0;                      // height of the table top in the base frame [mm]
  double default_ball_radius_mm = 10.0;          // radius of a colour not listed below [mm]
  std::map<std::string, double> ball_radius_mm;  // per colour [mm]
  std::vector<Bin> bins;
  std::vector<Obstacle> obstacles;
  // What the camera model cannot express, from the joint refinement (joint_refinement.h); the
  // identity unless the file has `radial_correction: {center_px: [x, y], max_radius_px: R,
  // coefficients_px: [...]}` (radial_correction.h).
  camera::RadialCorrection radial_correction;
  // The tic-tac-toe layout (`tictactoe:`), when the file has one.
  std::optional<TicTacToeLayout> tictactoe;

  // The radius of balls of `color` [mm].
  double BallRadius(std::string_view color) const;
  // The bin for `color`, or nullptr.
  const Bin* FindBin(std::string_view color) const;
  // True when base-frame point p lies over the board's squares (the region balls are picked
  // from), ignoring its height.
  bool IsOverBoard(const Eigen::Vector3d& p_base) const;
  // The centre of a ball of radius r resting on the board at board-frame (x, y).
  Eigen::Vector3d BallOnBoard(double x_mm, double y_mm, double radius_mm) const;

  // Throws pickplace::Error prefixed by `source` naming the offending field and value.
  void Validate(std::string_view source) const;
};

// Reads a work-cell map; a `camera: name.yaml` reference is resolved against `base_dir`, then
// against the built-in config files.
WorkCell ReadWorkCell(const YamlNode& node, const std::filesystem::path& base_dir);
WorkCell ReadWorkCellFile(const std::filesystem::path& path);
// The user's file when `path` is non-empty, else the built-in lab_cell.yaml.
WorkCell LoadWorkCell(const std::string& path);
// Emits the cell as a map with the camera inline (the result needs no other file).
void EmitWorkCell(YAML::Emitter& out, const WorkCell& cell);
// The cell file's text (EmitWorkCell), after Validate(source); for an OutputTransaction.
std::string WorkCellToYaml(const WorkCell& cell, std::string_view source);
// Writes the cell atomically.
void WriteWorkCellFile(const std::filesystem::path& path, const WorkCell& cell);

// Where a held ball's centre is when a ball of `ball_radius_mm` is released over `bin`: above the
// centre of its opening, the ball's bottom `drop_height_mm` above the rim [mm, base frame].
Eigen::Vector3d BinDropPoint(const WorkCell& cell, const Bin& bin, double ball_radius_mm,
                             double drop_height_mm);

// The board's YAML form {squares_rows, squares_cols, square_mm, margin_mm}, shared by the cell
// and dataset files.
Board ReadBoard(const YamlNode& node);
void EmitBoard(YAML::Emitter& out, const Board& board);

}  // namespace pickplace::cell
