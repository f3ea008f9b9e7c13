// What the twin renders: the work cell (board, plate, table, bins, obstacles, camera mount), the
// board's pose for this image (it is hand-held in a calibration dance), the balls, the arm at
// given joint angles, and the light. Everything is in the robot's base frame, in mm.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/cell/shapes.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/arm_collision_model.h"

namespace pickplace::sim {

struct Ball {
  std::string color;                                 // colour class, e.g. "red"
  double radius_mm = 10.0;                           // [mm]
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();  // centre in the base frame [mm]
  bool in_gripper = false;                           // held by the gripper
  // Its surface colour when not the appearance's colour for `color` (another shade of the
  // class, Appearance::ball_variants), linear RGB reflectance.
  std::optional<Eigen::Vector3d> reflectance_rgb = std::nullopt;
};

// A coloured object beside the board that is no ball (a ruler, a printed label, a coloured part
// of the arm, a coloured bin's wall): a box in the base frame.
struct Distractor {
  std::string kind;  // "ruler", "label", "arm_part", "bin_wall" (for messages)
  cell::Box box;     // frame_T_box is base_T_box [mm]
  Eigen::Vector3d reflectance_rgb = Eigen::Vector3d::Ones();  // linear RGB
};

// Light in the cell: ambient, a directional "window" light, and a lamp whose inverse-square
// falloff makes the light uneven over the board. Linear radiometric units: 1 is white paper
// under nominal light.
struct Lighting {
  double level = 1.0;  // overall light, 1 = nominal (0.5..1.5 used)
  // Light colour gains; the default is the lab's warm light as the real images show it
  // (white paper at about (225, 220, 205) in 8-bit RGB).
  Eigen::Vector3d tint_rgb{1.0, 0.97, 0.88};
  double ambient = 0.45;                              // light from every direction
  double directional = 0.25;                          // directional light strength
  Eigen::Vector3d toward_light_base{0.3, -0.4, 1.0};  // direction to the directional light
  double lamp = 0.45;                                 // lamp strength at lamp_reference_mm
  Eigen::Vector3d lamp_base_mm{60.0, -160.0, 600.0};  // lamp position [mm]
  double lamp_reference_mm = 650.0;                   // distance at which the lamp gives `lamp`
  double specular = 0.35;                             // strength of the balls' highlights
  double ball_shadows = 1.0;  // strength of the balls' contact and directional shadows (0: none)
  double shininess = 24.0;    // Blinn-Phong exponent (soft highlights)
};

// Surface colours, linear RGB reflectance in [0, 1].
struct Appearance {
  Eigen::Vector3d paper{0.66, 0.66, 0.64};       // white squares and margin
  Eigen::Vector3d ink{0.022, 0.022, 0.026};      // black squares
  Eigen::Vector3d plate{0.56, 0.57, 0.58};       // the plate around the paper
  Eigen::Vector3d wood_light{0.50, 0.34, 0.19};  // table, light grain
  Eigen::Vector3d wood_dark{0.42, 0.28, 0.15};   // table, dark grain
  double wood_ring_mm = 6.0;                     // spacing of the table's grain lines [mm]
  Eigen::Vector3d arm{0.035, 0.035, 0.04};       // links and gripper (dark plastic)
  Eigen::Vector3d bin{0.55, 0.55, 0.58};         // neutral bin walls (colour: a label strip)
  Eigen::Vector3d obstacle{0.15, 0.15, 0.16};    // mast, walls
  // Ball colours by class name; a scene with a colour not listed here is an error.
  std::map<std::string, Eigen::Vector3d> balls{
      {"red", {0.62, 0.04, 0.04}},    {"orange", {0.80, 0.25, 0.03}},
      {"yellow", {0.75, 0.62, 0.04}}, {"green", {0.07, 0.40, 0.08}},
      {"blue", {0.04, 0.12, 0.55}},   {"purple", {0.30, 0.06, 0.42}}};
  // Other shades of the classes; scene sampling draws them for a share of the balls
  // (BallSceneOptions::variant_fraction). These reproduce the white-balanced CIELAB colours
  // measured on the lab's real balls (`pickplace colors learn` on ../shared/datasets/real-balls:
  // dull red, orange, pale yellow, lime green, magenta); the shared frames show no blue ball on a
  // board, so blue has none.
  std::map<std::string, std::vector<Eigen::Vector3d>> ball_variants{
      {"red", {{0.287, 0.021, 0.039}}},
      {"orange", {{0.924, 0.248, 0.063}}},
      {"yellow", {{0.762, 0.543, 0.067}}},
      {"green", {{0.366, 0.427, 0.050}}},
      {"purple", {{0.536, 0.057, 0.147}}}};
};

struct Scene {
  // The cell as it stands: the board at the cell's base_T_board, no balls, no arm.
  explicit Scene(cell::WorkCell work_cell)
      : cell(std::move(work_cell)), base_T_board(cell.base_T_board) {}

  cell::WorkCell cell;
  Eigen::Isometry3d base_T_board = Eigen::Isometry3d::Identity();  // this image's board pose
  std::vector<Ball> balls;
  std::vector<Distractor> distractors;          // coloured objects beside the board
  std::optional<Eigen::Vector3d> joint_angles;  // the arm's joint angles when it is drawn [rad]
  // The arm's bodies at joint_angles, as the planner checks them (motion::ArmCollisionModel: the
  // robot file's collision volumes); the renderer draws the column, the links and the gripper.
  std::optional<motion::PosedArm> arm;
  Lighting lighting;
  Appearance appearance;
};

}  // namespace pickplace::sim
