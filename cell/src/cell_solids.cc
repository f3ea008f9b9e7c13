#include "pickplace/cell/cell_solids.h"

#include <fmt/format.h>

#include <cmath>

namespace pickplace::cell {
namespace {

using Eigen::Vector3d;

Eigen::Isometry3d At(const Vector3d& p_base) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = p_base;
  return t;
}

}  // namespace

std::string_view SolidKindName(SolidKind kind) {
  switch (kind) {
    case SolidKind::kTable:
      return "table";
    case SolidKind::kPlate:
      return "plate";
    case SolidKind::kBinFloor:
      return "bin floor";
    case SolidKind::kBinWall:
      return "bin wall";
    case SolidKind::kBinLabel:
      return "bin label";
    case SolidKind::kObstacle:
      return "obstacle";
  }
  return "?";
}

std::vector<CellSolid> CellSolids(const WorkCell& cell) {
  std::vector<CellSolid> solids;
  solids.push_back({"table", SolidKind::kTable, HalfSpace{Vector3d::UnitZ(), cell.table_z_mm}});

  // The plate lies under the printed face: board z from 0 (the face) to the thickness.
  const BoardPlate& plate = cell.plate;
  Eigen::Isometry3d board_T_plate = Eigen::Isometry3d::Identity();
  board_T_plate.translation() << 0.5 * (plate.min_mm + plate.max_mm), 0.5 * plate.thickness_mm;
  solids.push_back(
      {"board plate", SolidKind::kPlate,
       Box{cell.base_T_board * board_T_plate,
           Vector3d(0.5 * (plate.max_mm.x() - plate.min_mm.x()),
                    0.5 * (plate.max_mm.y() - plate.min_mm.y()), 0.5 * plate.thickness_mm)}});

  const Vector3d camera_base = cell.base_T_camera.translation();
  for (int b = 0; b < static_cast<int>(cell.bins.size()); ++b) {
    const Bin& bin = cell.bins[b];
    const Vector3d s = bin.size_mm;
    const double w = bin.wall_mm;
    const auto add = [&](const char* part, SolidKind kind, double x, double y, double z,
                         const Vector3d& size) {
      solids.push_back(
          {fmt::format("bin {} {}", bin.color, part), kind,
           Box{At(Vector3d(bin.center_mm.x() + x, bin.center_mm.y() + y, cell.table_z_mm + z)),
               0.5 * size},
           b});
    };
    add("floor", SolidKind::kBinFloor, 0, 0, 0.5 * w, Vector3d(s.x(), s.y(), w));
    add("wall +x", SolidKind::kBinWall, 0.5 * (s.x() - w), 0, 0.5 * s.z(),
        Vector3d(w, s.y(), s.z()));
    add("wall -x", SolidKind::kBinWall, -0.5 * (s.x() - w), 0, 0.5 * s.z(),
        Vector3d(w, s.y(), s.z()));
    add("wall +y", SolidKind::kBinWall, 0, 0.5 * (s.y() - w), 0.5 * s.z(),
        Vector3d(s.x() - 2 * w, w, s.z()));
    add("wall -y", SolidKind::kBinWall, 0, -0.5 * (s.y() - w), 0.5 * s.z(),
        Vector3d(s.x() - 2 * w, w, s.z()));
    // The label on the outer face whose normal points most towards the camera (in the table
    // plane).
    const Eigen::Vector2d to_camera = camera_base.head<2>() - bin.center_mm;
    const int axis = std::abs(to_camera.x()) >= std::abs(to_camera.y()) ? 0 : 1;
    const double side = to_camera[axis] >= 0.0 ? 1.0 : -1.0;
    Vector3d offset = Vector3d::Zero();
    offset[axis] = side * (0.5 * s[axis] + 0.5 * kBinLabelThicknessMm);
    offset.z() = s.z() - kBinLabelBelowRimMm - 0.5 * kBinLabelHeightMm;
    Vector3d size(0.0, 0.0, kBinLabelHeightMm);
    size[axis] = kBinLabelThicknessMm;
    size[1 - axis] = kBinLabelWidthFraction * s[1 - axis];
    add("label", SolidKind::kBinLabel, offset.x(), offset.y(), offset.z(), size);
  }

  for (const Obstacle& o : cell.obstacles) {
    switch (o.shape) {
      case ObstacleShape::kBox:
        solids.push_back({o.name, SolidKind::kObstacle, Box{o.base_T_obstacle, 0.5 * o.size_mm}});
        break;
      case ObstacleShape::kCylinder:
        solids.push_back({o.name, SolidKind::kObstacle,
                          Cylinder{o.base_T_obstacle, o.radius_mm, 0.5 * o.length_mm}});
        break;
      case ObstacleShape::kSphere:
        solids.push_back(
            {o.name, SolidKind::kObstacle, Sphere{o.base_T_obstacle.translation(), o.radius_mm}});
        break;
    }
  }
  return solids;
}

}  // namespace pickplace::cell
