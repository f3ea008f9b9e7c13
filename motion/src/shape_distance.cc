#include "pickplace/motion/shape_distance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "internal/gjk.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;
using internal::BoxSupport;
using internal::CylinderSupport;
using internal::PointSupport;
using internal::SegmentSupport;

// Shorter than this a segment is treated as a point [mm^2]: below it the closest-point formulas
// divide by (almost) zero.
constexpr double kDegenerateSquared = 1e-18;

// Each shape as a core (a support mapping) plus a radius around it.
PointSupport Core(const Sphere& s) { return {s.center}; }
SegmentSupport Core(const Capsule& c) { return {c.a, c.b}; }
BoxSupport Core(const Box& b) { return {&b.frame_T_box, b.half_size}; }
CylinderSupport Core(const Cylinder& c) { return {&c.frame_T_cylinder, c.radius, c.half_length}; }
double Radius(const Sphere& s) { return s.radius; }
double Radius(const Capsule& c) { return c.radius; }
double Radius(const Box&) { return 0.0; }
double Radius(const Cylinder&) { return 0.0; }

// The result for two rounded shapes whose cores have closest points ca and cb.
ShapeDistanceResult FromCores(const Vector3d& ca, const Vector3d& cb, double ra, double rb) {
  ShapeDistanceResult r;
  const Vector3d d = ca - cb;
  const double core = d.norm();
  r.distance = core - ra - rb;
  if (core > 0.0) {
    r.normal = d / core;
    r.point_a = ca - ra * r.normal;
    r.point_b = cb + rb * r.normal;
  } else {
    r.point_a = ca;
    r.point_b = cb;
  }
  return r;
}

template <typename CoreA, typename CoreB>
ShapeDistanceResult ViaGjk(const CoreA& a, double ra, const CoreB& b, double rb) {
  const internal::GjkResult g = internal::GjkDistance(a, b, kGjkTolerance);
  if (g.overlap) {
    // The cores meet: the depth is unknown, the radii at least are inside each other.
    ShapeDistanceResult r;
    r.distance = -ra - rb;
    r.point_a = g.point_a;
    r.point_b = g.point_b;
    return r;
  }
  return FromCores(g.point_a, g.point_b, ra, rb);
}

double ClosestOnSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double len_sq = ab.squaredNorm();
  if (len_sq <= kDegenerateSquared) return 0.0;
  return std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0);
}

// Ericson's ClosestPtSegmentSegment: parameters s, t of the closest points on p1-q1 and p2-q2.
void ClosestSegmentSegment(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2,
                           const Vector3d& q2, double* s, double* t) {
  const Vector3d d1 = q1 - p1;
  const Vector3d d2 = q2 - p2;
  const Vector3d r = p1 - p2;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  if (a <= kDegenerateSquared && e <= kDegenerateSquared) {
    *s = *t = 0.0;
    return;
  }
  if (a <= kDegenerateSquared) {
    *s = 0.0;
    *t = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  const double c = d1.dot(r);
  if (e <= kDegenerateSquared) {
    *t = 0.0;
    *s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;
  *s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  *t = (b * *s + f) / e;
  if (*t < 0.0) {
    *t = 0.0;
    *s = std::clamp(-c / a, 0.0, 1.0);
  } else if (*t > 1.0) {
    *t = 1.0;
    *s = std::clamp((b - c) / a, 0.0, 1.0);
  }
}

// ---- Closed forms (the first shape ranks before the second in Shape's order). ----

ShapeDistanceResult Dist(const Sphere& a, const Sphere& b) {
  return FromCores(a.center, b.center, a.radius, b.radius);
}

ShapeDistanceResult Dist(const Sphere& a, const Capsule& b) {
  const double t = ClosestOnSegment(a.center, b.a, b.b);
  return FromCores(a.center, b.a + t * (b.b - b.a), a.radius, b.radius);
}

ShapeDistanceResult Dist(const Capsule& a, const Capsule& b) {
  double s = 0.0, t = 0.0;
  ClosestSegmentSegment(a.a, a.b, b.a, b.b, &s, &t);
  return FromCores(a.a + s * (a.b - a.a), b.a + t * (b.b - b.a), a.radius, b.radius);
}

ShapeDistanceResult Dist(const Sphere& a, const Box& b) {
  const Eigen::Isometry3d& T = b.frame_T_box;
  const Vector3d local = T.inverse() * a.center;
  const Vector3d clamped = local.cwiseMax(-b.half_size).cwiseMin(b.half_size);
  if (clamped != local) return FromCores(a.center, T * clamped, a.radius, 0.0);
  // The centre is inside: the nearest face gives the exact signed distance.
  int axis = 0;
  double depth = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double to_face = b.half_size[k] - std::abs(local[k]);
    if (to_face < depth) {
      depth = to_face;
      axis = k;
    }
  }
  Vector3d on_face = local;
  const double side = local[axis] >= 0.0 ? 1.0 : -1.0;
  on_face[axis] = side * b.half_size[axis];
  ShapeDistanceResult r;
  r.distance = -depth - a.radius;
  // Moving the sphere out through that face increases the distance.
  r.normal = -side * T.linear().col(axis);
  r.point_b = T * on_face;
  r.point_a = a.center + a.radius * (-r.normal);
  return r;
}

// A segment against a box, exactly: in the box frame the squared distance of p(t) = a + t d to
// the box is a convex piecewise quadratic in t, with breakpoints where p(t) crosses a face plane;
// the pieces are scanned in order up to the one holding the minimum, found in closed form.
// The closest points in the box frame (false when the axis passes through the box, with
// *core_local a point of the axis inside it).
bool CapsuleBoxClosest(const Capsule& a, const Box& b, Vector3d* core_local, Vector3d* box_local) {
  const Eigen::Isometry3d& T = b.frame_T_box;
  const Eigen::Matrix3d& R = T.linear();
  const Vector3d p0 = R.transpose() * (a.a - T.translation());
  const Vector3d d = R.transpose() * (a.b - a.a);
  const Vector3d& h = b.half_size;
  std::array<double, 8> breaks{};
  int n = 0;
  breaks[n++] = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (const double side : {-h[i], h[i]}) {
      const double t = (side - p0[i]) / d[i];
      if (t > 0.0 && t < 1.0) breaks[n++] = t;
    }
  }
  breaks[n++] = 1.0;
  // Insertion sort: at most 8 values.
  for (int i = 1; i < n; ++i) {
    for (int j = i; j > 0 && breaks[j] < breaks[j - 1]; --j) std::swap(breaks[j], breaks[j - 1]);
  }
  // The squared distance is convex in t: along the pieces in order, the minimum lies in the
  // first piece whose own quadratic's minimiser comes before its end (clamped to its start), or
  // at t = 1 when every piece still descends.
  double best_t = 1.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double lo = breaks[k], hi = breaks[k + 1];
    if (hi <= lo) continue;
    // Which faces are passed on this piece, from its middle.
    const Vector3d mid = p0 + 0.5 * (lo + hi) * d;
    double num = 0.0, den = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(mid[i]) <= h[i]) continue;
      const double face = mid[i] > 0.0 ? h[i] : -h[i];
      num += (p0[i] - face) * d[i];
      den += d[i] * d[i];
    }
    if (den == 0.0) {  // inside the box over the whole piece
      best_t = lo;
      break;
    }
    const double t = -num / den;
    if (t < hi) {
      best_t = std::max(t, lo);
      break;
    }
  }
  *core_local = p0 + best_t * d;
  *box_local = core_local->cwiseMax(-h).cwiseMin(h);
  return (*core_local - *box_local).squaredNorm() > 0.0;
}

ShapeDistanceResult Dist(const Capsule& a, const Box& b) {
  const Eigen::Isometry3d& T = b.frame_T_box;
  Vector3d core_local, box_local;
  if (!CapsuleBoxClosest(a, b, &core_local, &box_local)) {
    // The axis passes through the box: the depth is not computed.
    ShapeDistanceResult r;
    r.distance = -a.radius;
    r.point_a = r.point_b = T * core_local;
    return r;
  }
  ShapeDistanceResult r = FromCores(T * core_local, T * box_local, a.radius, 0.0);
  r.distance = (core_local - box_local).norm() - a.radius;  // in the box frame: exact
  return r;
}

// A point against a solid cylinder, exactly (also inside: the nearest of side and caps).
ShapeDistanceResult Dist(const Sphere& a, const Cylinder& b) {
  const Eigen::Isometry3d& T = b.frame_T_cylinder;
  const Vector3d local = T.inverse() * a.center;
  const double radial = std::hypot(local.x(), local.y());
  const double out_side = radial - b.radius;
  const double out_cap = std::abs(local.z()) - b.half_length;
  if (out_side > 0.0 || out_cap > 0.0) {
    Vector3d closest = local;
    if (out_side > 0.0) closest.head<2>() *= b.radius / radial;
    closest.z() = std::clamp(local.z(), -b.half_length, b.half_length);
    return FromCores(a.center, T * closest, a.radius, 0.0);
  }
  ShapeDistanceResult r;
  Vector3d on_surface = local;
  Vector3d outward = Vector3d::Zero();
  if (out_side >= out_cap && radial > 0.0) {
    on_surface.head<2>() *= b.radius / radial;
    outward.head<2>() = local.head<2>() / radial;
    r.distance = out_side - a.radius;
  } else {
    const double side = local.z() >= 0.0 ? 1.0 : -1.0;
    on_surface.z() = side * b.half_length;
    outward.z() = side;
    r.distance = out_cap - a.radius;
  }
  // Moving the sphere out through the nearest surface increases the distance.
  r.normal = -(T.linear() * outward);
  r.point_b = T * on_surface;
  r.point_a = a.center + a.radius * (-r.normal);
  return r;
}

// Any shape against a half-space: its lowest point along the normal decides, exactly (also the
// penetration depth).
template <typename S>
ShapeDistanceResult Dist(const S& a, const HalfSpace& h) {
  const Vector3d deepest = Core(a).Support(-h.normal);
  const double height = h.normal.dot(deepest) - h.offset;
  ShapeDistanceResult r;
  r.distance = height - Radius(a);
  r.normal = h.normal;
  r.point_a = deepest - Radius(a) * h.normal;
  r.point_b = deepest - height * h.normal;
  return r;
}

ShapeDistanceResult Dist(const HalfSpace& a, const HalfSpace& b) {
  ShapeDistanceResult r;
  // Two half-spaces meet unless their normals are opposite; then the gap is between the planes.
  if (a.normal.dot(b.normal) <= -1.0 + 1e-12) r.distance = -(a.offset + b.offset);
  return r;
}

// A face of one box and the nearest vertex of another, beyond it (FaceVertexPair).
struct FaceVertex {
  Vector3d vertex;  // the vertex box's corner nearest the face, in the face box's frame
  int axis = 0;     // the face's normal axis
  double side = 1.0;
  double gap = 0.0;  // their distance [mm]
};

// Whether `vertex_box` lies beyond one of `face_box`'s faces with its nearest vertex over that
// face; then that vertex and its foot on the face are the closest pair (the face's plane
// separates the boxes by their gap along its normal, and the pair attains it). On the face box's
// largest face gap only: the distance is at least every axis's gap, so no other axis can attain it.
bool FaceVertexPair(const Box& face_box, const Box& vertex_box, FaceVertex* pair) {
  const Eigen::Matrix3d& rf = face_box.frame_T_box.linear();
  // The vertex box's centre and axes in the face box's frame.
  const Vector3d t =
      rf.transpose() * (vertex_box.frame_T_box.translation() - face_box.frame_T_box.translation());
  const Eigen::Matrix3d m = rf.transpose() * vertex_box.frame_T_box.linear();
  const Vector3d reach = m.cwiseAbs() * vertex_box.half_size;  // its half extents along the axes
  const Vector3d gaps = t.cwiseAbs() - face_box.half_size - reach;
  int k = 0;
  if (!(gaps.maxCoeff(&k) > 0.0)) return false;
  const double side = t[k] > 0.0 ? 1.0 : -1.0;
  Vector3d vertex = t;
  for (int j = 0; j < 3; ++j) {
    vertex -= (m(k, j) * side > 0.0 ? 1.0 : -1.0) * vertex_box.half_size[j] * m.col(j);
  }
  for (int i = 0; i < 3; ++i) {
    if (i != k && std::abs(vertex[i]) > face_box.half_size[i]) return false;
  }
  *pair = {vertex, k, side, side * vertex[k] - face_box.half_size[k]};
  return true;
}

// The pair's points in the base frame: on the face, and the vertex.
void FaceVertexPoints(const Box& face_box, const FaceVertex& pair, Vector3d* on_face,
                      Vector3d* on_vertex_box) {
  Vector3d foot = pair.vertex;
  foot[pair.axis] = pair.side * face_box.half_size[pair.axis];
  *on_face = face_box.frame_T_box * foot;
  *on_vertex_box = face_box.frame_T_box * pair.vertex;
}

// Two boxes: a face-vertex pair when there is one (a gripper over the board, beside a bin wall),
// a fraction of GJK's cost; else GJK.
ShapeDistanceResult Dist(const Box& a, const Box& b) {
  FaceVertex pair;
  Vector3d on_a, on_b;
  if (FaceVertexPair(a, b, &pair)) {
    FaceVertexPoints(a, pair, &on_a, &on_b);
  } else if (FaceVertexPair(b, a, &pair)) {
    FaceVertexPoints(b, pair, &on_b, &on_a);
  } else {
    return ViaGjk(Core(a), 0.0, Core(b), 0.0);
  }
  ShapeDistanceResult r = FromCores(on_a, on_b, 0.0, 0.0);
  r.distance = pair.gap;  // along the face's normal: exact
  return r;
}

// Everything else: GJK on the cores.
template <typename A, typename B>
ShapeDistanceResult Dist(const A& a, const B& b) {
  return ViaGjk(Core(a), Radius(a), Core(b), Radius(b));
}

template <typename T>
constexpr int kRank = -1;
template <>
constexpr int kRank<Sphere> = 0;
template <>
constexpr int kRank<Capsule> = 1;
template <>
constexpr int kRank<Box> = 2;
template <>
constexpr int kRank<Cylinder> = 3;
template <>
constexpr int kRank<HalfSpace> = 4;

ShapeDistanceResult Swapped(ShapeDistanceResult r) {
  std::swap(r.point_a, r.point_b);
  r.normal = -r.normal;
  return r;
}

}  // namespace

ShapeDistanceResult ShapeDistance(const Shape& a, const Shape& b) {
  return std::visit(
      [](const auto& x, const auto& y) {
        using X = std::decay_t<decltype(x)>;
        using Y = std::decay_t<decltype(y)>;
        if constexpr (kRank<X> <= kRank<Y>) {
          return Dist(x, y);
        } else {
          return Swapped(Dist(y, x));
        }
      },
      a, b);
}

double ShapeGap(const Shape& a, const Shape& b) { return ShapeDistance(a, b).distance; }

}  // namespace pickplace::motion
