// Scenes for the sorting run on the twin: balls of the lab's colours and sizes on the board,
// some touching, some already off it, under varied light (a seeded random scene), or the balls a
// scene file lists. The sorting app and the simulated arm's server build the same scene from the
// same seed or file, so a twin camera in one process sees the other's balls.
//
// Scene file (YAML, lengths mm):
//   balls:
//     - {color: red, position_mm: [120, -40, 10], radius_mm: 12.5}   # radius: the cell's default
//   light: 1.0          # optional, the lighting level
#pragma once

#include <cstdint>
#include <filesystem>

#include "pickplace/sim/scene.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"

namespace pickplace::sim {

// Most balls that a sorting scene may hold (every one must fit on the board).
inline constexpr int kMaxSortBalls = 40;

// The options of a sorting scene of `balls` balls: the lab's variety (BallSceneOptions::
// LabVariety: the real balls' colours and 10-12.5 mm sizes, warm to bluish light, distractors), a
// share already off the board, a quarter of the rest touching another, light 60-140 %, the
// gripper away.
BallSceneOptions SortSceneOptions(int balls);

// A seeded random sorting scene; throws pickplace::Error when `balls` is outside 1..kMaxSortBalls.
Scene SampleSortScene(const Twin& twin, int balls, uint64_t seed);

// The scene a file lists; throws pickplace::Error naming the file and field.
Scene ReadSortScene(const Twin& twin, const std::filesystem::path& path);

}  // namespace pickplace::sim
