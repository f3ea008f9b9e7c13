// Placing a detected grid on the board: which board corner each grid corner is.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "grid_growing.h"
#include "pickplace/cell/board.h"

namespace pickplace::calib::internal {

// What the image shows just beyond one side of the grid.
enum class SideEvidence { kUnknown, kBorder, kContinues };

// A placement maps grid corner (i, j) to board corner (col, row) = rotation * (i, j) + offset,
// with one of the four proper rotations (the board is seen from its printed side).
struct GridPlacement {
  Eigen::Matrix2i rotation = Eigen::Matrix2i::Identity();
  Eigen::Vector2i offset = Eigen::Vector2i::Zero();
  Eigen::Vector2i Apply(const Eigen::Vector2i& ij) const { return rotation * ij + offset; }
};

struct GridLabelling {
  // Every placement that fits the board and agrees with the square colours and the sides seen;
  // the first is used for the labels. Empty: the grid does not belong to this board.
  std::vector<GridPlacement> placements;
  bool fits_board_size = false;  // some placement fits by size alone (ignoring colours, sides)
  // Evidence per side of the grid's bounding box: -i, +i, -j, +j.
  std::array<SideEvidence, 4> sides{};
};

GridLabelling LabelGrid(const GrownGrid& grid, const cv::Mat& smoothed, const cell::Board& board);

}  // namespace pickplace::calib::internal
