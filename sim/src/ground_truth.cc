#include "pickplace/sim/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "internal/scene_geometry.h"

namespace pickplace::sim {
namespace {

using internal::SceneGeometry;
using internal::SurfaceHit;

// Farther than anything in the cell [mm].
constexpr double kFarMm = 1e9;
// Grid samples per ball for its visible fraction at most (a ball of 600 px radius at 0.5 px).
constexpr int64_t kMaxCoverageSamples = 4'000'000;

// True when nothing lies between the camera centre and p_camera.
bool Unobstructed(const SceneGeometry& geometry, const Eigen::Vector3d& p_camera,
                  double epsilon_mm) {
  const double distance = p_camera.norm();
  const Ray ray{Eigen::Vector3d::Zero(), p_camera / distance};
  SurfaceHit hit;
  return !geometry.FirstHit(ray, 0.0, distance - epsilon_mm, &hit);
}

datasets::CornerTruth CornerAt(const Scene& scene, const SceneGeometry& geometry,
                               const datasets::TrueLens& lens, const TruthOptions& options,
                               bool printed_side_seen, int index) {
  const cell::Board& board = scene.cell.board;
  const Eigen::Isometry3d& camera_T_board = geometry.camera_T_board();
  datasets::CornerTruth c;
  const Eigen::Vector3d p_board = board.CornerPoint(index);
  const Eigen::Vector3d p_camera = camera_T_board * p_board;
  if (!lens.Project(p_camera, &c.pixel)) return c;
  c.in_image = lens.IsInImage(c.pixel);
  if (!c.in_image || !printed_side_seen || !lens.IsInImage(c.pixel, options.corner_border_px)) {
    return c;
  }
  if (!Unobstructed(geometry, p_camera, options.occlusion_epsilon_mm)) return c;
  const double ring = options.corner_clearance_squares * board.square_mm;
  for (int k = 0; k < options.corner_clearance_samples; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / options.corner_clearance_samples;
    const Eigen::Vector3d q =
        camera_T_board * (p_board + ring * Eigen::Vector3d(std::cos(phi), std::sin(phi), 0.0));
    if (!Unobstructed(geometry, q, options.occlusion_epsilon_mm)) return c;
  }
  c.visible = true;
  return c;
}

datasets::BallTruth BallAt(const Scene& scene, const SceneGeometry& geometry,
                           const datasets::TrueLens& lens, const TruthOptions& options,
                           int ball_index) {
  const Ball& ball = scene.balls[ball_index];
  datasets::BallTruth t;
  t.color = ball.color;
  t.radius_mm = ball.radius_mm;
  t.p_base = ball.p_base;
  t.in_gripper = ball.in_gripper;
  const Eigen::Vector3d p_board = scene.base_T_board.inverse() * ball.p_base;
  const cell::Board& board = scene.cell.board;
  const double s = board.square_mm;
  t.on_board = !ball.in_gripper && p_board.x() >= -s && p_board.x() <= board.InnerCols() * s &&
               p_board.y() >= -s && p_board.y() <= board.InnerRows() * s;

  const Eigen::Vector3d c = geometry.base_T_camera().inverse() * ball.p_base;
  const double d = c.norm();
  if (!lens.Project(c, &t.center_px) || d <= ball.radius_mm) {
    t.silhouette_px = t.visible_silhouette_px = t.center_px;
    return t;
  }
  // The silhouette is the image of the cone of rays tangent to the sphere.
  const Eigen::Vector3d axis = c / d;
  const double sin_a = ball.radius_mm / d;
  const double cos_a = std::sqrt(1.0 - sin_a * sin_a);
  const Eigen::Vector3d e1 = axis.unitOrthogonal();
  const Eigen::Vector3d e2 = axis.cross(e1);
  std::vector<Eigen::Vector2d> outline;
  outline.reserve(options.silhouette_points);
  for (int k = 0; k < options.silhouette_points; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / options.silhouette_points;
    const Eigen::Vector3d ray = cos_a * axis + sin_a * (std::cos(phi) * e1 + std::sin(phi) * e2);
    Eigen::Vector2d px;
    if (!lens.Project(ray, &px)) {
      // Outside the lens's field: no silhouette to speak of.
      t.silhouette_px = t.visible_silhouette_px = t.center_px;
      return t;
    }
    outline.push_back(px);
  }
  // Area centroid of the outline polygon (shoelace formula).
  double area2 = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  Eigen::Vector2d lo = outline[0], hi = outline[0];
  for (size_t k = 0; k < outline.size(); ++k) {
    const Eigen::Vector2d& a = outline[k];
    const Eigen::Vector2d& b = outline[(k + 1) % outline.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area2 += cross;
    moment += cross * (a + b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(a);
  }
  t.silhouette_px = moment / (3.0 * area2);
  t.visible_silhouette_px = t.silhouette_px;

  // Visible fraction: grid samples inside the silhouette that are in the image and see this ball
  // first.
  const int ball_primitive = [&] {
    for (int i = 0; i < static_cast<int>(geometry.primitives().size()); ++i) {
      if (geometry.primitives()[i].ball == ball_index) return i;
    }
    return -1;
  }();
  // Only what can lie inside the ball's cone of rays can hide it.
  std::vector<int> candidates;
  for (int i = 0; i < static_cast<int>(geometry.primitives().size()); ++i) {
    const Sphere& bound = geometry.primitives()[i].bound;
    const double dist = bound.center.norm();
    if (!std::isfinite(bound.radius) || dist <= bound.radius) {
      candidates.push_back(i);
      continue;
    }
    const double angle = std::acos(std::clamp(axis.dot(bound.center) / dist, -1.0, 1.0));
    if (angle <= std::asin(sin_a) + std::asin(bound.radius / dist)) candidates.push_back(i);
  }
  // The visible part's centroid is the mean of the seen samples (midpoint rule on the grid).
  int inside = 0, seen = 0;
  Eigen::Vector2d seen_sum = Eigen::Vector2d::Zero();
  // A silhouette larger than the image (a ball at the lens, an extreme lens) is sampled more
  // coarsely rather than without bound.
  const double area_px2 = std::max(0.0, (hi - lo).x()) * std::max(0.0, (hi - lo).y());
  const double step = std::max(options.coverage_step_px,
                               std::sqrt(area_px2 / static_cast<double>(kMaxCoverageSamples)));
  for (double y = lo.y() + 0.5 * step; y < hi.y(); y += step) {
    for (double x = lo.x() + 0.5 * step; x < hi.x(); x += step) {
      Eigen::Vector3d ray;
      if (!lens.Unproject({x, y}, &ray) || ray.dot(axis) < cos_a) continue;
      ++inside;
      if (!lens.IsInImage({x, y})) continue;
      SurfaceHit hit;
      if (geometry.FirstHit({Eigen::Vector3d::Zero(), ray}, 0.0, kFarMm, candidates, &hit) &&
          hit.primitive == ball_primitive) {
        ++seen;
        seen_sum += Eigen::Vector2d(x, y);
      }
    }
  }
  t.visible_fraction = inside > 0 ? static_cast<double>(seen) / inside : 0.0;
  if (seen > 0) t.visible_silhouette_px = seen_sum / seen;
  return t;
}

}  // namespace

datasets::ImageTruth ComputeTruth(const Scene& scene, const datasets::TrueLens& lens,
                                  const TruthOptions& options) {
  const SceneGeometry geometry(scene);
  datasets::ImageTruth truth;
  truth.base_T_board = scene.base_T_board;
  truth.camera_T_board = geometry.camera_T_board();
  truth.joint_angles = scene.joint_angles;
  truth.light_level = scene.lighting.level;
  truth.tint_rgb = scene.lighting.tint_rgb;
  // The printed face is seen when the camera lies on the board's -z side (z runs into the board).
  const bool printed_side_seen = truth.camera_T_board.inverse().translation().z() < 0.0;
  const int n = scene.cell.board.NumInnerCorners();
  truth.corners.reserve(n);
  for (int i = 0; i < n; ++i) {
    truth.corners.push_back(CornerAt(scene, geometry, lens, options, printed_side_seen, i));
  }
  for (int i = 0; i < static_cast<int>(scene.balls.size()); ++i) {
    truth.balls.push_back(BallAt(scene, geometry, lens, options, i));
  }
  return truth;
}

}  // namespace pickplace::sim
