#include "pickplace/vision/board_region.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>

namespace pickplace::vision {
namespace {

// Fewest corners a homography is fitted to (4 determine it; more average the noise).
constexpr int kMinHomographyCorners = 4;
// Directions around a ball's centre ray sampled for its image radius.
constexpr int kRadiusDirections = 4;
// RadiusMm's fixed-point iterations (the image radius is nearly proportional to the ball's: the
// height of its centre changes the scale by a few percent, so three steps converge to 1e-4).
constexpr int kRadiusIterations = 3;
constexpr double kRadiusStartMm = 10.0;

Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& h, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = h * p.homogeneous();
  return q.hnormalized();
}

}  // namespace

BoardRegion BoardRegion::FromWorkCell(const cell::WorkCell& cell) {
  BoardRegion region(cell.board);
  region.cell_ = CellGeometry{cell.camera, cell.base_T_camera.inverse() * cell.base_T_board};
  region.ComputeWhiteSquareCenters(cell.camera.width(), cell.camera.height());
  return region;
}

std::optional<BoardRegion> BoardRegion::FromCorners(const cell::Board& board,
                                                    const calib::CornerDetection& detection,
                                                    std::string* why) {
  if (static_cast<int>(detection.corners.size()) < kMinHomographyCorners) {
    if (why != nullptr) {
      *why = fmt::format("{} board corners detected, need at least {}", detection.corners.size(),
                         kMinHomographyCorners);
    }
    return std::nullopt;
  }
  std::vector<cv::Point2d> board_points, image_points;
  for (const calib::CornerObservation& c : detection.corners) {
    const Eigen::Vector3d p = board.CornerPoint(c.id);
    board_points.emplace_back(p.x(), p.y());
    image_points.emplace_back(c.pixel.x(), c.pixel.y());
  }
  const cv::Mat h = cv::findHomography(board_points, image_points, 0);
  if (h.empty()) {
    if (why != nullptr) *why = "the detected corners do not determine a homography (collinear?)";
    return std::nullopt;
  }
  BoardRegion region(board);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) region.image_H_board_(r, c) = h.at<double>(r, c);
  }
  region.board_H_image_ = region.image_H_board_.inverse();
  // The image size is unknown here; the white-balance sampler skips centres outside the image.
  region.ComputeWhiteSquareCenters(std::numeric_limits<int>::max(),
                                   std::numeric_limits<int>::max());
  return region;
}

bool BoardRegion::ProjectBoardPoint(const Eigen::Vector3d& p_board, Eigen::Vector2d* pixel) const {
  if (cell_) return cell_->camera.Project(cell_->camera_T_board * p_board, pixel);
  const Eigen::Vector3d q = image_H_board_ * Eigen::Vector3d(p_board.x(), p_board.y(), 1.0);
  if (!(q.z() > 0.0)) return false;
  *pixel = q.hnormalized();
  return true;
}

void BoardRegion::ComputeWhiteSquareCenters(int width_px, int height_px) {
  const double s = board_.square_mm;
  for (int r = 0; r < board_.squares_rows; ++r) {
    for (int c = 0; c < board_.squares_cols; ++c) {
      // Square (c, r) spans x in [(c - 1) s, c s]; it is black when c + r is even (board.h).
      if ((c + r) % 2 == 0) continue;
      Eigen::Vector2d px;
      if (!ProjectBoardPoint(Eigen::Vector3d((c - 0.5) * s, (r - 0.5) * s, 0.0), &px)) continue;
      if (px.x() < 0.0 || px.y() < 0.0 || px.x() > width_px - 1 || px.y() > height_px - 1) {
        continue;
      }
      white_px_.push_back(px);
    }
  }
}

std::optional<Eigen::Vector2d> BoardRegion::BallOnBoard(const Eigen::Vector2d& pixel,
                                                        double radius_mm) const {
  if (!cell_) return ApplyHomography(board_H_image_, pixel);
  Eigen::Vector3d ray;
  if (!cell_->camera.Unproject(pixel, &ray)) return std::nullopt;
  const Eigen::Isometry3d board_T_camera = cell_->camera_T_board.inverse();
  const Eigen::Vector3d origin = board_T_camera.translation();
  const Eigen::Vector3d direction = board_T_camera.linear() * ray;
  // Board z points into the board, so ball centres sit at z = -radius.
  const double t = (-radius_mm - origin.z()) / direction.z();
  if (!(t > 0.0) || !std::isfinite(t)) return std::nullopt;
  return (origin + t * direction).head<2>();
}

bool BoardRegion::IsOnBoard(const Eigen::Vector2d& pixel, double radius_mm,
                            double margin_mm) const {
  const std::optional<Eigen::Vector2d> p = BallOnBoard(pixel, radius_mm);
  if (!p) return false;
  const double s = board_.square_mm;
  return p->x() >= -s - margin_mm && p->x() <= board_.InnerCols() * s + margin_mm &&
         p->y() >= -s - margin_mm && p->y() <= board_.InnerRows() * s + margin_mm;
}

std::optional<double> BoardRegion::ExpectedRadiusPx(const Eigen::Vector2d& pixel,
                                                    double radius_mm) const {
  const std::optional<Eigen::Vector2d> p = BallOnBoard(pixel, radius_mm);
  if (!p) return std::nullopt;
  if (!cell_) {
    // Local scale of the homography: sqrt of its Jacobian's determinant [px/mm].
    const Eigen::Vector3d q = image_H_board_ * p->homogeneous();
    Eigen::Matrix<double, 2, 3> jac;
    jac.row(0) = (image_H_board_.row(0) - q.x() / q.z() * image_H_board_.row(2)) / q.z();
    jac.row(1) = (image_H_board_.row(1) - q.y() / q.z() * image_H_board_.row(2)) / q.z();
    const double det = std::abs(jac.leftCols<2>().determinant());
    return std::sqrt(det) * radius_mm;
  }
  // The silhouette is the cone from the camera centre tangent to the ball: half-angle
  // asin(r / distance) around the centre ray; average the image radius over a few directions.
  const Eigen::Vector3d center =
      cell_->camera_T_board * Eigen::Vector3d(p->x(), p->y(), -radius_mm);
  const double distance = center.norm();
  if (!(distance > radius_mm)) return std::nullopt;
  const Eigen::Vector3d u = center / distance;
  const Eigen::Vector3d e1 = u.unitOrthogonal();
  const Eigen::Vector3d e2 = u.cross(e1);
  const double half_angle = std::asin(radius_mm / distance);
  Eigen::Vector2d c_px;
  if (!cell_->camera.Project(u, &c_px)) return std::nullopt;
  double sum = 0.0;
  for (int k = 0; k < kRadiusDirections; ++k) {
    const double phi = 2.0 * M_PI * k / kRadiusDirections;
    const Eigen::Vector3d e = std::cos(phi) * e1 + std::sin(phi) * e2;
    Eigen::Vector2d edge_px;
    if (!cell_->camera.Project(std::cos(half_angle) * u + std::sin(half_angle) * e, &edge_px)) {
      return std::nullopt;
    }
    sum += (edge_px - c_px).norm();
  }
  return sum / kRadiusDirections;
}

std::optional<double> BoardRegion::RadiusMm(const Eigen::Vector2d& pixel, double radius_px) const {
  if (!(radius_px > 0.0)) return std::nullopt;
  double r = kRadiusStartMm;
  for (int i = 0; i < kRadiusIterations; ++i) {
    const std::optional<double> e = ExpectedRadiusPx(pixel, r);
    if (!e || !(*e > 0.0)) return std::nullopt;
    r *= radius_px / *e;
  }
  return r;
}

}  // namespace pickplace::vision
