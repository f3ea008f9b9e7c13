// Growing checkerboard grids from x-junction candidates.
#pragma once

#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "corner_grid.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/board.h"
#include "saddle_candidates.h"

namespace pickplace::calib::internal {

struct GrownGrid {
  CornerGrid grid{0};
  int id = -1;  // owner id of its candidates (the seed)
  // Parity of i + j of the dark squares: square (i, j) is the one whose corner with the smallest
  // grid coordinates is corner (i, j).
  int dark_parity = 0;
  // Squares whose colour contradicts the checker pattern, out of those checked.
  int inconsistent_squares = 0;
  int checked_squares = 0;
};

// Grids of at least 2x2 squares grown from the strongest seeds, largest first. Grid axes are
// right-handed in the image (i to the right of j when x points right and y down), like the
// board's own axes seen from the front, and no grid extends beyond the board's size.
std::vector<GrownGrid> GrowGrids(const std::vector<SaddleCandidate>& candidates,
                                 const cv::Mat& smoothed, const cell::Board& board,
                                 const CheckerboardDetectorOptions& options);

// A grid from corners found by another detector, ordered row by row (`cols` per row), made
// right-handed; the dark parity comes from the square colours. nullopt when the colours are
// undecided.
std::optional<GrownGrid> GridFromOrderedCorners(const std::vector<Eigen::Vector2d>& pixels,
                                                int cols, int rows, const cv::Mat& smoothed);

// Angle between two undirected lines given by unit vectors [rad], in [0, pi/2].
double LineAngle(const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace pickplace::calib::internal
