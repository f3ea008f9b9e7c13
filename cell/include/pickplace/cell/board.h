// The checkerboard: its geometry in the board frame, and the "7x10@25mm" command-line form.
//
// Board frame (used by every part of the project, the twin and the dataset files):
//   - origin at the first inner corner (index col 0, row 0) of the full board,
//   - x along the board's columns (its long side for 7x10), y along its rows, z = x cross y (into
//     the board when the printed face is seen from the front), units mm.
//   - inner corner (col, row) sits at (col * square_mm, row * square_mm, 0);
//     col in [0, squares_cols - 2], row in [0, squares_rows - 2].
//   - square (c, r), c in [0, squares_cols), r in [0, squares_rows), spans
//     x in [(c - 1) s, c s] and y in [(r - 1) s, r s]; square (0, 0) is black, and square (c, r)
//     is black exactly when c + r is even.
//   - the white margin surrounds the squares by margin_mm on every side.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

namespace pickplace::cell {

struct Board {
  // Bounds on a board: a grid needs 2x2 inner corners; past 100 squares on a side no camera of
  // the project's resolution sees a square (and detection time grows with the count); squares
  // and margins beyond a metre are a unit mistake.
  static constexpr int kMinSquares = 3;
  static constexpr int kMaxSquares = 100;
  static constexpr double kMaxSquareMm = 1000.0;
  static constexpr double kMaxMarginMm = 1000.0;

  int squares_rows = 7;     // squares along board y
  int squares_cols = 10;    // squares along board x
  double square_mm = 25.0;  // side of one square [mm]
  double margin_mm = 20.0;  // white border around the squares [mm]

  int InnerRows() const { return squares_rows - 1; }
  int InnerCols() const { return squares_cols - 1; }
  int NumInnerCorners() const { return InnerRows() * InnerCols(); }
  // Row-major index of inner corner (col, row): row * InnerCols() + col.
  int CornerIndex(int col, int row) const { return row * InnerCols() + col; }
  int CornerCol(int index) const { return index % InnerCols(); }
  int CornerRow(int index) const { return index / InnerCols(); }
  // Position of inner corner (col, row) in the board frame [mm].
  Eigen::Vector3d CornerPoint(int col, int row) const {
    return {col * square_mm, row * square_mm, 0.0};
  }
  Eigen::Vector3d CornerPoint(int index) const {
    return CornerPoint(CornerCol(index), CornerRow(index));
  }
  // True when the square containing board-frame point (x_mm, y_mm) is black; false for white
  // squares and the margin.
  bool IsBlackAt(double x_mm, double y_mm) const;
  // Outer extent of the printed board including the margin, in board-frame x and y [mm].
  Eigen::Vector2d MinCorner() const;
  Eigen::Vector2d MaxCorner() const;

  // Throws pickplace::Error (prefixed by `source`) unless the board has 3 to 100 squares on each
  // side, a square size in (0, 1000] mm and a margin in [0, 1000] mm.
  void Validate(std::string_view source) const;
  // "7x10@25mm" (rows x cols @ square size); an optional "+20mm" margin suffix.
  std::string ToString() const;
  // Parses the form above; throws pickplace::Error quoting `text` when malformed.
  static Board Parse(std::string_view text);
};

}  // namespace pickplace::cell
