// The work cell as solids: the one expansion of a WorkCell into shapes in the base frame, used by
// both the planner's collision world (motion/collision_world.h) and the twin's renderer
// (sim/src/scene_geometry.cc), so what is drawn is what is checked.
//
//   for (const CellSolid& s : CellSolids(cell)) use(s.name, s.kind, s.shape);
//
// The table is a half-space below its top; the board's plate a box under the printed face (its
// rounded corners are inside the box: the renderer cuts them, the planner keeps the box); each
// bin a floor and four walls standing on the table, open at the top so a ball can be dropped in,
// with a thin label strip in the bin's colour on the outer face of the wall that faces the camera
// (a bin of the balls' own colour would hide them from a colour detector); then the cell's
// obstacles.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pickplace/cell/shapes.h"
#include "pickplace/cell/work_cell.h"

namespace pickplace::cell {

enum class SolidKind { kTable, kPlate, kBinFloor, kBinWall, kBinLabel, kObstacle };
std::string_view SolidKindName(SolidKind kind);  // "table", "plate", "bin floor", ...

struct CellSolid {
  std::string name;  // for messages, e.g. "bin red wall +x", "camera_mast"
  SolidKind kind = SolidKind::kObstacle;
  Shape shape;   // base frame
  int bin = -1;  // index into WorkCell::bins for a bin's parts, else -1
};

// The label strip on a bin's wall: this share of the wall's width, this tall, this far below the
// rim (a grey band separates it from balls seen over the rim), standing this far off the wall
// [mm].
inline constexpr double kBinLabelWidthFraction = 0.8;
inline constexpr double kBinLabelHeightMm = 6.0;
inline constexpr double kBinLabelBelowRimMm = 6.0;
inline constexpr double kBinLabelThicknessMm = 0.5;

std::vector<CellSolid> CellSolids(const WorkCell& cell);

}  // namespace pickplace::cell
