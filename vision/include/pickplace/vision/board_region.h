// Where the board is in the image: which detected balls lie on the board (still to be sorted)
// and which lie off it (already sorted), how large a ball should appear at a pixel, and where the
// board's white squares are (the white-balance reference).
//
// Two sources:
//   - a work cell (its camera and base_T_camera, base_T_board): exact. A ball's image centre is
//     cast as a ray onto the plane of ball centres (radius above the board) to get its board
//     position; the expected radius comes from projecting the ball there.
//   - a checkerboard detection in the same image: a homography from the board plane to the image
//     fitted to the detected corners. It ignores lens distortion and the ball's height, which the
//     margin in BallDetectorOptions absorbs (sorted balls lie in bins beyond the plate, far off).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/board.h"
#include "pickplace/cell/work_cell.h"

namespace pickplace::vision {

class BoardRegion {
 public:
  // From the work cell; the camera must have the image's size.
  static BoardRegion FromWorkCell(const cell::WorkCell& cell);
  // From detected corners (at least 4, not all on a line); nullopt with *why otherwise.
  static std::optional<BoardRegion> FromCorners(const cell::Board& board,
                                                const calib::CornerDetection& detection,
                                                std::string* why);

  // Board-frame (x, y) of the centre of a ball of radius `radius_mm` resting on the board whose
  // image centre is `pixel`; nullopt when the pixel has no ray or the ray misses the plane.
  std::optional<Eigen::Vector2d> BallOnBoard(const Eigen::Vector2d& pixel, double radius_mm) const;
  // True when that board position lies over the board's squares grown by `margin_mm`.
  bool IsOnBoard(const Eigen::Vector2d& pixel, double radius_mm, double margin_mm) const;
  // Expected image radius of a ball resting on the board with its centre seen at `pixel` [px];
  // nullopt when unknown there.
  std::optional<double> ExpectedRadiusPx(const Eigen::Vector2d& pixel, double radius_mm) const;
  // Radius of a ball resting on the board, seen at `pixel` with image radius `radius_px` [mm]
  // (the radius whose ExpectedRadiusPx is radius_px); nullopt when unknown there.
  std::optional<double> RadiusMm(const Eigen::Vector2d& pixel, double radius_px) const;
  // Image positions of the centres of the board's white squares that are in the image (some may
  // be covered by balls or the arm; the white balance rejects those) [px].
  const std::vector<Eigen::Vector2d>& white_square_centers_px() const { return white_px_; }
  const cell::Board& board() const { return board_; }
  bool from_work_cell() const { return cell_.has_value(); }

 private:
  explicit BoardRegion(cell::Board board) : board_(board) {}
  // Image of board-frame point (x, y, z); false when it does not project.
  bool ProjectBoardPoint(const Eigen::Vector3d& p_board, Eigen::Vector2d* pixel) const;
  void ComputeWhiteSquareCenters(int width_px, int height_px);

  cell::Board board_;
  // Exact geometry (from a work cell).
  struct CellGeometry {
    camera::Camera camera;
    Eigen::Isometry3d camera_T_board;
  };
  std::optional<CellGeometry> cell_;
  // Approximate geometry (from corners): image ~ image_H_board * (x, y, 1).
  Eigen::Matrix3d image_H_board_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d board_H_image_ = Eigen::Matrix3d::Identity();
  std::vector<Eigen::Vector2d> white_px_;
};

}  // namespace pickplace::vision
