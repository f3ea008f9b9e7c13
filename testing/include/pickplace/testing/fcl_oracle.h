// FCL (libfcl, the library MoveIt uses) as an independent oracle for the library's own shape
// distances (motion/shape_distance.h): the distance of two posed shapes by FCL's GJK. Half-spaces,
// which FCL's distance query lacks, are left to the caller.
#pragma once

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>
#include <variant>

#include "pickplace/cell/shapes.h"

namespace pickplace::testing {

struct FclShape {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  fcl::Transform3d pose = fcl::Transform3d::Identity();
};

// The shape as an FCL geometry and its pose (FCL's capsule and cylinder are centred on their
// frame and run along its z). Throws std::invalid_argument for a half-space.
inline FclShape ToFcl(const cell::Shape& shape) {
  struct Visitor {
    FclShape operator()(const cell::Sphere& s) const {
      FclShape f{std::make_shared<fcl::Sphered>(s.radius)};
      f.pose.translation() = s.center;
      return f;
    }
    FclShape operator()(const cell::Capsule& c) const {
      FclShape f{std::make_shared<fcl::Capsuled>(c.radius, (c.b - c.a).norm())};
      const Eigen::Vector3d axis = c.b - c.a;
      if (axis.squaredNorm() > 0.0) {
        f.pose.linear() =
            Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
      }
      f.pose.translation() = 0.5 * (c.a + c.b);
      return f;
    }
    FclShape operator()(const cell::Box& b) const {
      return {std::make_shared<fcl::Boxd>(2.0 * b.half_size), b.frame_T_box};
    }
    FclShape operator()(const cell::Cylinder& c) const {
      return {std::make_shared<fcl::Cylinderd>(c.radius, 2.0 * c.half_length), c.frame_T_cylinder};
    }
    FclShape operator()(const cell::HalfSpace&) const {
      throw std::invalid_argument("FCL's distance query has no half-spaces");
    }
  };
  return std::visit(Visitor{}, shape);
}

// FCL's distance between two shapes [mm]; 0 when they overlap (FCL reports -1 or 0 there).
inline double FclDistance(const FclShape& a, const FclShape& b) {
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_INDEP;  // FCL's own GJK, as MoveIt configures it
  fcl::DistanceResultd result;
  const double d =
      fcl::distance(a.geometry.get(), a.pose, b.geometry.get(), b.pose, request, result);
  return d < 0.0 ? 0.0 : d;
}

inline double FclDistance(const cell::Shape& a, const cell::Shape& b) {
  return FclDistance(ToFcl(a), ToFcl(b));
}

}  // namespace pickplace::testing
