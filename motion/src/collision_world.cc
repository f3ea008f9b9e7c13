#include "pickplace/motion/collision_world.h"

#include "pickplace/cell/cell_solids.h"

namespace pickplace::motion {

const char* ToString(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kTable:
      return "table";
    case ObjectKind::kFixture:
      return "fixture";
    case ObjectKind::kObstacle:
      return "obstacle";
    case ObjectKind::kBall:
      return "ball";
  }
  return "?";
}

int CollisionWorld::Add(std::string name, ObjectKind kind, Shape shape) {
  objects.push_back(CollisionObject{std::move(name), kind, std::move(shape)});
  return size() - 1;
}

int CollisionWorld::AddBall(std::string name, const Eigen::Vector3d& center_base,
                            double radius_mm) {
  return Add(std::move(name), ObjectKind::kBall, Sphere{center_base, radius_mm});
}

int CollisionWorld::Find(std::string_view name) const {
  for (int i = 0; i < size(); ++i) {
    if (objects[i].name == name) return i;
  }
  return -1;
}

CollisionWorld MakeCollisionWorld(const cell::WorkCell& cell) {
  CollisionWorld world;
  for (cell::CellSolid& solid : cell::CellSolids(cell)) {
    ObjectKind kind = ObjectKind::kFixture;
    if (solid.kind == cell::SolidKind::kTable) kind = ObjectKind::kTable;
    if (solid.kind == cell::SolidKind::kObstacle) kind = ObjectKind::kObstacle;
    world.Add(std::move(solid.name), kind, std::move(solid.shape));
  }
  return world;
}

}  // namespace pickplace::motion
