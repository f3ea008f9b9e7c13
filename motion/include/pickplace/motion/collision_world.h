// What the arm must not touch, as convex shapes in the base frame: the table, the board's plate,
// the bins, fixed obstacles (camera mast, walls) and the balls on the board. MakeCollisionWorld
// builds it from the cell's solids (cell/cell_solids.h), the same ones the twin draws; balls are
// added by whoever knows where they are.
//
//   CollisionWorld world = MakeCollisionWorld(cell);
//   const int ball = world.AddBall("ball 3 (red)", p_ball, cell.BallRadius("red"));
//   CollisionChecker checker(model, world);     // collision_checker.h
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/shape_distance.h"

namespace pickplace::motion {

enum class ObjectKind {
  kTable,     // the surface everything stands on
  kFixture,   // the board's plate, the bins
  kObstacle,  // camera mast, walls, anything else fixed
  kBall,      // a ball on the board (one may be exempt while it is picked)
};
const char* ToString(ObjectKind kind);  // "table", "fixture", "obstacle", "ball"

struct CollisionObject {
  std::string name;  // for messages, e.g. "bin red wall +x", "camera_mast"
  ObjectKind kind = ObjectKind::kObstacle;
  Shape shape;
};

struct CollisionWorld {
  std::vector<CollisionObject> objects;

  // Appends an object and returns its index.
  int Add(std::string name, ObjectKind kind, Shape shape);
  int AddBall(std::string name, const Eigen::Vector3d& center_base, double radius_mm);
  // Index of the first object called `name`, or -1.
  int Find(std::string_view name) const;
  int size() const { return static_cast<int>(objects.size()); }
};

// The cell's solids (cell::CellSolids) as a world: the table, the plate and the bins' parts as
// fixtures, the obstacles as obstacles.
CollisionWorld MakeCollisionWorld(const cell::WorkCell& cell);

}  // namespace pickplace::motion
