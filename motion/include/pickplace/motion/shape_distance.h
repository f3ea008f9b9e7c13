// The exact distance between two of the cell's solids (cell/shapes.h): the planner's collision
// checks rest on it.
//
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

#include "pickplace/cell/shapes.h"

namespace pickplace::motion {

// The planner speaks the cell's shape vocabulary.
using cell::Box;
using cell::Capsule;
using cell::Cylinder;
using cell::HalfSpace;
using cell::Shape;
using cell::Sphere;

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
// ShapeDistance(a, b).distance.
double ShapeGap(const Shape& a, const Shape& b);

}  // namespace pickplace::motion
