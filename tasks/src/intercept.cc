#include "pickplace/tasks/intercept.h"

#include <fmt/format.h>

#include <cmath>

#include "pickplace/core/error.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/jacobian.h"

namespace pickplace::tasks {
namespace {

using motion::JointVector;

// The duration search stops when its bracket is this narrow [s].
constexpr double kDurationResolutionS = 1e-4;
// Arrival times are scanned in steps of this before the bisection [s]: finer than the feasible
// windows' width, coarse enough to cost little (a 2 s reach takes 200 evaluations of 1-2 us).
constexpr double kScanStepS = 0.01;
// The arrival velocity uses at most this share of a joint's velocity limit: a ball faster than
// the arm can follow there is followed at that speed.
constexpr double kArrivalSpeedFraction = 0.8;
// Rounding slack on the limits when checking a candidate (relative).
constexpr double kLimitSlack = 1e-9;

// Whether one joint's cubic stays within the limits.
bool JointWithin(double q0, double v0, double q1, double v1, double vmax, double amax, double T) {
  const double d = q1 - q0;
  const double c2 = (3.0 * d - (2.0 * v0 + v1) * T) / (T * T);
  const double c3 = (-2.0 * d + (v0 + v1) * T) / (T * T * T);
  // The acceleration is linear in time: its extremes are at the ends.
  const double a0 = 2.0 * c2;
  const double a1 = 2.0 * c2 + 6.0 * c3 * T;
  const double amax_s = amax * (1.0 + kLimitSlack);
  if (std::abs(a0) > amax_s || std::abs(a1) > amax_s) return false;
  const double vmax_s = vmax * (1.0 + kLimitSlack);
  if (std::abs(v0) > vmax_s || std::abs(v1) > vmax_s) return false;
  if (c3 != 0.0) {
    const double tau = -c2 / (3.0 * c3);
    if (tau > 0.0 && tau < T && std::abs(v0 - c2 * c2 / (3.0 * c3)) > vmax_s) return false;
  }
  return true;
}

bool AllWithin(const JointVector& q0, const JointVector& v0, const JointVector& q1,
               const JointVector& v1, const JointVector& vmax, const JointVector& amax, double T) {
  for (int j = 0; j < motion::kNumJoints; ++j) {
    if (!JointWithin(q0[j], v0[j], q1[j], v1[j], vmax[j], amax[j], T)) return false;
  }
  return true;
}

}  // namespace

bool InterceptOptions::IsValid(std::string* why) const {
  const auto fail = [&](std::string message) {
    if (why) *why = "InterceptOptions::" + message;
    return false;
  };
  if (!(hover_height_mm >= 0.0 && std::isfinite(hover_height_mm))) {
    return fail(fmt::format("hover_height_mm must be >= 0, got {}", hover_height_mm));
  }
  if (!(limit_scale > 0.0 && limit_scale <= 1.0)) {
    return fail(fmt::format("limit_scale must be in (0, 1], got {}", limit_scale));
  }
  if (!(follow_s >= 0.0 && std::isfinite(follow_s))) {
    return fail(fmt::format("follow_s must be >= 0, got {}", follow_s));
  }
  if (!(min_duration_s > 0.0 && max_duration_s > min_duration_s && std::isfinite(max_duration_s))) {
    return fail(fmt::format("need 0 < min_duration_s < max_duration_s, got {} and {}",
                            min_duration_s, max_duration_s));
  }
  return true;
}

const char* ToString(InterceptTermination termination) {
  switch (termination) {
    case InterceptTermination::kSuccess:
      return "success";
    case InterceptTermination::kUnreachable:
      return "unreachable";
    case InterceptTermination::kNoTiming:
      return "no timing";
  }
  return "?";
}

motion::TrajectorySegment HermiteSegment(const JointVector& q0, const JointVector& v0,
                                         const JointVector& q1, const JointVector& v1,
                                         double duration_s) {
  motion::TrajectorySegment s;
  s.duration = duration_s;
  const double T = duration_s;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const double d = q1[j] - q0[j];
    s.c[j][0] = q0[j];
    s.c[j][1] = v0[j];
    s.c[j][2] = (3.0 * d - (2.0 * v0[j] + v1[j]) * T) / (T * T);
    s.c[j][3] = (-2.0 * d + (v0[j] + v1[j]) * T) / (T * T * T);
  }
  return s;
}

bool FastestHermiteDuration(const JointVector& q0, const JointVector& v0, const JointVector& q1,
                            const JointVector& v1, const JointVector& vmax, const JointVector& amax,
                            double min_s, double max_s, double* duration_s) {
  if (AllWithin(q0, v0, q1, v1, vmax, amax, min_s)) {
    *duration_s = min_s;
    return true;
  }
  // Grow the duration until it fits, then bisect between the last misfit and the fit (feasibility
  // need not be monotone over all durations; the first feasible one found this way is kept).
  double lo = min_s;
  double hi = min_s;
  while (true) {
    hi = std::min(2.0 * hi, max_s);
    if (AllWithin(q0, v0, q1, v1, vmax, amax, hi)) break;
    if (hi >= max_s) return false;
    lo = hi;
  }
  while (hi - lo > kDurationResolutionS) {
    const double mid = 0.5 * (lo + hi);
    (AllWithin(q0, v0, q1, v1, vmax, amax, mid) ? hi : lo) = mid;
  }
  *duration_s = hi;
  return true;
}

namespace {

// Where each joint's cubic from (q0, v0) over T stays: inside the joint limits.
bool WithinPositionLimits(const motion::RobotModel& model, const JointVector& q0,
                          const JointVector& v0, const JointVector& q1, const JointVector& v1,
                          double T) {
  const motion::JointTrajectory cubic({HermiteSegment(q0, v0, q1, v1, T)});
  JointVector lo, hi;
  cubic.PositionRange(&lo, &hi);
  return model.WithinLimits(lo, motion::kJointLimitTolerance) &&
         model.WithinLimits(hi, motion::kJointLimitTolerance);
}

struct Reach {
  JointVector q1 = JointVector::Zero();
  JointVector v1 = JointVector::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double duration_s = 0.0;
};

}  // namespace

InterceptPlan PlanIntercept(const motion::RobotModel& model, const ArmMotionState& arm,
                            const BallState& ball, const InterceptOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(why);
  InterceptPlan plan;
  JointVector vmax, amax;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    vmax[j] = options.limit_scale * model.joint(j).max_velocity;
    amax[j] = options.limit_scale * model.joint(j).max_acceleration;
  }
  bool reachable = false;
  // Whether a cubic from (q0, v0) at t0 over `duration_s` arrives above the ball's place then,
  // with its velocity, within every limit.
  const auto fits = [&](const JointVector& q0, const JointVector& v0, double t0, double duration_s,
                        Reach* reach) -> bool {
    const double arrive = t0 + duration_s;
    const Eigen::Vector3d p_ball = ball.p_base + (arrive - ball.t_s) * ball.velocity_base;
    const Eigen::Vector3d target = p_ball + Eigen::Vector3d(0.0, 0.0, options.hover_height_mm);
    const motion::IkSummary ik = motion::SolveIk(model, target, q0);
    const motion::IkSolution* best = ik.Best();
    if (best == nullptr) {
      if (!reachable) {
        plan.tool_target_base = target;
        plan.message = fmt::format("above the ball at ({:.1f}, {:.1f}, {:.1f}) mm: {}", target.x(),
                                   target.y(), target.z(), ik.message);
      }
      return false;
    }
    reachable = true;
    const motion::IvkResult ivk = motion::InverseVelocity(model, best->q, ball.velocity_base);
    // Arriving at a joint's full speed leaves the cubic no room: its velocity peaks past the end
    // value. Scaled as a whole, the arrival velocity keeps its direction.
    JointVector v = ivk.q_dot;
    const double over = (v.cwiseAbs().array() / (kArrivalSpeedFraction * vmax.array())).maxCoeff();
    if (over > 1.0) v /= over;
    if (!AllWithin(q0, v0, best->q, v, vmax, amax, duration_s)) return false;
    if (!WithinPositionLimits(model, q0, v0, best->q, v, duration_s)) return false;
    *reach = Reach{best->q, v, target, duration_s};
    return true;
  };
  // The earliest arrival that fits from (q0, v0) at t0: scanned in steps, then bisected (the
  // target moves with the arrival time, so that time is searched directly).
  const auto earliest = [&](const JointVector& q0, const JointVector& v0, double t0,
                            Reach* reach) -> bool {
    double lo = options.min_duration_s, hi = lo;
    if (fits(q0, v0, t0, lo, reach)) return true;
    while (true) {
      hi = std::min(hi + kScanStepS, options.max_duration_s);
      if (fits(q0, v0, t0, hi, reach)) break;
      if (hi >= options.max_duration_s) return false;
      lo = hi;
    }
    Reach candidate;
    while (hi - lo > kDurationResolutionS) {
      const double mid = 0.5 * (lo + hi);
      if (fits(q0, v0, t0, mid, &candidate)) {
        hi = mid;
        *reach = candidate;
      } else {
        lo = mid;
      }
    }
    return true;
  };

  std::vector<motion::TrajectorySegment> segments;
  Reach reach;
  double t_reach = 0.0;  // where the reaching cubic starts in the trajectory [s]
  if (!earliest(arm.q, arm.qd, arm.t_s, &reach)) {
    if (!reachable) {
      plan.termination = InterceptTermination::kUnreachable;
      return plan;
    }
    // One cubic cannot turn the arm round in time when its velocity opposes the one it must
    // arrive with over a short way (the cubic's single inflection overshoots the velocity
    // limit): brake to rest at full deceleration first, then reach from rest.
    double brake = options.min_duration_s;
    for (int j = 0; j < motion::kNumJoints; ++j)
      brake = std::max(brake, std::abs(arm.qd[j]) / amax[j]);
    const JointVector q_rest = arm.q + 0.5 * brake * arm.qd;
    if (!earliest(q_rest, JointVector::Zero(), arm.t_s + brake, &reach) ||
        !model.WithinLimits(q_rest, motion::kJointLimitTolerance)) {
      plan.termination = InterceptTermination::kNoTiming;
      plan.message = fmt::format(
          "no cubic within the limits gets there while the ball is within reach (up to {:.1f} s)",
          options.max_duration_s);
      return plan;
    }
    segments.push_back(HermiteSegment(arm.q, arm.qd, q_rest, JointVector::Zero(), brake));
    segments.push_back(
        HermiteSegment(q_rest, JointVector::Zero(), reach.q1, reach.v1, reach.duration_s));
    segments.back().t0 = brake;
    t_reach = brake;
  } else {
    segments.push_back(HermiteSegment(arm.q, arm.qd, reach.q1, reach.v1, reach.duration_s));
  }
  plan.tool_target_base = reach.target;
  plan.message.clear();
  plan.reach_s = t_reach + reach.duration_s;
  const JointVector& q1 = reach.q1;
  const JointVector& v1 = reach.v1;
  // Follow at constant joint velocity, no farther than the joint limits.
  double follow = options.follow_s;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    if (v1[j] > 0.0) follow = std::min(follow, (model.joint(j).max - q1[j]) / v1[j]);
    if (v1[j] < 0.0) follow = std::min(follow, (model.joint(j).min - q1[j]) / v1[j]);
  }
  if (follow > kDurationResolutionS) {
    motion::TrajectorySegment f;
    f.t0 = plan.reach_s;
    f.duration = follow;
    for (int j = 0; j < motion::kNumJoints; ++j) {
      f.c[j][0] = q1[j];
      f.c[j][1] = v1[j];
    }
    segments.push_back(f);
  }
  plan.trajectory = motion::JointTrajectory(std::move(segments));
  return plan;
}

}  // namespace pickplace::tasks
