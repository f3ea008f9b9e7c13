// Exact ray intersections with the primitives the twin is built from: planes, spheres, capsules,
// finite cylinders and oriented boxes (the cell's shapes). Shared by the renderer and the
// ground-truth visibility tests, so an image and its truth always agree on what hides what.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pickplace/cell/shapes.h"

namespace pickplace::sim {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit length
  Eigen::Vector3d At(double t) const { return origin + t * direction; }
};

// The nearest intersection in (t_min, t_max); `normal` is the outward unit surface normal.
struct RayHit {
  double t = 0.0;  // distance along the ray [mm]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// The cell's shape vocabulary (cell/shapes.h), in the frame the rays live in (the camera's).
using cell::Box;
using cell::Capsule;
using cell::Cylinder;
using cell::Sphere;

// Plane n . p = offset (n unit); hits from both sides, the normal faces the ray's origin.
bool IntersectPlane(const Ray& ray, const Eigen::Vector3d& n, double offset, double t_min,
                    double t_max, RayHit* hit);
bool IntersectSphere(const Ray& ray, const Sphere& sphere, double t_min, double t_max, RayHit* hit);
bool IntersectCapsule(const Ray& ray, const Capsule& capsule, double t_min, double t_max,
                      RayHit* hit);
bool IntersectCylinder(const Ray& ray, const Cylinder& cylinder, double t_min, double t_max,
                       RayHit* hit);
bool IntersectBox(const Ray& ray, const Box& box, double t_min, double t_max, RayHit* hit);

}  // namespace pickplace::sim
