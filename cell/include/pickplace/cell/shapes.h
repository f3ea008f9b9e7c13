// The project's one vocabulary of solids: spheres, capsules, oriented boxes, cylinders and
// half-spaces. The work cell is expanded into them (cell_solids.h), the arm's bodies are posed as
// them (arm_bodies.h); the planner measures distances between them (motion/shape_distance.h) and
// the renderer intersects rays with them (sim/ray_geometry.h).
//
//   const Capsule forearm{p_elbow, p_wrist, 17.0};
//   const Box bin_wall{base_T_wall, Eigen::Vector3d(27.5, 1.5, 15.0)};
//
// A shape is expressed in one frame, named "frame" in its fields: the robot's base frame
// everywhere except inside the renderer, which moves the scene into the camera frame
// (Transformed()).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <variant>

namespace pickplace::cell {

struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // [mm]
  double radius = 0.0;                               // [mm], >= 0 (0: a point)
};

// All points within `radius` of the segment a-b.
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // [mm]
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // [mm]
  double radius = 0.0;                          // [mm], >= 0 (0: a segment)
};

// An oriented box centred on frame_T_box's origin.
struct Box {
  Eigen::Isometry3d frame_T_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // half extents along the box's x, y, z [mm]
};

// A solid cylinder with flat caps centred on frame_T_cylinder's origin, its axis along that
// frame's z.
struct Cylinder {
  Eigen::Isometry3d frame_T_cylinder = Eigen::Isometry3d::Identity();
  double radius = 0.0;       // [mm]
  double half_length = 0.0;  // half the length along the axis [mm]

  // The centres of the two caps [mm].
  Eigen::Vector3d EndA() const {
    return frame_T_cylinder.translation() - half_length * frame_T_cylinder.linear().col(2);
  }
  Eigen::Vector3d EndB() const {
    return frame_T_cylinder.translation() + half_length * frame_T_cylinder.linear().col(2);
  }
  // The cylinder with its axis from `a` to `b` (a != b).
  static Cylinder Between(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius);
};

// The solid { p : normal . p <= offset } (e.g. the table below its top).
struct HalfSpace {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit outward normal
  double offset = 0.0;                                // [mm]
};

using Shape = std::variant<Sphere, Capsule, Box, Cylinder, HalfSpace>;

// The smallest sphere this code knows that contains the shape; a half-space's is infinite.
Sphere BoundingSphere(const Shape& shape);
// The axis-aligned box around the shape [mm]; a half-space's is infinite. Tall and flat objects
// (the mast, the plate) have bounding spheres far larger than themselves; their boxes are tight.
Eigen::AlignedBox3d BoundingBox(const Shape& shape);

// The shape expressed in another frame: new_T_frame maps the shape's frame into the new one.
Shape Transformed(const Eigen::Isometry3d& new_T_frame, const Shape& shape);

}  // namespace pickplace::cell
