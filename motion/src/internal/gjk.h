// The Gilbert-Johnson-Keerthi distance algorithm on support mappings (Gilbert, Johnson & Keerthi
// 1988; the sub-simplex search is Ericson's "Real-Time Collision Detection" 5.1.5 / 5.1.6 with
// barycentric weights, the stopping rule van den Bergen's). Used for the pairs of convex shapes
// without a closed form (box-box, segment-box, anything with a cylinder).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>

namespace pickplace::motion::internal {

// Support mappings: the point of the shape farthest along direction d (any length).
struct PointSupport {
  Eigen::Vector3d p;
  Eigen::Vector3d Support(const Eigen::Vector3d& /*d*/) const { return p; }
  Eigen::Vector3d Center() const { return p; }
};

struct SegmentSupport {
  Eigen::Vector3d a, b;
  Eigen::Vector3d Support(const Eigen::Vector3d& d) const { return d.dot(b - a) > 0.0 ? b : a; }
  Eigen::Vector3d Center() const { return 0.5 * (a + b); }
};

struct BoxSupport {
  const Eigen::Isometry3d* frame_T_box;
  Eigen::Vector3d half_size;
  Eigen::Vector3d Support(const Eigen::Vector3d& d) const {
    const Eigen::Vector3d local = frame_T_box->linear().transpose() * d;
    const Eigen::Vector3d corner(local.x() >= 0.0 ? half_size.x() : -half_size.x(),
                                 local.y() >= 0.0 ? half_size.y() : -half_size.y(),
                                 local.z() >= 0.0 ? half_size.z() : -half_size.z());
    return *frame_T_box * corner;
  }
  Eigen::Vector3d Center() const { return frame_T_box->translation(); }
};

struct CylinderSupport {
  const Eigen::Isometry3d* frame_T_cylinder;
  double radius;
  double half_length;
  Eigen::Vector3d Support(const Eigen::Vector3d& d) const {
    const Eigen::Vector3d local = frame_T_cylinder->linear().transpose() * d;
    const double radial = std::hypot(local.x(), local.y());
    Eigen::Vector3d p(0.0, 0.0, local.z() >= 0.0 ? half_length : -half_length);
    if (radial > 0.0) {
      p.x() = radius * local.x() / radial;
      p.y() = radius * local.y() / radial;
    }
    return *frame_T_cylinder * p;
  }
  Eigen::Vector3d Center() const { return frame_T_cylinder->translation(); }
};

struct GjkResult {
  double distance = 0.0;  // [mm]; 0 when the shapes overlap
  bool overlap = false;
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();
};

namespace gjk {

// GJK gives up after this many support evaluations; boxes converge in well under 10, the smooth
// rim of a cylinder needs more (its convergence is linear). The result is then still an upper
// bound within a few times the tolerance of the true distance.
inline constexpr int kMaxIterations = 64;
// Closer than this to the origin the Minkowski difference counts as touching [mm^2].
inline constexpr double kTouchingSquared = 1e-24;

struct Vertex {
  // w = a - b, a on shape A, b on shape B.
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
};

struct Simplex {
  std::array<Vertex, 4> v;
  std::array<double, 4> lambda{};  // barycentric weights of the closest point
  int n = 0;
};

// Keeps the vertices in `keep` (any order), with weights `w`.
inline void Reduce(Simplex* s, std::initializer_list<int> keep, std::initializer_list<double> w) {
  Simplex reduced;
  auto wi = w.begin();
  for (int i : keep) {
    reduced.v[reduced.n] = s->v[i];
    reduced.lambda[reduced.n] = *wi++;
    ++reduced.n;
  }
  *s = reduced;
}

inline void ClosestOnSegment(Simplex* s, int i0, int i1) {
  const Eigen::Vector3d& a = s->v[i0].w;
  const Eigen::Vector3d ab = s->v[i1].w - a;
  const double denom = ab.squaredNorm();
  const double t = denom > 0.0 ? -a.dot(ab) / denom : 0.0;
  if (t <= 0.0) {
    Reduce(s, {i0}, {1.0});
  } else if (t >= 1.0) {
    Reduce(s, {i1}, {1.0});
  } else {
    Reduce(s, {i0, i1}, {1.0 - t, t});
  }
}

// Ericson's ClosestPtPointTriangle with the query point at the origin.
inline void ClosestOnTriangle(Simplex* s, int ia, int ib, int ic) {
  const Eigen::Vector3d& a = s->v[ia].w;
  const Eigen::Vector3d& b = s->v[ib].w;
  const Eigen::Vector3d& c = s->v[ic].w;
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const double d1 = -ab.dot(a);
  const double d2 = -ac.dot(a);
  if (d1 <= 0.0 && d2 <= 0.0) return Reduce(s, {ia}, {1.0});
  const double d3 = -ab.dot(b);
  const double d4 = -ac.dot(b);
  if (d3 >= 0.0 && d4 <= d3) return Reduce(s, {ib}, {1.0});
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return Reduce(s, {ia, ib}, {1.0 - v, v});
  }
  const double d5 = -ab.dot(c);
  const double d6 = -ac.dot(c);
  if (d6 >= 0.0 && d5 <= d6) return Reduce(s, {ic}, {1.0});
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return Reduce(s, {ia, ic}, {1.0 - w, w});
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return Reduce(s, {ib, ic}, {1.0 - w, w});
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // A degenerate (zero-area) triangle: its closest point lies on an edge.
    Simplex best = *s;
    double best_sq = std::numeric_limits<double>::infinity();
    for (const auto& [i, j] : {std::pair{ia, ib}, std::pair{ia, ic}, std::pair{ib, ic}}) {
      Simplex t = *s;
      ClosestOnSegment(&t, i, j);
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (int k = 0; k < t.n; ++k) p += t.lambda[k] * t.v[k].w;
      if (p.squaredNorm() < best_sq) {
        best_sq = p.squaredNorm();
        best = t;
      }
    }
    *s = best;
    return;
  }
  const double v = vb / sum;
  const double w = vc / sum;
  Reduce(s, {ia, ib, ic}, {1.0 - v - w, v, w});
}

// True when the origin and d lie on different sides of plane abc (or the plane is degenerate).
inline bool OriginOutsideFace(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double sign_origin = -a.dot(n);
  const double sign_d = (d - a).dot(n);
  return sign_origin * sign_d <= 0.0;
}

// Ericson's ClosestPtPointTetrahedron; returns false when the origin lies inside.
inline bool ClosestOnTetrahedron(Simplex* s) {
  static constexpr std::array<std::array<int, 4>, 4> kFaces = {
      {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 3, 2, 0}}};
  Simplex best = *s;
  double best_sq = std::numeric_limits<double>::infinity();
  bool outside_any = false;
  for (const auto& f : kFaces) {
    if (!OriginOutsideFace(s->v[f[0]].w, s->v[f[1]].w, s->v[f[2]].w, s->v[f[3]].w)) continue;
    outside_any = true;
    Simplex t = *s;
    ClosestOnTriangle(&t, f[0], f[1], f[2]);
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int k = 0; k < t.n; ++k) p += t.lambda[k] * t.v[k].w;
    if (p.squaredNorm() < best_sq) {
      best_sq = p.squaredNorm();
      best = t;
    }
  }
  if (!outside_any) return false;
  *s = best;
  return true;
}

// Johnson's sub-simplex search done exhaustively: over every subset of the simplex, the closest
// point of its affine hull when it lies inside the subset (all weights >= 0), the nearest of
// those. Slower than the Voronoi-region tests above but immune to their rounding on the nearly
// degenerate simplices that smooth shapes (cylinder rims) produce; used only when those stall.
inline void ClosestExhaustive(Simplex* s) {
  Simplex best;
  double best_sq = std::numeric_limits<double>::infinity();
  for (int mask = 1; mask < (1 << s->n); ++mask) {
    std::array<int, 4> idx{};
    int m = 0;
    for (int i = 0; i < s->n; ++i) {
      if (mask & (1 << i)) idx[m++] = i;
    }
    const Eigen::Vector3d& p0 = s->v[idx[0]].w;
    Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3> D(3, m - 1);
    for (int k = 1; k < m; ++k) D.col(k - 1) = s->v[idx[k]].w - p0;
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> mu(m - 1);
    if (m > 1) {
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> G = D.transpose() * D;
      const auto lu = G.fullPivLu();
      if (!lu.isInvertible()) continue;  // a smaller subset spans the same hull
      mu = lu.solve(-D.transpose() * p0);
    }
    double lambda0 = 1.0;
    bool inside = true;
    for (int k = 0; k < m - 1; ++k) {
      inside &= mu[k] >= 0.0;
      lambda0 -= mu[k];
    }
    if (!inside || lambda0 < 0.0) continue;
    Eigen::Vector3d p = p0;
    if (m > 1) p += D * mu;
    if (p.squaredNorm() >= best_sq) continue;
    best_sq = p.squaredNorm();
    best = Simplex();
    best.v[0] = s->v[idx[0]];
    best.lambda[0] = lambda0;
    for (int k = 1; k < m; ++k) {
      best.v[k] = s->v[idx[k]];
      best.lambda[k] = mu[k - 1];
    }
    best.n = m;
  }
  if (best.n > 0) *s = best;
}

inline Eigen::Vector3d ClosestPoint(const Simplex& s) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < s.n; ++k) p += s.lambda[k] * s.v[k].w;
  return p;
}

}  // namespace gjk

// Distance between the convex shapes A and B given by their support mappings, with the closest
// points. `tolerance` [mm] bounds the gap between GJK's upper bound (returned) and its lower
// bound at convergence.
template <typename A, typename B>
GjkResult GjkDistance(const A& a, const B& b, double tolerance) {
  using gjk::Simplex;
  using gjk::Vertex;
  Eigen::Vector3d v = a.Center() - b.Center();
  if (v.squaredNorm() == 0.0) v = Eigen::Vector3d::UnitX();
  Simplex s;
  {
    const Eigen::Vector3d pa = a.Support(-v);
    const Eigen::Vector3d pb = b.Support(v);
    s.v[0] = Vertex{pa - pb, pa, pb};
    s.lambda[0] = 1.0;
    s.n = 1;
    v = s.v[0].w;
  }
  GjkResult result;
  for (int iteration = 0; iteration < gjk::kMaxIterations; ++iteration) {
    const double vv = v.squaredNorm();
    if (vv <= gjk::kTouchingSquared) {
      result.overlap = true;
      break;
    }
    const Eigen::Vector3d pa = a.Support(-v);
    const Eigen::Vector3d pb = b.Support(v);
    const Eigen::Vector3d w = pa - pb;
    // |v| - (v.w)/|v| is the gap between the upper and the lower bound on the distance.
    if (vv - v.dot(w) <= tolerance * std::sqrt(vv)) break;
    bool duplicate = false;
    for (int k = 0; k < s.n; ++k) duplicate |= (s.v[k].w - w).squaredNorm() == 0.0;
    if (duplicate) break;
    const Simplex previous = s;
    s.v[s.n++] = Vertex{w, pa, pb};
    bool inside = false;
    switch (s.n) {
      case 2:
        gjk::ClosestOnSegment(&s, 0, 1);
        break;
      case 3:
        gjk::ClosestOnTriangle(&s, 0, 1, 2);
        break;
      default:
        inside = !gjk::ClosestOnTetrahedron(&s);
        break;
    }
    if (inside) {
      result.overlap = true;
      break;
    }
    Eigen::Vector3d next = gjk::ClosestPoint(s);
    if (next.squaredNorm() >= vv) {
      // No progress: the fast tests rounded badly; search the previous simplex plus w fully.
      s = previous;
      s.v[s.n++] = Vertex{w, pa, pb};
      gjk::ClosestExhaustive(&s);
      next = gjk::ClosestPoint(s);
      if (s.n == 4) {
        result.overlap = true;  // the origin lies inside the tetrahedron
        break;
      }
      if (next.squaredNorm() >= vv) {
        // Converged to rounding: the previous simplex is the answer.
        s = previous;
        break;
      }
    }
    v = next;
  }
  // On overlap the weights are those of the last closest point: points near the contact.
  result.point_a.setZero();
  result.point_b.setZero();
  for (int k = 0; k < s.n; ++k) {
    result.point_a += s.lambda[k] * s.v[k].a;
    result.point_b += s.lambda[k] * s.v[k].b;
  }
  result.distance = result.overlap ? 0.0 : v.norm();
  return result;
}

}  // namespace pickplace::motion::internal
