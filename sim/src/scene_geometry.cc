#include "internal/scene_geometry.h"

#include <cmath>
#include <limits>

#include "pickplace/core/error.h"

namespace pickplace::sim::internal {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A ball darkens the surfaces around it (contact shadow and soft directional shadow) out to this
// many radii from its centre; culling uses that enlarged sphere.
constexpr double kBallShadowReachRadii = 3.0;
// Number of arm frames the kinematics gives (T0..T4).
constexpr size_t kArmFrames = 5;
// Bins are neutral plastic with a coloured label strip on the outer face of the wall facing the
// camera (a bin of the balls' own colour would hide them from a colour detector, in a lab as
// here). The strip spans this share of the wall's width, is this tall, sits this far below the
// rim (a grey band separates it from balls seen over the rim) and stands this far off the wall
// [mm].
constexpr double kBinLabelWidthFraction = 0.8;
constexpr double kBinLabelHeightMm = 6.0;
constexpr double kBinLabelBelowRimMm = 6.0;
constexpr double kBinLabelThicknessMm = 0.5;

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
  const calib::WorkCell& cell = scene.cell;
  const Appearance& look = scene.appearance;
  base_T_camera_ = cell.base_T_camera;
  const Eigen::Isometry3d camera_T_base = base_T_camera_.inverse();
  camera_T_board_ = camera_T_base * scene.base_T_board;
  board_T_camera_ = camera_T_board_.inverse();

  // The plate: a box under the printed face (board z runs into the board).
  const calib::BoardPlate& plate = cell.plate;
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
    p.bound = BoundingSphere(plate_box_);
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
    p.albedo = BallAlbedo(look, ball.color);
    p.bound = spheres_.back();
    p.occlusion_bound = {spheres_.back().center, kBallShadowReachRadii * ball.radius_mm};
    Add(p);
  }

  auto add_box = [&](const Eigen::Isometry3d& base_T_box, const Eigen::Vector3d& size,
                     Surface surface, const Eigen::Vector3d& albedo) {
    boxes_.push_back({camera_T_base * base_T_box, 0.5 * size});
    Primitive p;
    p.kind = Primitive::Kind::kBox;
    p.surface = surface;
    p.shape = static_cast<int>(boxes_.size()) - 1;
    p.albedo = albedo;
    p.bound = BoundingSphere(boxes_.back());
    p.occlusion_bound = p.bound;
    Add(p);
  };
  auto add_capsule = [&](const Capsule& base_capsule, Surface surface,
                         const Eigen::Vector3d& albedo) {
    capsules_.push_back(
        {camera_T_base * base_capsule.a, camera_T_base * base_capsule.b, base_capsule.radius});
    Primitive p;
    p.kind = Primitive::Kind::kCapsule;
    p.surface = surface;
    p.shape = static_cast<int>(capsules_.size()) - 1;
    p.albedo = albedo;
    p.bound = BoundingSphere(capsules_.back());
    p.occlusion_bound = p.bound;
    Add(p);
  };
  auto add_cylinder = [&](const Cylinder& base_cylinder, Surface surface,
                          const Eigen::Vector3d& albedo) {
    cylinders_.push_back(
        {camera_T_base * base_cylinder.a, camera_T_base * base_cylinder.b, base_cylinder.radius});
    Primitive p;
    p.kind = Primitive::Kind::kCylinder;
    p.surface = surface;
    p.shape = static_cast<int>(cylinders_.size()) - 1;
    p.albedo = albedo;
    p.bound = BoundingSphere(cylinders_.back());
    p.occlusion_bound = p.bound;
    Add(p);
  };

  // Bins: a floor and four walls standing on the table, and the label strip.
  const Eigen::Vector3d camera_base = base_T_camera_.translation();
  for (const calib::Bin& bin : cell.bins) {
    const Eigen::Vector3d albedo = look.bin;
    const double z0 = cell.table_z_mm;
    const Eigen::Vector3d s = bin.size_mm;
    const double w = bin.wall_mm;
    auto at = [&](double x, double y, double z) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() << bin.center_mm.x() + x, bin.center_mm.y() + y, z0 + z;
      return t;
    };
    add_box(at(0, 0, 0.5 * w), {s.x(), s.y(), w}, Surface::kBin, albedo);
    add_box(at(0.5 * (s.x() - w), 0, 0.5 * s.z()), {w, s.y(), s.z()}, Surface::kBin, albedo);
    add_box(at(-0.5 * (s.x() - w), 0, 0.5 * s.z()), {w, s.y(), s.z()}, Surface::kBin, albedo);
    add_box(at(0, 0.5 * (s.y() - w), 0.5 * s.z()), {s.x() - 2 * w, w, s.z()}, Surface::kBin,
            albedo);
    add_box(at(0, -0.5 * (s.y() - w), 0.5 * s.z()), {s.x() - 2 * w, w, s.z()}, Surface::kBin,
            albedo);
    if (const auto it = look.balls.find(bin.color); it != look.balls.end()) {
      // The outer face whose normal points most towards the camera (in the table plane).
      const Eigen::Vector2d to_camera = camera_base.head<2>() - bin.center_mm;
      const bool along_x = std::abs(to_camera.x()) >= std::abs(to_camera.y());
      const int axis = along_x ? 0 : 1;
      const double side = to_camera[axis] >= 0.0 ? 1.0 : -1.0;
      Eigen::Vector3d offset = Eigen::Vector3d::Zero();
      offset[axis] = side * (0.5 * s[axis] + 0.5 * kBinLabelThicknessMm);
      offset.z() = s.z() - kBinLabelBelowRimMm - 0.5 * kBinLabelHeightMm;
      Eigen::Vector3d size(0.0, 0.0, kBinLabelHeightMm);
      size[axis] = kBinLabelThicknessMm;
      size[1 - axis] = kBinLabelWidthFraction * s[1 - axis];
      add_box(at(offset.x(), offset.y(), offset.z()), size, Surface::kBin, it->second);
    }
  }

  for (const calib::Obstacle& obstacle : cell.obstacles) {
    switch (obstacle.shape) {
      case calib::ObstacleShape::kBox:
        add_box(obstacle.base_T_obstacle, obstacle.size_mm, Surface::kObstacle, look.obstacle);
        break;
      case calib::ObstacleShape::kCylinder: {
        const Eigen::Vector3d half_axis =
            obstacle.base_T_obstacle.linear().col(2) * (0.5 * obstacle.length_mm);
        const Eigen::Vector3d c = obstacle.base_T_obstacle.translation();
        add_cylinder({c - half_axis, c + half_axis, obstacle.radius_mm}, Surface::kObstacle,
                     look.obstacle);
        break;
      }
      case calib::ObstacleShape::kSphere: {
        spheres_.push_back(
            {camera_T_base * obstacle.base_T_obstacle.translation(), obstacle.radius_mm});
        Primitive p;
        p.kind = Primitive::Kind::kSphere;
        p.surface = Surface::kObstacle;
        p.shape = static_cast<int>(spheres_.size()) - 1;
        p.albedo = look.obstacle;
        p.bound = spheres_.back();
        p.occlusion_bound = p.bound;
        Add(p);
        break;
      }
    }
  }

  // The arm, when posed: column, links, gripper housing and jaws.
  if (!scene.arm_frames.empty()) {
    if (scene.arm_frames.size() != kArmFrames) {
      throw Error("scene: arm_frames must hold T0..T4 (5 frames), got " +
                  std::to_string(scene.arm_frames.size()));
    }
    const ArmShape& arm = scene.arm;
    const auto& f = scene.arm_frames;
    Eigen::Vector3d column_bottom = f[0].translation();
    column_bottom.z() = std::min(column_bottom.z(), cell.table_z_mm);
    add_cylinder({column_bottom, f[2].translation(), arm.column_radius_mm}, Surface::kArm,
                 look.arm);
    add_capsule({f[2].translation(), f[3].translation(), arm.link_radius_mm}, Surface::kArm,
                look.arm);
    // The forearm ends in the gripper housing, behind the tool point where a ball is held.
    Eigen::Isometry3d tool_T_housing = Eigen::Isometry3d::Identity();
    tool_T_housing.translation() << arm.housing_offset_mm, 0, 0;
    add_capsule({f[3].translation(), (f[4] * tool_T_housing).translation(), arm.link_radius_mm},
                Surface::kArm, look.arm);
    add_box(f[4] * tool_T_housing, arm.housing_size_mm, Surface::kArm, look.arm);
    for (double side : {-1.0, 1.0}) {
      Eigen::Isometry3d tool_T_jaw = Eigen::Isometry3d::Identity();
      tool_T_jaw.translation() << 0, 0, side * 0.5 * (arm.jaw_gap_mm + arm.jaw_size_mm.z());
      add_box(f[4] * tool_T_jaw, arm.jaw_size_mm, Surface::kArm, look.arm);
    }
  }
}

bool SceneGeometry::HitPlate(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  RayHit h;
  if (!IntersectBox(ray, plate_box_, t_min, t_max, &h)) return false;
  const Eigen::Vector3d p_board = board_T_camera_ * ray.At(h.t);
  const calib::BoardPlate& plate = scene_->cell.plate;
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
  const calib::Board& board = scene_->cell.board;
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
