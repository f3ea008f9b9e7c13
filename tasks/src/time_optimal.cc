#include "pickplace/tasks/time_optimal.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pickplace::tasks {
namespace {

using motion::JointVector;

// Below this path length between samples the path is standing still [rad].
constexpr double kStillRad = 1e-12;

}  // namespace

double TimeOptimalDuration(const motion::JointTrajectory& trajectory,
                           const motion::RobotModel& model, int grid_points) {
  if (trajectory.empty() || grid_points < 2) return 0.0;
  // Samples of the path, parameterised by its joint-space arc length s.
  const double T = trajectory.duration();
  std::vector<JointVector> q(grid_points);
  for (int i = 0; i < grid_points; ++i) q[i] = trajectory.Position(T * i / (grid_points - 1));
  std::vector<double> s(grid_points, 0.0);
  for (int i = 1; i < grid_points; ++i) s[i] = s[i - 1] + (q[i] - q[i - 1]).norm();
  if (s.back() < kStillRad) return 0.0;
  // Path derivatives q'(s) and q''(s) by finite differences.
  const int n = grid_points;
  std::vector<JointVector> dq(n), ddq(n);
  for (int i = 0; i < n; ++i) {
    const int a = std::max(i - 1, 0), b = std::min(i + 1, n - 1);
    const double ds = s[b] - s[a];
    dq[i] = ds > kStillRad ? JointVector((q[b] - q[a]) / ds) : JointVector::Zero();
  }
  for (int i = 0; i < n; ++i) {
    const int a = std::max(i - 1, 0), b = std::min(i + 1, n - 1);
    const double ds = s[b] - s[a];
    ddq[i] = ds > kStillRad ? JointVector((dq[b] - dq[a]) / ds) : JointVector::Zero();
  }
  // Limits on x = sdot^2: from the velocity limits x <= min (v_j / |q'_j|)^2, and the
  // acceleration limits |q'_j sddot + q''_j x| <= a_j bound sddot = x' / 2 given x.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> x_max(n, inf);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < motion::kNumJoints; ++j) {
      const double v = model.joint(j).max_velocity, a = model.joint(j).max_acceleration;
      if (std::abs(dq[i][j]) > 0) x_max[i] = std::min(x_max[i], std::pow(v / dq[i][j], 2));
      // With sddot = 0 the centripetal term alone must fit: |q''_j| x <= a_j.
      if (std::abs(ddq[i][j]) > 0) x_max[i] = std::min(x_max[i], a / std::abs(ddq[i][j]));
    }
  }
  // The range of sddot allowed at x on sample i.
  const auto accel_range = [&](int i, double x, double* lo, double* hi) {
    *lo = -inf;
    *hi = inf;
    for (int j = 0; j < motion::kNumJoints; ++j) {
      const double a = model.joint(j).max_acceleration;
      const double d = dq[i][j];
      if (std::abs(d) < kStillRad) continue;
      const double c = ddq[i][j] * x;
      const double r1 = (-a - c) / d, r2 = (a - c) / d;
      *lo = std::max(*lo, std::min(r1, r2));
      *hi = std::min(*hi, std::max(r1, r2));
    }
  };
  // Backward pass from rest at the end (maximum deceleration), then forward from rest at the
  // start (maximum acceleration), each capped by the other and the limit curve.
  std::vector<double> x(n, 0.0);
  std::vector<double> back(n, 0.0);
  for (int i = n - 2; i >= 0; --i) {
    double lo, hi;
    accel_range(i + 1, back[i + 1], &lo, &hi);
    const double decel = std::max(-lo, 0.0);
    back[i] = std::min(x_max[i], back[i + 1] + 2.0 * decel * (s[i + 1] - s[i]));
  }
  for (int i = 1; i < n; ++i) {
    double lo, hi;
    accel_range(i - 1, x[i - 1], &lo, &hi);
    const double accel = std::max(hi, 0.0);
    x[i] = std::min({back[i], x_max[i], x[i - 1] + 2.0 * accel * (s[i] - s[i - 1])});
  }
  // Time: ds / sdot with the mean speed over each interval.
  double t = 0.0;
  for (int i = 1; i < n; ++i) {
    const double v = 0.5 * (std::sqrt(x[i - 1]) + std::sqrt(x[i]));
    const double ds = s[i] - s[i - 1];
    if (ds < kStillRad) continue;
    if (v <= 0.0) return inf;  // a stop inside the path: cannot happen with positive limits
    t += ds / v;
  }
  return t;
}

}  // namespace pickplace::tasks
