// The scene as the renderer and the ground truth see it: every surface as an exact primitive in
// the camera frame, with its material, and a nearest-hit query. Built once per image.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "pickplace/sim/ray_geometry.h"
#include "pickplace/sim/scene.h"

namespace pickplace::sim::internal {

enum class Surface : uint8_t { kTable, kPlate, kBall, kArm, kBin, kObstacle };

// Regions of the plate's surface; a pixel whose neighbours see another region is supersampled.
enum PlateRegion : int { kPaper = 0, kInk = 1, kBarePlate = 2, kPlateSide = 3 };
inline constexpr int kRegionsPerPrimitive = 4;

struct Primitive {
  enum class Kind : uint8_t { kSphere, kCapsule, kCylinder, kBox, kPlate, kTable };
  Kind kind = Kind::kSphere;
  Surface surface = Surface::kObstacle;
  int shape = 0;  // index into the geometry's array for `kind`
  int ball = -1;  // index into Scene::balls for balls
  Eigen::Vector3d albedo = Eigen::Vector3d::Ones();
  Sphere bound;            // for culling (infinite planes use radius = +inf)
  Sphere occlusion_bound;  // region where this primitive darkens others (balls: contact shadow)
};

struct SurfaceHit {
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // camera frame, outward
  int primitive = -1;
  int region = 0;
  Eigen::Vector2d board_xy = Eigen::Vector2d::Zero();  // plate hits: board-frame x, y [mm]
  int Key() const { return primitive * kRegionsPerPrimitive + region; }
};

class SceneGeometry {
 public:
  explicit SceneGeometry(const Scene& scene);

  // Nearest surface in (t_min, t_max) among `candidates` (indices into primitives()).
  bool FirstHit(const Ray& ray, double t_min, double t_max, std::span<const int> candidates,
                SurfaceHit* hit) const;
  // Nearest surface among all primitives.
  bool FirstHit(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;

  const std::vector<Primitive>& primitives() const { return primitives_; }
  const std::vector<int>& all() const { return all_; }
  const std::vector<Sphere>& spheres() const { return spheres_; }
  const Eigen::Isometry3d& base_T_camera() const { return base_T_camera_; }
  const Eigen::Isometry3d& camera_T_board() const { return camera_T_board_; }
  const Scene& scene() const { return *scene_; }

 private:
  int Add(Primitive p);
  // Adds a solid given in the base frame.
  void AddSolid(const cell::Shape& base_shape, const Eigen::Isometry3d& camera_T_base,
                Surface surface, const Eigen::Vector3d& albedo);
  bool HitPlate(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;

  const Scene* scene_;
  Eigen::Isometry3d base_T_camera_;
  Eigen::Isometry3d camera_T_board_;
  Eigen::Isometry3d board_T_camera_;
  Box plate_box_;                 // camera frame
  Eigen::Vector3d table_normal_;  // camera frame, pointing up (toward the camera)
  double table_offset_ = 0.0;
  std::vector<Sphere> spheres_;
  std::vector<Capsule> capsules_;
  std::vector<Cylinder> cylinders_;
  std::vector<Box> boxes_;
  std::vector<Primitive> primitives_;
  std::vector<int> all_;
};

}  // namespace pickplace::sim::internal
