#include "pickplace/motion/motion_plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pickplace/core/stopwatch.h"

namespace pickplace::motion {
namespace {

// DescribeFirstCollision samples at most this joint motion apart [rad] (a tenth of a degree),
// and at most this many samples.
constexpr double kDescribeStep = 0.1 * std::numbers::pi / 180.0;
constexpr int kMaxDescribeSamples = 100000;

}  // namespace

const char* ToString(MotionTermination termination) {
  switch (termination) {
    case MotionTermination::kSuccess:
      return "success";
    case MotionTermination::kPlanningFailed:
      return "planning failed";
    case MotionTermination::kTimingFailed:
      return "timing failed";
    case MotionTermination::kFinalCheckFailed:
      return "final check failed";
  }
  return "?";
}

bool IsTrajectoryValid(const CollisionChecker& checker, const JointTrajectory& trajectory,
                       double* last_valid) {
  if (last_valid != nullptr) *last_valid = 0.0;
  if (trajectory.empty()) return checker.IsValid(trajectory.Start());
  JointVector lo, hi;
  trajectory.PositionRange(&lo, &hi);
  if (!checker.robot().WithinLimits(lo, kJointLimitTolerance) ||
      !checker.robot().WithinLimits(hi, kJointLimitTolerance)) {
    return false;
  }
  // Segment by segment, so that the bisection depth is relative to each segment as it is to each
  // edge of a planned path (a shortcut edge may graze an obstacle by a hair).
  const auto position = [&](double t) { return trajectory.Position(t); };
  const auto speed = [&](double a, double b) { return trajectory.MaxSpeed(a, b); };
  for (const TrajectorySegment& s : trajectory.segments()) {
    double segment_valid = s.t0;
    const bool ok = checker.IsCurveValid(position, speed, s.t0, s.t0 + s.duration, &segment_valid);
    if (last_valid != nullptr) *last_valid = segment_valid;
    if (!ok) return false;
  }
  return true;
}

std::string DescribeFirstCollision(const CollisionChecker& checker,
                                   const JointTrajectory& trajectory, double from_s) {
  const double t0 = std::clamp(from_s, 0.0, trajectory.duration());
  const double span = trajectory.duration() - t0;
  const double travel = trajectory.MaxSpeed(t0, trajectory.duration()).maxCoeff() * span;
  const int n =
      std::clamp(static_cast<int>(std::ceil(travel / kDescribeStep)), 1, kMaxDescribeSamples);
  double closest_t = t0;
  ClearanceReport closest = checker.Clearance(trajectory.Position(t0));
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + span * i / n;
    const ClearanceReport r = checker.Clearance(trajectory.Position(t));
    if (r.clearance <= 0.0 || !r.within_limits) {
      return fmt::format("{} at t = {:.3f} s", checker.Describe(r), t);
    }
    if (r.clearance < closest.clearance) {
      closest = r;
      closest_t = t;
    }
  }
  return fmt::format("closest {} at t = {:.3f} s", checker.Describe(closest), closest_t);
}

MotionSummary TimePath(const CollisionChecker& checker, const PlanSummary& plan,
                       const TrajectoryOptions& options) {
  const Stopwatch clock;
  MotionSummary result;
  result.plan = plan;
  const auto done = [&](MotionTermination termination, std::string message) {
    result.termination = termination;
    result.message = std::move(message);
    result.timing_time_s = clock.ElapsedSeconds();
    return result;
  };
  if (!plan.ok()) return done(MotionTermination::kPlanningFailed, plan.message);
  const RobotModel& model = checker.robot();

  if (plan.curve == PathCurve::kUniformCubicSpline) {
    // The optimiser checked this very curve; timing scales it uniformly, the check confirms.
    TrajectorySummary timed = MakeUniformSplineTrajectory(model, plan.path, options);
    if (!timed.ok()) return done(MotionTermination::kTimingFailed, timed.message);
    result.trajectory = std::move(timed.trajectory);
    double last_valid = 0.0;
    if (!IsTrajectoryValid(checker, result.trajectory, &last_valid)) {
      return done(MotionTermination::kFinalCheckFailed,
                  fmt::format("the smoothed trajectory fails the final check: {}",
                              DescribeFirstCollision(checker, result.trajectory, last_valid)));
    }
    return done(MotionTermination::kSuccess, "");
  }

  std::vector<JointVector> waypoints = plan.path;
  std::vector<bool> stops;
  for (;;) {
    TrajectorySummary timed = MakeTrajectory(model, waypoints, options, stops);
    if (!timed.ok()) return done(MotionTermination::kTimingFailed, timed.message);
    double last_valid = 0.0;
    if (IsTrajectoryValid(checker, timed.trajectory, &last_valid)) {
      result.trajectory = std::move(timed.trajectory);
      return done(MotionTermination::kSuccess, "");
    }
    // The segment just past the certified prefix: run it along its straight line.
    waypoints = timed.waypoints;
    stops = timed.stops;
    const JointTrajectory& t = timed.trajectory;
    const int k = t.SegmentAt(std::min(last_valid, t.duration()));
    const int n = static_cast<int>(waypoints.size());
    bool added = false;
    for (const int w : {k, k + 1}) {
      if (w > 0 && w < n - 1 && !stops[w]) {
        stops[w] = true;
        added = true;
        ++result.stops_added;
      }
    }
    if (!added) {
      return done(MotionTermination::kFinalCheckFailed,
                  fmt::format("the timed trajectory fails the final check even along the "
                              "planned segment {}: {}",
                              k, DescribeFirstCollision(checker, t, last_valid)));
    }
  }
}

MotionSummary PlanMotion(Planner& planner, const CollisionChecker& checker,
                         const PlanningRequest& request, const TrajectoryOptions& options,
                         const Deadline& deadline) {
  return TimePath(checker, planner.Solve(request, deadline), options);
}

}  // namespace pickplace::motion
