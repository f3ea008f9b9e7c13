// Random scenes for the twin's datasets, each a pure function of (options, seed): calibration
// views of a hand-held board, ball scenes for detection and localization, and a ball held in the
// gripper at many arm poses.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/sim/scene.h"
#include "pickplace/sim/twin.h"

namespace pickplace::sim {

// A hand-held board in front of the fixed camera, posed as a good calibration dance: boards close
// enough to fill much of the image, aimed all over it (image corners included), tilted both ways,
// the arm in the way only sometimes. The defaults suit the lab lens and the 7x10 board.
struct CalibrationViewOptions {
  // Camera centre to board centre [mm], and never beyond the table along the viewing ray (the lab
  // camera is 262 mm above it, so the table is the usual bound: 270-370 mm away, where the
  // board's 200 mm side spans 630-470 px of the 800 px image).
  double min_distance_mm = 150.0;
  double max_distance_mm = 400.0;
  // Board normal away from the viewing ray, uniform in [min, max], towards a direction spread
  // around the ray (a golden-angle sequence over the view index), so both axes tilt. Steep tilts
  // are what determine the focal length and distortion apart from the board distance [deg].
  double min_tilt_deg = 20.0;
  double max_tilt_deg = 60.0;
  double max_roll_deg = 45.0;  // rotation about the board normal [deg]
  // The board centre is aimed at a point of the image inset by this fraction of its size on each
  // side; boards aimed at the inset's edge still reach the image corners.
  double aim_margin = 0.1;
  double arm_probability = 0.15;  // chance the arm is moved to a random in-limit pose
  // Views with fewer visible corners are resampled (of 54; in the lab cell the table keeps boards
  // close, so more than ~40 means boards aimed near the image centre only).
  int min_visible_corners = 35;
  int max_attempts = 500;  // then the attempt with the most visible corners is kept

  bool IsValid(std::string* why) const;
};

// Balls on and around the board seen by the fixed camera.
struct BallSceneOptions {
  int balls = 12;     // number of balls (ignored with grid)
  bool grid = false;  // one ball on every inner corner of the board
  std::vector<std::string> colors{"red", "orange", "yellow", "green", "blue", "purple"};
  double off_board_fraction = 0.2;  // share of balls already sorted (off the printed sheet)
  // Share of the sorted balls set aside in the camera's view instead of dropped in their bin: on
  // the plate's margin beyond the printed sheet or on the table next to the plate, never in a bin,
  // an obstacle, the arm's column or another ball. Their centres lie 1-60 mm beyond the sheet's
  // edge, denser near it (about 40% within 10 mm: the hardest on/off-board call). Positions that
  // are not fully in the image are redrawn. The rest of the sorted balls go to their bins (which
  // the lab cell's camera does not see), or beside the plate when their colour has none.
  double set_aside_fraction = 0.4;
  double touching_fraction = 0.25;   // share of on-board balls placed touching another
  double gripper_probability = 0.3;  // chance the gripper hovers low over a ball, partly hiding it
  double min_light = 0.5;            // lighting level range (1 = nominal)
  double max_light = 1.5;
  double max_tint = 0.15;  // warm/cool light: red and blue gains 1 +- this, opposite signs
  // Ball radii drawn uniformly from this list [mm]; empty: the cell's radius for the colour.
  std::vector<double> radii_mm;
  // Share of balls in another shade of their colour (Appearance::ball_variants).
  double variant_fraction = 0.0;
  // Coloured objects placed beside the plate, in view (Scene::distractors): rulers, printed
  // labels with a coloured print, coloured parts beside the arm's base, coloured bins' walls.
  int distractors = 0;
  bool IsValid(std::string* why) const;

  // The variety of the lab's real frames, as detection_evaluation draws it: balls of 10, 11.5
  // and 12.5 mm, two thirds of them in the real balls' colours (Appearance::ball_variants),
  // warm to bluish light (tint +-0.25 on the lab's
  // warm light), and 2 distractors. These draws use their own random stream, so the balls'
  // positions, the light and the arm are those of the default options with the same seed.
  static BallSceneOptions LabVariety();
};

// One ball held by the gripper, the arm at a random in-limit pose where the ball is seen.
struct GripperSequenceOptions {
  std::string color = "orange";
  double min_height_mm = 25.0;        // lowest ball centre above the board [mm]
  double min_visible_fraction = 0.3;  // poses hiding more of the ball are resampled
  int max_attempts = 500;
  bool IsValid(std::string* why) const;
};

// With view_index >= 0 the aim point is point view_index of an R2 low-discrepancy sequence over
// the aim region (jittered), so views 0..N-1 of a dataset cover the image evenly for any N, and
// the tilt directions are spread the same way; with view_index < 0 both are uniformly random.
Scene SampleCalibrationView(const Twin& twin, const CalibrationViewOptions& options, uint64_t seed,
                            int view_index = -1);
Scene SampleBallScene(const Twin& twin, const BallSceneOptions& options, uint64_t seed);
// nullopt when no pose within max_attempts shows the ball well enough.
std::optional<Scene> SampleGripperScene(const Twin& twin, const GripperSequenceOptions& options,
                                        uint64_t seed);

}  // namespace pickplace::sim
