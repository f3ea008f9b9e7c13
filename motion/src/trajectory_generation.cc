#include "pickplace/motion/trajectory_generation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "internal/polynomial.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"

namespace pickplace::motion {
namespace {

using internal::Poly;

// Waypoints closer than this in every joint are one waypoint [rad].
constexpr double kRepeatTolerance = 1e-12;
// A segment may exceed a limit by this relative amount (rounding of the time scaling).
constexpr double kLimitTolerance = 1e-9;
// Position limits may be exceeded by this much [rad] (waypoints on a limit, rounding).
constexpr double kPositionTolerance = 1e-9;
// Rest-to-rest profiles: peak velocity = kV * distance / T, peak acceleration = kA * d / T^2.
// Cubic 3 s^2 - 2 s^3: kV = 1.5, kA = 6. Quintic 10 s^3 - 15 s^4 + 6 s^5: kV = 15 / 8,
// kA = 10 / sqrt(3).
constexpr double kCubicPeakVelocity = 1.5;
constexpr double kCubicPeakAcceleration = 6.0;
constexpr double kQuinticPeakVelocity = 1.875;
constexpr double kQuinticPeakAcceleration = 5.773502691896258;
// Rounds of scaling all durations together before giving up on nonzero boundary velocities.
constexpr int kUniformScalingRounds = 8;
// Durations are nudged up by this factor so that rounding leaves the peaks at or below the limit.
constexpr double kStretchMargin = 1.0 + 1e-12;
// A segment whose busiest joint uses less than this fraction of its limit is retimed faster.
constexpr double kShrinkBelow = 0.999;

struct Limits {
  JointVector velocity;
  JointVector acceleration;
};

struct Problem {
  const RobotModel* model;
  TrajectoryProfile mode;
  Limits limits;
  std::vector<JointVector> q;  // waypoints
  std::vector<bool> stop;      // per waypoint; the two ends are always "boundary" points
  JointVector v_start, v_end;
};

// Knot velocities for PCHIP (kCubic, kQuintic).
void PchipVelocities(const Problem& p, const std::vector<double>& T, std::vector<JointVector>* v) {
  const int n = static_cast<int>(p.q.size());
  v->assign(n, JointVector::Zero());
  (*v)[0] = p.v_start;
  (*v)[n - 1] = p.v_end;
  for (int k = 1; k + 1 < n; ++k) {
    if (p.stop[k]) continue;
    const double h0 = T[k - 1];
    const double h1 = T[k];
    for (int j = 0; j < kNumJoints; ++j) {
      const double m0 = (p.q[k][j] - p.q[k - 1][j]) / h0;
      const double m1 = (p.q[k + 1][j] - p.q[k][j]) / h1;
      if (m0 * m1 <= 0.0) continue;  // the joint turns back (or rests): stop it there
      const double w1 = 2.0 * h1 + h0;
      const double w2 = h1 + 2.0 * h0;
      const double vel = (w1 + w2) / (w1 / m0 + w2 / m1);
      // Lowering |v| keeps the segment monotone (Fritsch-Carlson region contains the origin).
      (*v)[k][j] = std::clamp(vel, -p.limits.velocity[j], p.limits.velocity[j]);
    }
  }
}

// Knot velocities of the C2 cubic spline, clamped at the ends and at every stop (each run between
// stops is one spline): h_k v_(k-1) + 2 (h_(k-1) + h_k) v_k + h_(k-1) v_(k+1)
//   = 3 (h_k m_(k-1) + h_(k-1) m_k), solved with the Thomas algorithm per joint.
void SplineVelocities(const Problem& p, const std::vector<double>& T, std::vector<JointVector>* v) {
  const int n = static_cast<int>(p.q.size());
  v->assign(n, JointVector::Zero());
  (*v)[0] = p.v_start;
  (*v)[n - 1] = p.v_end;
  int run_start = 0;
  for (int k = 1; k < n; ++k) {
    if (!(k == n - 1 || p.stop[k])) continue;
    const int a = run_start;  // clamped ends of this run
    const int b = k;
    const int m = b - a - 1;  // unknowns
    if (m > 0) {
      std::vector<double> sub(m), diag(m), sup(m), rhs(m);
      for (int j = 0; j < kNumJoints; ++j) {
        for (int i = 0; i < m; ++i) {
          const int kk = a + 1 + i;
          const double h0 = T[kk - 1];
          const double h1 = T[kk];
          const double m0 = (p.q[kk][j] - p.q[kk - 1][j]) / h0;
          const double m1 = (p.q[kk + 1][j] - p.q[kk][j]) / h1;
          sub[i] = h1;
          diag[i] = 2.0 * (h0 + h1);
          sup[i] = h0;
          rhs[i] = 3.0 * (h1 * m0 + h0 * m1);
        }
        rhs[0] -= sub[0] * (*v)[a][j];
        rhs[m - 1] -= sup[m - 1] * (*v)[b][j];
        // Forward sweep (diagonally dominant: no pivoting needed).
        for (int i = 1; i < m; ++i) {
          const double w = sub[i] / diag[i - 1];
          diag[i] -= w * sup[i - 1];
          rhs[i] -= w * rhs[i - 1];
        }
        (*v)[a + m][j] = rhs[m - 1] / diag[m - 1];
        for (int i = m - 2; i >= 0; --i) {
          (*v)[a + 1 + i][j] = (rhs[i] - sup[i] * (*v)[a + 2 + i][j]) / diag[i];
        }
      }
    }
    run_start = k;
  }
}

TrajectorySegment CubicSegment(const JointVector& q0, const JointVector& q1, const JointVector& v0,
                               const JointVector& v1, double T) {
  TrajectorySegment s;
  s.duration = T;
  for (int j = 0; j < kNumJoints; ++j) {
    const double d = q1[j] - q0[j];
    s.c[j][0] = q0[j];
    s.c[j][1] = v0[j];
    s.c[j][2] = (3.0 * d / T - 2.0 * v0[j] - v1[j]) / T;
    s.c[j][3] = (-2.0 * d / T + v0[j] + v1[j]) / (T * T);
  }
  return s;
}

// Quintic with the given end velocities and zero end accelerations.
TrajectorySegment QuinticSegment(const JointVector& q0, const JointVector& q1,
                                 const JointVector& v0, const JointVector& v1, double T) {
  TrajectorySegment s;
  s.duration = T;
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  for (int j = 0; j < kNumJoints; ++j) {
    const double d = q1[j] - q0[j];
    s.c[j][0] = q0[j];
    s.c[j][1] = v0[j];
    s.c[j][3] = (20.0 * d - (8.0 * v1[j] + 12.0 * v0[j]) * T) / (2.0 * T3);
    s.c[j][4] = (-30.0 * d + (14.0 * v1[j] + 16.0 * v0[j]) * T) / (2.0 * T4);
    s.c[j][5] = (12.0 * d - 6.0 * (v1[j] + v0[j]) * T) / (2.0 * T5);
  }
  return s;
}

// max over joints of max(peak |qd| / v_max, sqrt(peak |qdd| / a_max)): the factor by which the
// segment's duration must grow to respect both limits (when velocities scale with it).
double SegmentRatio(const TrajectorySegment& s, const Limits& limits, TrajectoryProfile mode) {
  double ratio = 0.0;
  const double T = s.duration;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& c = s.c[j];
    double v_peak = 0.0, a_peak = 0.0;
    if (mode != TrajectoryProfile::kQuintic) {
      // qd = c1 + 2 c2 t + 3 c3 t^2 (extremum at its vertex), qdd linear (extremes at the ends).
      v_peak = std::max(std::abs(c[1]), std::abs(c[1] + 2.0 * c[2] * T + 3.0 * c[3] * T * T));
      if (c[3] != 0.0) {
        const double tv = -c[2] / (3.0 * c[3]);
        if (tv > 0.0 && tv < T) v_peak = std::max(v_peak, std::abs(c[1] + c[2] * tv));
      }
      a_peak = std::max(std::abs(2.0 * c[2]), std::abs(2.0 * c[2] + 6.0 * c[3] * T));
    } else {
      Poly p{};
      std::copy(c.begin(), c.end(), p.begin());
      const Poly v = internal::Derivative(p, 5);
      v_peak = internal::MaxAbsOn(v, 4, 0.0, T);
      a_peak = internal::MaxAbsOn(internal::Derivative(v, 4), 3, 0.0, T);
    }
    ratio =
        std::max({ratio, v_peak / limits.velocity[j], std::sqrt(a_peak / limits.acceleration[j])});
  }
  return ratio;
}

// Lowest and highest position of each joint over the segment.
void SegmentRange(const TrajectorySegment& s, JointVector* lo, JointVector* hi) {
  for (int j = 0; j < kNumJoints; ++j) {
    Poly c{};
    std::copy(s.c[j].begin(), s.c[j].end(), c.begin());
    internal::RangeOn(c, kMaxPolynomialDegree, 0.0, s.duration, &(*lo)[j], &(*hi)[j]);
  }
}

std::vector<TrajectorySegment> Build(const Problem& p, const std::vector<double>& T) {
  std::vector<JointVector> v;
  if (p.mode == TrajectoryProfile::kCubicSpline) {
    SplineVelocities(p, T, &v);
  } else {
    PchipVelocities(p, T, &v);
  }
  std::vector<TrajectorySegment> segments(T.size());
  double t0 = 0.0;
  for (size_t k = 0; k < T.size(); ++k) {
    segments[k] = p.mode == TrajectoryProfile::kQuintic
                      ? QuinticSegment(p.q[k], p.q[k + 1], v[k], v[k + 1], T[k])
                      : CubicSegment(p.q[k], p.q[k + 1], v[k], v[k + 1], T[k]);
    segments[k].t0 = t0;
    t0 += T[k];
  }
  return segments;
}

std::vector<double> RestToRestDurations(const Problem& p) {
  const bool quintic = p.mode == TrajectoryProfile::kQuintic;
  const double kv = quintic ? kQuinticPeakVelocity : kCubicPeakVelocity;
  const double ka = quintic ? kQuinticPeakAcceleration : kCubicPeakAcceleration;
  std::vector<double> T(p.q.size() - 1, 0.0);
  for (size_t k = 0; k + 1 < p.q.size(); ++k) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double d = std::abs(p.q[k + 1][j] - p.q[k][j]);
      T[k] = std::max(
          {T[k], kv * d / p.limits.velocity[j], std::sqrt(ka * d / p.limits.acceleration[j])});
    }
    T[k] *= kStretchMargin;
  }
  return T;
}

// Times `p` to the limits; false when boundary velocities make it impossible.
bool Time(const Problem& p, int max_iterations, std::vector<double>* T_out,
          std::vector<TrajectorySegment>* out, int* iterations) {
  std::vector<double> T = RestToRestDurations(p);
  const bool rest_to_rest = p.v_start.isZero() && p.v_end.isZero();
  const auto over = [&](const std::vector<TrajectorySegment>& segments, double* worst) {
    bool any = false;
    *worst = 0.0;
    for (const TrajectorySegment& s : segments) {
      const double r = SegmentRatio(s, p.limits, p.mode);
      *worst = std::max(*worst, r);
      any |= r > 1.0 + kLimitTolerance;
    }
    return any;
  };
  // Stretch the segments over a limit, recomputing the velocities each round.
  for (*iterations = 0; *iterations < max_iterations; ++*iterations) {
    *out = Build(p, T);
    bool changed = false;
    for (size_t k = 0; k < T.size(); ++k) {
      const double r = SegmentRatio((*out)[k], p.limits, p.mode);
      // Over a limit: stretch. Well under every limit (its neighbours' stretching lowered its
      // knot velocities): shrink back, so that the timing stays tight.
      if (r > 1.0 + kLimitTolerance || (r > 0.0 && r < kShrinkBelow)) {
        T[k] *= r * kStretchMargin;
        changed = true;
      }
    }
    if (!changed) {
      *T_out = T;
      return true;
    }
  }
  // Scale every duration together: with zero boundary velocities every velocity scales by 1/s.
  for (int round = 0; round < kUniformScalingRounds; ++round) {
    *out = Build(p, T);
    double worst = 0.0;
    if (!over(*out, &worst)) {
      *T_out = T;
      return true;
    }
    const double s = rest_to_rest ? worst * kStretchMargin : 2.0;
    for (double& t : T) t *= s;
  }
  *out = Build(p, T);
  double worst = 0.0;
  *T_out = T;
  return !over(*out, &worst);
}

void CheckLimits(const RobotModel& model, const JointVector& q, const std::string& what) {
  if (!model.WithinLimits(q, kPositionTolerance)) {
    throw Error(
        fmt::format("trajectory: {} ({:.3f}, {:.3f}, {:.3f}) deg is outside the joint limits", what,
                    RadToDeg(q[0]), RadToDeg(q[1]), RadToDeg(q[2])));
  }
}

Limits ScaledLimits(const RobotModel& model, const TrajectoryOptions& options) {
  Limits limits;
  for (int j = 0; j < kNumJoints; ++j) {
    limits.velocity[j] = model.joint(j).max_velocity * options.velocity_scale;
    limits.acceleration[j] = model.joint(j).max_acceleration * options.acceleration_scale;
  }
  return limits;
}

void ValidateOptions(const TrajectoryOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("TrajectoryOptions: " + why);
}

}  // namespace

const char* ToString(TrajectoryProfile profile) {
  switch (profile) {
    case TrajectoryProfile::kCubic:
      return "cubic";
    case TrajectoryProfile::kCubicSpline:
      return "spline";
    case TrajectoryProfile::kQuintic:
      return "quintic";
  }
  return "?";
}

const char* ToString(TrajectoryTermination termination) {
  switch (termination) {
    case TrajectoryTermination::kSuccess:
      return "success";
    case TrajectoryTermination::kLeavesJointLimits:
      return "leaves joint limits";
    case TrajectoryTermination::kTimingFailed:
      return "timing failed";
  }
  return "?";
}

bool TrajectoryOptions::IsValid(std::string* why) const {
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0)) {
    *why = fmt::format("velocity_scale must be in (0, 1], got {}", velocity_scale);
    return false;
  }
  if (!(acceleration_scale > 0.0 && acceleration_scale <= 1.0)) {
    *why = fmt::format("acceleration_scale must be in (0, 1], got {}", acceleration_scale);
    return false;
  }
  if (!start_velocity.allFinite() || !end_velocity.allFinite()) {
    *why = "start_velocity and end_velocity must be finite";
    return false;
  }
  if (max_timing_iterations < 0) {
    *why = fmt::format("max_timing_iterations must be >= 0, got {}", max_timing_iterations);
    return false;
  }
  return true;
}

TrajectorySummary MakeTrajectory(const RobotModel& model, const std::vector<JointVector>& waypoints,
                                 const TrajectoryOptions& options, const std::vector<bool>& stops) {
  ValidateOptions(options);
  if (waypoints.empty()) throw Error("trajectory: no waypoints");
  if (!stops.empty() && stops.size() != waypoints.size()) {
    throw Error(
        fmt::format("trajectory: {} stop flags for {} waypoints", stops.size(), waypoints.size()));
  }
  Problem p;
  p.model = &model;
  p.mode = options.profile;
  p.limits = ScaledLimits(model, options);
  p.v_start = options.start_velocity;
  p.v_end = options.end_velocity;
  for (int j = 0; j < kNumJoints; ++j) {
    for (const double v : {p.v_start[j], p.v_end[j]}) {
      if (std::abs(v) > p.limits.velocity[j] * (1.0 + kLimitTolerance)) {
        throw Error(
            fmt::format("trajectory: boundary velocity {:.3f} deg/s of {} exceeds its limit "
                        "{:.3f} deg/s",
                        RadToDeg(v), model.joint(j).name, RadToDeg(p.limits.velocity[j])));
      }
    }
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (!waypoints[i].allFinite())
      throw Error(fmt::format("trajectory: waypoint {} is not finite", i));
    CheckLimits(model, waypoints[i], fmt::format("waypoint {}", i));
    if (!p.q.empty() && (waypoints[i] - p.q.back()).cwiseAbs().maxCoeff() <= kRepeatTolerance) {
      if (!stops.empty() && stops[i]) p.stop.back() = true;
      continue;
    }
    p.q.push_back(waypoints[i]);
    p.stop.push_back(!stops.empty() && stops[i]);
  }
  TrajectorySummary result;
  if (p.q.size() < 2) {
    // No motion: an empty trajectory at the waypoint.
    result.waypoints = p.q;
    result.stops = p.stop;
    return result;
  }
  // Retimed until no segment leaves the joint limits; each failing segment's ends become stops,
  // which makes it monotone between its (in-limit) waypoints.
  for (;;) {
    std::vector<double> T;
    std::vector<TrajectorySegment> segments;
    if (!Time(p, options.max_timing_iterations, &T, &segments, &result.timing_iterations)) {
      result.termination = TrajectoryTermination::kTimingFailed;
      result.message = "no segment durations honour the boundary velocities within the limits";
      return result;
    }
    bool added = false;
    bool boundary_failure = false;
    const int n = static_cast<int>(p.q.size());
    for (int k = 0; k + 1 < n; ++k) {
      JointVector lo, hi;
      SegmentRange(segments[k], &lo, &hi);
      if (model.WithinLimits(lo, kPositionTolerance) &&
          model.WithinLimits(hi, kPositionTolerance)) {
        continue;
      }
      for (const int w : {k, k + 1}) {
        if (w == 0 || w == n - 1) {
          const JointVector& v = w == 0 ? p.v_start : p.v_end;
          if (!v.isZero()) boundary_failure = true;
          continue;
        }
        if (!p.stop[w]) {
          p.stop[w] = true;
          added = true;
        }
      }
    }
    if (!added) {
      if (boundary_failure) {
        result.termination = TrajectoryTermination::kLeavesJointLimits;
        result.message = "the start or end velocity carries a joint past its position limit";
        return result;
      }
      result.trajectory = JointTrajectory(std::move(segments));
      result.waypoints = p.q;
      result.stops = p.stop;
      return result;
    }
  }
}

JointTrajectory UniformSplineCurve(const std::vector<JointVector>& knots) {
  if (knots.size() < 2) return JointTrajectory();
  Problem p;
  p.mode = TrajectoryProfile::kCubicSpline;
  p.q = knots;
  p.stop.assign(knots.size(), false);
  p.v_start.setZero();
  p.v_end.setZero();
  return JointTrajectory(Build(p, std::vector<double>(knots.size() - 1, 1.0)));
}

TrajectorySummary MakeUniformSplineTrajectory(const RobotModel& model,
                                              const std::vector<JointVector>& knots,
                                              const TrajectoryOptions& options) {
  ValidateOptions(options);
  if (knots.empty()) throw Error("trajectory: no knots");
  for (size_t i = 0; i < knots.size(); ++i) {
    if (!knots[i].allFinite()) throw Error(fmt::format("trajectory: knot {} is not finite", i));
    CheckLimits(model, knots[i], fmt::format("knot {}", i));
  }
  TrajectorySummary result;
  result.waypoints = knots;
  result.stops.assign(knots.size(), false);
  if (knots.size() < 2) return result;
  Problem p;
  p.model = &model;
  p.mode = TrajectoryProfile::kCubicSpline;
  p.limits = ScaledLimits(model, options);
  p.q = knots;
  p.stop.assign(knots.size(), false);
  p.v_start.setZero();
  p.v_end.setZero();
  // With every duration h, velocities scale as 1/h and accelerations as 1/h^2: time the curve at
  // h = 1 and scale once.
  std::vector<double> T(knots.size() - 1, 1.0);
  double worst = 0.0;
  for (const TrajectorySegment& s : Build(p, T)) {
    worst = std::max(worst, SegmentRatio(s, p.limits, p.mode));
  }
  if (!(worst > 0.0)) return result;  // all knots equal: no motion
  for (double& t : T) t = worst * kStretchMargin;
  result.trajectory = JointTrajectory(Build(p, T));
  JointVector lo, hi;
  result.trajectory.PositionRange(&lo, &hi);
  if (!model.WithinLimits(lo, kPositionTolerance) || !model.WithinLimits(hi, kPositionTolerance)) {
    result.termination = TrajectoryTermination::kLeavesJointLimits;
    result.message = "the spline through the knots overshoots a joint limit";
  }
  return result;
}

}  // namespace pickplace::motion
