#include "pickplace/motion/cartesian_line.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// Shorter lines are no motion at all [mm].
constexpr double kMinLength = 1e-9;
// Durations are nudged up by this factor so rounding leaves the peaks at or below the limits.
constexpr double kStretchMargin = 1.0 + 1e-12;

double DistanceToSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - t * ab).norm();
}

// Knots of the line at equal steps of tau, for a duration of 1 s.
struct Knots {
  std::vector<JointVector> q, qd;
};

LineSummary Fail(LineTermination termination, std::string message) {
  LineSummary r;
  r.termination = termination;
  r.message = std::move(message);
  return r;
}

}  // namespace

const char* ToString(LineTermination termination) {
  switch (termination) {
    case LineTermination::kSuccess:
      return "success";
    case LineTermination::kUnreachable:
      return "unreachable";
    case LineTermination::kOutsideLimits:
      return "outside limits";
    case LineTermination::kBranchChange:
      return "branch change";
    case LineTermination::kToleranceNotMet:
      return "tolerance not met";
  }
  return "?";
}

bool LineOptions::IsValid(std::string* why) const {
  if (!(tolerance_mm > 0.0)) {
    *why = fmt::format("tolerance_mm must be > 0, got {}", tolerance_mm);
    return false;
  }
  if (initial_intervals < 1 || max_intervals < initial_intervals) {
    *why = fmt::format("need 1 <= initial_intervals <= max_intervals, got {} and {}",
                       initial_intervals, max_intervals);
    return false;
  }
  if (samples_per_interval < 1) {
    *why = fmt::format("samples_per_interval must be >= 1, got {}", samples_per_interval);
    return false;
  }
  if (!(velocity_scale > 0.0 && velocity_scale <= 1.0) ||
      !(acceleration_scale > 0.0 && acceleration_scale <= 1.0)) {
    *why = "velocity_scale and acceleration_scale must be in (0, 1]";
    return false;
  }
  if (!(max_knot_step_rad > 0.0)) {
    *why = fmt::format("max_knot_step_rad must be > 0, got {}", max_knot_step_rad);
    return false;
  }
  return ivk.IsValid(why);
}

LineSummary StraightLine(const RobotModel& model, const JointVector& q_start, const Vector3d& p_end,
                         const LineOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("LineOptions: " + why);
  if (!q_start.allFinite() || !model.WithinLimits(q_start)) {
    throw Error(
        fmt::format("straight line: start ({:.3f}, {:.3f}, {:.3f}) deg is outside the "
                    "joint limits",
                    RadToDeg(q_start[0]), RadToDeg(q_start[1]), RadToDeg(q_start[2])));
  }
  if (!p_end.allFinite()) throw Error("straight line: the end point is not finite");
  const Vector3d p_start = ToolPosition(model, q_start);
  const Vector3d delta = p_end - p_start;
  LineSummary result;
  result.q_end = q_start;
  if (delta.norm() < kMinLength) return result;

  // The branch q_start is on.
  const IkSummary start_ik = SolveIk(model, p_start, q_start);
  if (start_ik.num_solutions == 0) {
    return Fail(LineTermination::kUnreachable, "the start's own tool position has no IK solution");
  }
  const IkSolution* own = &start_ik.solutions[0];
  for (const IkSolution& s : start_ik.Solutions()) {
    if ((s.q - q_start).norm() < (own->q - q_start).norm()) own = &s;
  }
  // An end out of reach says so directly (coarse knots would first see the joints jump near the
  // boundary of the workspace).
  if (const IkSummary end_ik = SolveIk(model, p_end, q_start); end_ik.num_solutions == 0) {
    return Fail(LineTermination::kUnreachable,
                fmt::format("the end ({:.1f}, {:.1f}, {:.1f}) mm: {}", p_end.x(), p_end.y(),
                            p_end.z(), end_ik.message));
  }
  const BaseBranch base = own->base;
  const ElbowBranch elbow = own->elbow;

  const auto tool_at = [&](double tau) {
    const double s = tau * tau * (3.0 - 2.0 * tau);
    return p_start + s * delta;
  };
  // Builds the knots for `n` intervals; fails with a reason when the line leaves the branch.
  const auto make_knots = [&](int n, Knots* k, LineSummary* failure) {
    k->q.assign(n + 1, JointVector::Zero());
    k->qd.assign(n + 1, JointVector::Zero());
    k->q[0] = q_start;
    for (int i = 1; i <= n; ++i) {
      const double tau = static_cast<double>(i) / n;
      const Vector3d p = i == n ? p_end : tool_at(tau);
      const IkSummary ik = SolveIk(model, p, k->q[i - 1]);
      const IkSolution* pick = nullptr;
      bool on_branch_outside_limits = false;
      for (const IkSolution& s : ik.Solutions()) {
        if (s.base != base || s.elbow != elbow) continue;
        if (!s.within_limits()) {
          on_branch_outside_limits = true;
          continue;
        }
        pick = &s;
        break;
      }
      const std::string where = fmt::format("at ({:.1f}, {:.1f}, {:.1f}) mm", p.x(), p.y(), p.z());
      if (pick == nullptr) {
        *failure =
            ik.num_solutions == 0 ? Fail(LineTermination::kUnreachable, where + ": " + ik.message)
            : on_branch_outside_limits
                ? Fail(LineTermination::kOutsideLimits,
                       where + ": the start's IK branch needs joint angles outside the limits")
                : Fail(LineTermination::kBranchChange,
                       where + ": the start's IK branch does not reach this point");
        return false;
      }
      if ((pick->q - k->q[i - 1]).cwiseAbs().maxCoeff() > options.max_knot_step_rad) {
        *failure =
            Fail(LineTermination::kBranchChange, where + ": the joints would jump (singularity)");
        return false;
      }
      k->q[i] = pick->q;
    }
    // Tool velocity for a 1 s traversal: sdot = 6 tau (1 - tau).
    for (int i = 1; i < n; ++i) {
      const double tau = static_cast<double>(i) / n;
      k->qd[i] =
          InverseVelocity(model, k->q[i], 6.0 * tau * (1.0 - tau) * delta, options.ivk).q_dot;
    }
    return true;
  };
  // Hermite segments for knots timed over `duration` [s] (velocities given for 1 s).
  const auto build = [&](const Knots& k, double duration) {
    const int n = static_cast<int>(k.q.size()) - 1;
    const double h = duration / n;
    std::vector<TrajectorySegment> segments(n);
    for (int i = 0; i < n; ++i) {
      TrajectorySegment& s = segments[i];
      s.t0 = i * h;
      s.duration = h;
      for (int j = 0; j < kNumJoints; ++j) {
        const double d = k.q[i + 1][j] - k.q[i][j];
        const double v0 = k.qd[i][j] / duration;
        const double v1 = k.qd[i + 1][j] / duration;
        s.c[j][0] = k.q[i][j];
        s.c[j][1] = v0;
        s.c[j][2] = (3.0 * d / h - 2.0 * v0 - v1) / h;
        s.c[j][3] = (-2.0 * d / h + v0 + v1) / (h * h);
      }
    }
    return JointTrajectory(std::move(segments));
  };

  for (int n = options.initial_intervals; n <= options.max_intervals; n *= 2) {
    Knots knots;
    LineSummary failure;
    if (!make_knots(n, &knots, &failure)) return failure;
    const JointTrajectory unit = build(knots, 1.0);
    // Deviation from the line (independent of the duration).
    double deviation = 0.0;
    const int samples = n * options.samples_per_interval;
    for (int i = 0; i <= samples; ++i) {
      const double t = static_cast<double>(i) / samples;
      deviation = std::max(
          deviation, DistanceToSegment(ToolPosition(model, unit.Position(t)), p_start, p_end));
    }
    result.max_deviation_mm = deviation;
    result.intervals = n;
    if (deviation > options.tolerance_mm) continue;
    // The duration that puts the busiest joint at its limit: velocity ~ 1/T, acceleration ~ 1/T^2.
    const TrajectoryPeaks peaks = unit.Peaks();
    double duration = 0.0;
    for (int j = 0; j < kNumJoints; ++j) {
      duration = std::max(
          {duration, peaks.velocity[j] / (model.joint(j).max_velocity * options.velocity_scale),
           std::sqrt(peaks.acceleration[j] /
                     (model.joint(j).max_acceleration * options.acceleration_scale))});
    }
    result.trajectory = build(knots, duration * kStretchMargin);
    result.q_end = knots.q.back();
    // Between in-limit knots a Hermite segment can still bulge past a limit.
    JointVector lo, hi;
    result.trajectory.PositionRange(&lo, &hi);
    if (!model.WithinLimits(lo, kJointLimitTolerance) ||
        !model.WithinLimits(hi, kJointLimitTolerance)) {
      return Fail(LineTermination::kOutsideLimits,
                  "the joint path between knots passes a joint limit on this branch");
    }
    return result;
  }
  result.termination = LineTermination::kToleranceNotMet;
  result.message = fmt::format("{} knot intervals still leave the line by {:.3f} mm (> {:.3f})",
                               result.intervals, result.max_deviation_mm, options.tolerance_mm);
  return result;
}

}  // namespace pickplace::motion
