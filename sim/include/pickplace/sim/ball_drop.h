// Where a ball released from the gripper comes to rest: it falls straight down onto what is below
// it (a bin's floor, the board, the table), and one released over a bin's rim rolls off to the
// side it is mostly over.
//
//   const BallRest rest = DropBall(cell, p_release, 10.0);
//   rest.p_base;                    // its centre at rest [mm, base frame]
//   rest.Describe(cell);            // "bin red", "bin red (rolled in off its rim)", "board", ...
//
// The model, deliberately simple and exact about where a ball ends:
// - A ball whose footprint (the disc of its radius around its centre, seen from above) fits
//   inside a bin's inner walls lands on that bin's floor, where it was.
// - A footprint that overlaps a bin's wall (a ball over the rim, or beside it inside the bin)
//   goes to the side of the wall's midline its centre is on: inside, onto the floor moved away
//   from the walls just enough to fit; outside, moved out of the bin's footprint along the
//   shortest way, then dropped again from there (it may land on a neighbouring bin).
// - Anywhere else it lands on the board when its centre is over the plate, and on the table
//   otherwise, moved off the plate's edge when its footprint overlaps it.
// The fall takes no time, the ball does not bounce or roll on flat ground, and other balls and
// the cell's obstacles are not in its way (a ball dropped onto another or onto the mast clamp
// ends on the surface below them).
#pragma once

#include <Eigen/Core>
#include <string>

#include "pickplace/cell/work_cell.h"

namespace pickplace::sim {

enum class Landing {
  kBoard,  // on the board's face
  kTable,  // on the table top
  kBin,    // on a bin's floor
};
const char* ToString(Landing landing);  // "board", "table", "bin"

struct BallRest {
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();  // the centre at rest [mm]
  Landing landing = Landing::kTable;
  int bin = -1;             // kBin: index into WorkCell::bins
  bool rolled_in = false;   // kBin: it touched a wall and rolled in off the rim
  int rolled_off_bin = -1;  // the bin whose wall it touched and rolled off outwards, or -1
  // "bin red", "bin red (rolled in off its rim)", "table (rolled off bin red's rim)", "board".
  std::string Describe(const cell::WorkCell& cell) const;
};

// A ball of `radius_mm` released with its centre at `p_release` [mm, base frame].
BallRest DropBall(const cell::WorkCell& cell, const Eigen::Vector3d& p_release, double radius_mm);

}  // namespace pickplace::sim
