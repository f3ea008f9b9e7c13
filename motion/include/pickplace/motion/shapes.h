// Convex shapes in the base frame and the exact distance between two of them: the primitives the
// collision model is made of (the arm's capsules and gripper box, the cell's boxes, cylinders,
// spheres and the table's half-space).
//
//   const Capsule forearm{p_elbow, p_wrist, 17.0};
//   const Box bin_wall{base_T_wall, Eigen::Vector3d(27.5, 1.5, 15.0)};
//   const ShapeDistanceResult r = ShapeDistance(forearm, bin_wall);   // r.distance [mm]
//
// Distances are Euclidean between the solids, exact for separated shapes (closed forms where
// they exist, including two boxes whose closest pair is a vertex over a face; GJK on the shapes'
// support mappings otherwise, converged to kGjkTolerance).
// Overlapping shapes give a value <= 0: the exact signed distance (minus the penetration depth)
// when one shape is a sphere or a capsule whose centre / axis still lies outside the other shape,
// and for a box or a sphere against a half-space; 0 for other overlaps (the sign, not the depth,
// is what a validity check needs). Witness points are the closest points, one on each shape.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <variant>

namespace pickplace::motion {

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

// An oriented box centred on base_T_box's origin.
struct Box {
  Eigen::Isometry3d base_T_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // half extents along the box's x, y, z [mm]
};

// A solid cylinder centred on base_T_cylinder's origin, its axis along that frame's z.
struct Cylinder {
  Eigen::Isometry3d base_T_cylinder = Eigen::Isometry3d::Identity();
  double radius = 0.0;       // [mm]
  double half_length = 0.0;  // half the length along the axis [mm]
};

// The solid { p : normal . p <= offset } (e.g. the table below its top).
struct HalfSpace {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit outward normal
  double offset = 0.0;                                // [mm]
};

using Shape = std::variant<Sphere, Capsule, Box, Cylinder, HalfSpace>;

// GJK stops when its lower and upper bounds on the distance agree to this [mm].
inline constexpr double kGjkTolerance = 1e-7;

struct ShapeDistanceResult {
  double distance = 0.0;                              // [mm], see the header comment for overlaps
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  // closest point on the first shape [mm]
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();  // closest point on the second shape [mm]
  // Unit vector from b towards a along which the distance grows fastest (point_a - point_b,
  // normalised, when separated); zero when the shapes overlap without a defined direction.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

ShapeDistanceResult ShapeDistance(const Shape& a, const Shape& b);
// ShapeDistance(a, b).distance alone, cheaper where the closed forms need no witness points.
double ShapeGap(const Shape& a, const Shape& b);

// The smallest sphere this code knows that contains the shape; a half-space's is infinite.
Sphere BoundingSphere(const Shape& shape);
// The axis-aligned box around the shape in the base frame [mm]; a half-space's is infinite. Tall
// and flat objects (the mast, the plate) have bounding spheres far larger than themselves; their
// boxes are tight.
Eigen::AlignedBox3d BoundingBox(const Shape& shape);

}  // namespace pickplace::motion
