#include "internal/fcl_backend.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <cassert>
#include <variant>

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;
using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// FCL's capsule and cylinder are centred on their frame and run along its z.
fcl::Transform3d AlongZ(const Vector3d& a, const Vector3d& b) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  const Vector3d axis = b - a;
  if (axis.squaredNorm() > 0.0) {
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), axis).toRotationMatrix();
  }
  t.translation() = 0.5 * (a + b);
  return t;
}

struct Posed {
  GeometryPtr geometry;
  fcl::Transform3d pose = fcl::Transform3d::Identity();
};

// The shape as an FCL geometry and its pose; half-spaces have no FCL distance and give null.
Posed ToFcl(const Shape& shape) {
  struct Visitor {
    Posed operator()(const Sphere& s) const {
      Posed p{std::make_shared<fcl::Sphered>(s.radius)};
      p.pose.translation() = s.center;
      return p;
    }
    Posed operator()(const Capsule& c) const {
      return {std::make_shared<fcl::Capsuled>(c.radius, (c.b - c.a).norm()), AlongZ(c.a, c.b)};
    }
    Posed operator()(const Box& b) const {
      return {std::make_shared<fcl::Boxd>(2.0 * b.half_size), b.frame_T_box};
    }
    Posed operator()(const Cylinder& c) const {
      return {std::make_shared<fcl::Cylinderd>(c.radius, 2.0 * c.half_length), c.frame_T_cylinder};
    }
    Posed operator()(const HalfSpace&) const { return {}; }
  };
  return std::visit(Visitor{}, shape);
}

}  // namespace

struct CollisionChecker::FclBackend::Impl {
  std::vector<Posed> world;
  fcl::DistanceRequestd request;
};

CollisionChecker::FclBackend::FclBackend(const CollisionWorld& world)
    : impl_(std::make_unique<Impl>()) {
  for (const CollisionObject& object : world.objects) impl_->world.push_back(ToFcl(object.shape));
  // FCL's own GJK (as MoveIt configures it); libccd is the other choice.
  impl_->request.gjk_solver_type = fcl::GST_INDEP;
}

CollisionChecker::FclBackend::~FclBackend() = default;

double CollisionChecker::FclBackend::Distance(const Shape& body_shape, int object) const {
  const Posed& other = impl_->world[object];
  assert(other.geometry != nullptr);
  // The arm's geometry is rebuilt per call: its poses change every call and FCL's shapes are
  // cheap to make (the benchmark measures this path as a whole).
  const Posed body = ToFcl(body_shape);
  fcl::DistanceResultd result;
  const double d = fcl::distance(body.geometry.get(), body.pose, other.geometry.get(), other.pose,
                                 impl_->request, result);
  // FCL reports -1 (or 0) for overlapping shapes.
  return d < 0.0 ? 0.0 : d;
}

}  // namespace pickplace::motion
