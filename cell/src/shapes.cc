#include "pickplace/cell/shapes.h"

#include <cmath>
#include <limits>

namespace pickplace::cell {

using Eigen::Vector3d;

Cylinder Cylinder::Between(const Vector3d& a, const Vector3d& b, double radius) {
  const Vector3d axis = b - a;
  Cylinder c;
  c.frame_T_cylinder = Eigen::Isometry3d::Identity();
  c.frame_T_cylinder.linear() =
      Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), axis).toRotationMatrix();
  c.frame_T_cylinder.translation() = 0.5 * (a + b);
  c.radius = radius;
  c.half_length = 0.5 * axis.norm();
  return c;
}

Sphere BoundingSphere(const Shape& shape) {
  struct Visitor {
    Sphere operator()(const Sphere& s) const { return s; }
    Sphere operator()(const Capsule& c) const {
      return {0.5 * (c.a + c.b), 0.5 * (c.b - c.a).norm() + c.radius};
    }
    Sphere operator()(const Box& b) const {
      return {b.frame_T_box.translation(), b.half_size.norm()};
    }
    Sphere operator()(const Cylinder& c) const {
      return {c.frame_T_cylinder.translation(), std::hypot(c.radius, c.half_length)};
    }
    Sphere operator()(const HalfSpace&) const {
      return {Vector3d::Zero(), std::numeric_limits<double>::infinity()};
    }
  };
  return std::visit(Visitor{}, shape);
}

Eigen::AlignedBox3d BoundingBox(const Shape& shape) {
  struct Visitor {
    Eigen::AlignedBox3d operator()(const Sphere& s) const {
      return {s.center.array() - s.radius, s.center.array() + s.radius};
    }
    Eigen::AlignedBox3d operator()(const Capsule& c) const {
      return {c.a.cwiseMin(c.b).array() - c.radius, c.a.cwiseMax(c.b).array() + c.radius};
    }
    Eigen::AlignedBox3d operator()(const Box& b) const {
      const Eigen::Vector3d extent = b.frame_T_box.linear().cwiseAbs() * b.half_size;
      return {b.frame_T_box.translation() - extent, b.frame_T_box.translation() + extent};
    }
    Eigen::AlignedBox3d operator()(const Cylinder& c) const {
      // Along base axis i the axis contributes |z_i| h, the disc r sqrt(1 - z_i^2).
      const Eigen::Vector3d z = c.frame_T_cylinder.linear().col(2);
      const Eigen::Vector3d disc =
          (Eigen::Vector3d::Ones() - z.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
      const Eigen::Vector3d extent = c.half_length * z.cwiseAbs() + c.radius * disc;
      return {c.frame_T_cylinder.translation() - extent, c.frame_T_cylinder.translation() + extent};
    }
    Eigen::AlignedBox3d operator()(const HalfSpace&) const {
      return {Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity()),
              Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())};
    }
  };
  return std::visit(Visitor{}, shape);
}

Shape Transformed(const Eigen::Isometry3d& new_T_frame, const Shape& shape) {
  struct Visitor {
    const Eigen::Isometry3d& t;
    Shape operator()(const Sphere& s) const { return Sphere{t * s.center, s.radius}; }
    Shape operator()(const Capsule& c) const { return Capsule{t * c.a, t * c.b, c.radius}; }
    Shape operator()(const Box& b) const { return Box{t * b.frame_T_box, b.half_size}; }
    Shape operator()(const Cylinder& c) const {
      return Cylinder{t * c.frame_T_cylinder, c.radius, c.half_length};
    }
    Shape operator()(const HalfSpace& h) const {
      const Vector3d normal = t.linear() * h.normal;
      return HalfSpace{normal, h.offset + normal.dot(t.translation())};
    }
  };
  return std::visit(Visitor{new_T_frame}, shape);
}

}  // namespace pickplace::cell
