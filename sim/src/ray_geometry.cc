#include "pickplace/sim/ray_geometry.h"

#include <cmath>
#include <limits>

namespace pickplace::sim {
namespace {

// Below this |sin|^2 between a ray and a capsule or cylinder axis, the side-wall quadratic is
// degenerate (ray parallel to the axis) and only the caps can be hit.
constexpr double kParallelTolerance = 1e-12;

// The entry point of a ray into a sphere, if it lies in (t_min, t_max).
bool EnterSphere(const Ray& ray, const Eigen::Vector3d& center, double radius, double t_min,
                 double t_max, double* t) {
  const Eigen::Vector3d oc = ray.origin - center;
  const double b = ray.direction.dot(oc);
  const double c = oc.squaredNorm() - radius * radius;
  const double disc = b * b - c;
  if (disc < 0.0) return false;
  const double t_enter = -b - std::sqrt(disc);
  if (t_enter <= t_min || t_enter >= t_max) return false;
  *t = t_enter;
  return true;
}

}  // namespace

bool IntersectPlane(const Ray& ray, const Eigen::Vector3d& n, double offset, double t_min,
                    double t_max, RayHit* hit) {
  const double denom = n.dot(ray.direction);
  if (denom == 0.0) return false;
  const double t = (offset - n.dot(ray.origin)) / denom;
  if (!(t > t_min && t < t_max)) return false;
  hit->t = t;
  hit->normal = denom < 0.0 ? n : Eigen::Vector3d(-n);
  return true;
}

bool IntersectSphere(const Ray& ray, const Sphere& sphere, double t_min, double t_max,
                     RayHit* hit) {
  double t = 0.0;
  if (!EnterSphere(ray, sphere.center, sphere.radius, t_min, t_max, &t)) return false;
  hit->t = t;
  hit->normal = (ray.At(t) - sphere.center) / sphere.radius;
  return true;
}

bool IntersectCapsule(const Ray& ray, const Capsule& capsule, double t_min, double t_max,
                      RayHit* hit) {
  const Eigen::Vector3d ba = capsule.b - capsule.a;
  const Eigen::Vector3d oa = ray.origin - capsule.a;
  const double baba = ba.squaredNorm();
  const double bard = ba.dot(ray.direction);
  const double baoa = ba.dot(oa);
  const double rdoa = ray.direction.dot(oa);
  const double oaoa = oa.squaredNorm();
  const double r2 = capsule.radius * capsule.radius;
  double best = t_max;
  bool found = false;
  // Side wall: points at distance r from the infinite axis, between the two end planes.
  const double qa = baba - bard * bard;
  if (qa > kParallelTolerance * baba) {
    const double qb = baba * rdoa - baoa * bard;
    const double qc = baba * oaoa - baoa * baoa - r2 * baba;
    const double h = qb * qb - qa * qc;
    if (h >= 0.0) {
      const double t = (-qb - std::sqrt(h)) / qa;
      const double y = baoa + t * bard;
      if (y > 0.0 && y < baba && t > t_min && t < best) {
        best = t;
        found = true;
        const Eigen::Vector3d p = ray.At(t);
        hit->normal = (p - capsule.a - ba * (y / baba)) / capsule.radius;
      }
    }
  }
  // End caps: the spheres at a and b (a hit on the wrong half is hidden by the wall hit).
  for (const Eigen::Vector3d* end : {&capsule.a, &capsule.b}) {
    double t = 0.0;
    if (EnterSphere(ray, *end, capsule.radius, t_min, best, &t)) {
      best = t;
      found = true;
      hit->normal = (ray.At(t) - *end) / capsule.radius;
    }
  }
  if (found) hit->t = best;
  return found;
}

bool IntersectCylinder(const Ray& ray, const Cylinder& cylinder, double t_min, double t_max,
                       RayHit* hit) {
  const Eigen::Vector3d end_a = cylinder.EndA();
  const Eigen::Vector3d end_b = cylinder.EndB();
  const Eigen::Vector3d ba = end_b - end_a;
  const Eigen::Vector3d oa = ray.origin - end_a;
  const double baba = ba.squaredNorm();
  const double bard = ba.dot(ray.direction);
  const double baoa = ba.dot(oa);
  const double r2 = cylinder.radius * cylinder.radius;
  double best = t_max;
  bool found = false;
  const double qa = baba - bard * bard;
  if (qa > kParallelTolerance * baba) {
    const double qb = baba * ray.direction.dot(oa) - baoa * bard;
    const double qc = baba * oa.squaredNorm() - baoa * baoa - r2 * baba;
    const double h = qb * qb - qa * qc;
    if (h >= 0.0) {
      const double t = (-qb - std::sqrt(h)) / qa;
      const double y = baoa + t * bard;
      if (y > 0.0 && y < baba && t > t_min && t < best) {
        best = t;
        found = true;
        hit->normal = (ray.At(t) - end_a - ba * (y / baba)) / cylinder.radius;
      }
    }
  }
  // Flat caps: planes through a and b perpendicular to the axis, inside the radius.
  const Eigen::Vector3d axis = ba / std::sqrt(baba);
  for (int end = 0; end < 2; ++end) {
    const Eigen::Vector3d& center = end == 0 ? end_a : end_b;
    const Eigen::Vector3d outward = end == 0 ? Eigen::Vector3d(-axis) : axis;
    const double denom = outward.dot(ray.direction);
    if (denom >= 0.0) continue;  // a cap is entered only against its outward normal
    const double t = outward.dot(center - ray.origin) / denom;
    if (!(t > t_min && t < best)) continue;
    if ((ray.At(t) - center).squaredNorm() > r2) continue;
    best = t;
    found = true;
    hit->normal = outward;
  }
  if (found) hit->t = best;
  return found;
}

bool IntersectBox(const Ray& ray, const Box& box, double t_min, double t_max, RayHit* hit) {
  const Eigen::Matrix3d& r = box.frame_T_box.linear();
  const Eigen::Vector3d o = r.transpose() * (ray.origin - box.frame_T_box.translation());
  const Eigen::Vector3d d = r.transpose() * ray.direction;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int near_axis = 0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (std::abs(o[i]) > box.half_size[i]) return false;
      continue;
    }
    const double inv = 1.0 / d[i];
    double t0 = (-box.half_size[i] - o[i]) * inv;
    double t1 = (box.half_size[i] - o[i]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      near_axis = i;
    }
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return false;
  }
  if (!(t_near > t_min && t_near < t_max)) return false;
  hit->t = t_near;
  Eigen::Vector3d n_box = Eigen::Vector3d::Zero();
  n_box[near_axis] = d[near_axis] > 0.0 ? -1.0 : 1.0;
  hit->normal = r * n_box;
  return true;
}

}  // namespace pickplace::sim
