// Collision worlds and planning queries shared by the planning tests and benchmarks: the built-in
// lab cell as a collision world, random extra obstacles in the arm's workspace, and random
// valid configurations.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "pickplace/cell/shapes.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/testing/motion_models.h"

namespace pickplace::testing {

inline const cell::WorkCell& LabCell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}

inline motion::CollisionWorld LabWorld() { return motion::MakeCollisionWorld(LabCell()); }

// Where random obstacles go: the part of the cell the arm sweeps, above the table [mm].
struct ObstacleRegion {
  Eigen::Vector3d min{-120.0, -180.0, 10.0};
  Eigen::Vector3d max{200.0, 180.0, 260.0};
  double min_size = 10.0;  // radius or half extent [mm]
  double max_size = 30.0;
};

// Appends `count` random spheres and boxes (alternating) inside `region`.
inline void AddRandomObstacles(motion::CollisionWorld* world, int count, std::mt19937_64& rng,
                               const ObstacleRegion& region = ObstacleRegion()) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> normal;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d c =
        region.min +
        (region.max - region.min).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const auto size = [&] {
      return region.min_size + (region.max_size - region.min_size) * u(rng);
    };
    if (i % 2 == 0) {
      world->Add("extra sphere " + std::to_string(i), motion::ObjectKind::kObstacle,
                 cell::Sphere{c, size()});
    } else {
      Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
      q.normalize();
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = q.toRotationMatrix();
      pose.translation() = c;
      world->Add("extra box " + std::to_string(i), motion::ObjectKind::kObstacle,
                 cell::Box{pose, Eigen::Vector3d(size(), size(), size())});
    }
  }
}

// A uniformly random configuration within the limits that the checker accepts, or nullopt after
// `attempts` rejections (an obstacle may cover the shoulder, which no configuration avoids).
inline std::optional<motion::JointVector> RandomValidConfiguration(
    const motion::CollisionChecker& checker, std::mt19937_64& rng, int attempts = 10000) {
  for (int i = 0; i < attempts; ++i) {
    const motion::JointVector q = RandomWithinLimits(checker.robot(), rng);
    if (checker.IsValid(q)) return q;
  }
  return std::nullopt;
}

}  // namespace pickplace::testing
