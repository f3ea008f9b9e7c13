#include "internal/scene_geometry.h"

#include <cmath>
#include <limits>

#include "pickplace/cell/cell_solids.h"
#include "pickplace/core/error.h"

namespace pickplace::sim::internal {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A ball darkens the surfaces around it (contact shadow and soft directional shadow) out to this
// many radii from its centre; culling uses that enlarged sphere.
constexpr double kBallShadowReachRadii = 3.0;
Eigen::Vector3d BallAlbedo(const Appearance& appearance, const std::string& color) {
  const auto it = appearance.balls.find(color);
  if (it == appearance.balls.end()) {
    std::string known;
    for (const auto& [name, rgb] : appearance.balls) known += (known.empty() ? "" : ", ") + name;
    throw Error("scene: ball colour '" + color + "' has no appearance (known: " + known + ")");
  }
  return it->second;
}

}  // namespace

int SceneGeometry::Add(Primitive p) {
  primitives_.push_back(p);
  all_.push_back(static_cast<int>(primitives_.size()) - 1);
  return all_.back();
}

SceneGeometry::SceneGeometry(const Scene& scene) : scene_(&scene) {
  const cell::WorkCell& cell = scene.cell;
  const Appearance& look = scene.appearance;
  base_T_camera_ = cell.base_T_camera;
  const Eigen::Isometry3d camera_T_base = base_T_camera_.inverse();
  camera_T_board_ = camera_T_base * scene.base_T_board;
  board_T_camera_ = camera_T_board_.inverse();

  // The plate: a box under the printed face (board z runs into the board).
  const cell::BoardPlate& plate = cell.plate;
  const Eigen::Vector2d plate_center = 0.5 * (plate.min_mm + plate.max_mm);
  Eigen::Isometry3d board_T_box = Eigen::Isometry3d::Identity();
  board_T_box.translation() << plate_center.x(), plate_center.y(), 0.5 * plate.thickness_mm;
  plate_box_.frame_T_box = camera_T_board_ * board_T_box;
  plate_box_.half_size << 0.5 * (plate.max_mm - plate.min_mm), 0.5 * plate.thickness_mm;
  {
    Primitive p;
    p.kind = Primitive::Kind::kPlate;
    p.surface = Surface::kPlate;
    p.albedo = look.plate;
    p.bound = cell::BoundingSphere(plate_box_);
    p.occlusion_bound = p.bound;
    Add(p);
  }
  // The table: the plane z = table_z_mm of the base frame, seen from above.
  table_normal_ = camera_T_base.linear() * Eigen::Vector3d::UnitZ();
  table_offset_ = table_normal_.dot(camera_T_base * Eigen::Vector3d(0, 0, cell.table_z_mm));
  {
    Primitive p;
    p.kind = Primitive::Kind::kTable;
    p.surface = Surface::kTable;
    p.bound = {Eigen::Vector3d::Zero(), kInfinity};
    p.occlusion_bound = p.bound;
    Add(p);
  }

  for (size_t i = 0; i < scene.balls.size(); ++i) {
    const Ball& ball = scene.balls[i];
    spheres_.push_back({camera_T_base * ball.p_base, ball.radius_mm});
    Primitive p;
    p.kind = Primitive::Kind::kSphere;
    p.surface = Surface::kBall;
    p.shape = static_cast<int>(spheres_.size()) - 1;
    p.ball = static_cast<int>(i);
    p.albedo = ball.reflectance_rgb ? *ball.reflectance_rgb : BallAlbedo(look, ball.color);
    p.bound = spheres_.back();
    p.occlusion_bound = {spheres_.back().center, kBallShadowReachRadii * ball.radius_mm};
    Add(p);
  }

  // The cell's solids as the planner sees them (cell/cell_solids.h); the plate and the table were
  // added above with their own surfaces.
  for (const cell::CellSolid& solid : cell::CellSolids(cell)) {
    switch (solid.kind) {
      case cell::SolidKind::kTable:
      case cell::SolidKind::kPlate:
        break;
      case cell::SolidKind::kBinFloor:
      case cell::SolidKind::kBinWall:
        AddSolid(solid.shape, camera_T_base, Surface::kBin, look.bin);
        break;
      case cell::SolidKind::kBinLabel: {
        const auto it = look.balls.find(cell.bins[solid.bin].color);
        AddSolid(solid.shape, camera_T_base, Surface::kBin,
                 it != look.balls.end() ? it->second : look.bin);
        break;
      }
      case cell::SolidKind::kObstacle:
        AddSolid(solid.shape, camera_T_base, Surface::kObstacle, look.obstacle);
        break;
    }
  }

  for (const Distractor& d : scene.distractors) {
    AddSolid(cell::Shape(d.box), camera_T_base, Surface::kObstacle, d.reflectance_rgb);
  }

  // The arm, when posed: the bodies the planner checks (the held ball is one of scene.balls).
  if (scene.arm) {
    const motion::PosedArm& arm = *scene.arm;
    for (const cell::Shape& body : {cell::Shape(arm.column), cell::Shape(arm.upper_arm),
                                    cell::Shape(arm.forearm), cell::Shape(arm.gripper)}) {
      AddSolid(body, camera_T_base, Surface::kArm, look.arm);
    }
  }
}

void SceneGeometry::AddSolid(const cell::Shape& base_shape, const Eigen::Isometry3d& camera_T_base,
                             Surface surface, const Eigen::Vector3d& albedo) {
  const cell::Shape shape = cell::Transformed(camera_T_base, base_shape);
  Primitive p;
  p.surface = surface;
  p.albedo = albedo;
  p.bound = cell::BoundingSphere(shape);
  p.occlusion_bound = p.bound;
  if (const auto* sphere = std::get_if<cell::Sphere>(&shape)) {
    p.kind = Primitive::Kind::kSphere;
    spheres_.push_back(*sphere);
    p.shape = static_cast<int>(spheres_.size()) - 1;
  } else if (const auto* capsule = std::get_if<cell::Capsule>(&shape)) {
    p.kind = Primitive::Kind::kCapsule;
    capsules_.push_back(*capsule);
    p.shape = static_cast<int>(capsules_.size()) - 1;
  } else if (const auto* cylinder = std::get_if<cell::Cylinder>(&shape)) {
    p.kind = Primitive::Kind::kCylinder;
    cylinders_.push_back(*cylinder);
    p.shape = static_cast<int>(cylinders_.size()) - 1;
  } else if (const auto* box = std::get_if<cell::Box>(&shape)) {
    p.kind = Primitive::Kind::kBox;
    boxes_.push_back(*box);
    p.shape = static_cast<int>(boxes_.size()) - 1;
  } else {
    throw Error("scene: a half-space can only be the table");
  }
  Add(p);
}

bool SceneGeometry::HitPlate(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  RayHit h;
  if (!IntersectBox(ray, plate_box_, t_min, t_max, &h)) return false;
  const Eigen::Vector3d p_board = board_T_camera_ * ray.At(h.t);
  const cell::BoardPlate& plate = scene_->cell.plate;
  // Rounded corners: outside the quarter circles the plate is not there.
  const double r = plate.corner_radius_mm;
  const double dx =
      std::max({plate.min_mm.x() + r - p_board.x(), p_board.x() - plate.max_mm.x() + r, 0.0});
  const double dy =
      std::max({plate.min_mm.y() + r - p_board.y(), p_board.y() - plate.max_mm.y() + r, 0.0});
  if (dx * dx + dy * dy > r * r) return false;
  hit->t = h.t;
  hit->normal = h.normal;
  hit->board_xy = p_board.head<2>();
  const bool printed_face =
      p_board.z() < 0.5 * plate.thickness_mm && (board_T_camera_.linear() * h.normal).z() < -0.5;
  if (!printed_face) {
    hit->region = kPlateSide;
    return true;
  }
  const cell::Board& board = scene_->cell.board;
  const Eigen::Vector2d lo = board.MinCorner();
  const Eigen::Vector2d hi = board.MaxCorner();
  const bool on_paper = p_board.x() >= lo.x() && p_board.x() <= hi.x() && p_board.y() >= lo.y() &&
                        p_board.y() <= hi.y();
  if (!on_paper) {
    hit->region = kBarePlate;
  } else {
    hit->region = board.IsBlackAt(p_board.x(), p_board.y()) ? kInk : kPaper;
  }
  return true;
}

bool SceneGeometry::FirstHit(const Ray& ray, double t_min, double t_max,
                             std::span<const int> candidates, SurfaceHit* hit) const {
  double best = t_max;
  bool found = false;
  RayHit h;
  for (const int index : candidates) {
    const Primitive& p = primitives_[index];
    bool got = false;
    switch (p.kind) {
      case Primitive::Kind::kSphere:
        got = IntersectSphere(ray, spheres_[p.shape], t_min, best, &h);
        break;
      case Primitive::Kind::kCapsule:
        got = IntersectCapsule(ray, capsules_[p.shape], t_min, best, &h);
        break;
      case Primitive::Kind::kCylinder:
        got = IntersectCylinder(ray, cylinders_[p.shape], t_min, best, &h);
        break;
      case Primitive::Kind::kBox:
        got = IntersectBox(ray, boxes_[p.shape], t_min, best, &h);
        break;
      case Primitive::Kind::kPlate: {
        SurfaceHit plate_hit;
        if (HitPlate(ray, t_min, best, &plate_hit)) {
          best = plate_hit.t;
          *hit = plate_hit;
          hit->primitive = index;
          found = true;
        }
        continue;
      }
      case Primitive::Kind::kTable: {
        // Only the top face, seen from above.
        if (table_normal_.dot(ray.direction) < 0.0 &&
            IntersectPlane(ray, table_normal_, table_offset_, t_min, best, &h)) {
          got = true;
        }
        break;
      }
    }
    if (got) {
      best = h.t;
      hit->t = h.t;
      hit->normal = h.normal;
      hit->primitive = index;
      hit->region = 0;
      found = true;
    }
  }
  return found;
}

bool SceneGeometry::FirstHit(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  return FirstHit(ray, t_min, t_max, all_, hit);
}

}  // namespace pickplace::sim::internal
