// Independent dense checks of what the planners produce, shared by the planning and primitive
// tests: a path or trajectory is sampled finely and every sample must be valid (joint limits and
// every margin). The library certifies motions continuously; these checks do not rely on it.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pickplace/core/units.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/trajectory.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::testing {

// Largest joint motion between two dense samples [rad] (a quarter degree).
inline const double kDenseStep = DegToRad(0.25);

// Whether every sample of the path, joined as `curve` says, is valid; on failure
// `why` names the sample.
inline bool DenselyValid(const motion::CollisionChecker& checker,
                         const std::vector<motion::JointVector>& path, motion::PathCurve curve,
                         std::string* why) {
  const auto check = [&](const motion::JointVector& q, double at) {
    if (checker.IsValid(q)) return true;
    *why = ::testing::PrintToString(at) + ": " + checker.Describe(checker.Clearance(q));
    return false;
  };
  if (path.empty()) {
    *why = "empty path";
    return false;
  }
  if (curve == motion::PathCurve::kLinear) {
    for (size_t k = 0; k + 1 < path.size(); ++k) {
      const motion::JointVector d = path[k + 1] - path[k];
      const int n = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / kDenseStep)));
      for (int i = 0; i <= n; ++i) {
        if (!check(path[k] + d * (static_cast<double>(i) / n), k + double(i) / n)) return false;
      }
    }
    return true;
  }
  const motion::JointTrajectory spline = motion::UniformSplineCurve(path);
  const motion::JointVector speed = spline.MaxSpeed(0.0, spline.duration());
  const int n =
      std::max(1, static_cast<int>(std::ceil(speed.maxCoeff() * spline.duration() / kDenseStep)));
  for (int i = 0; i <= n; ++i) {
    const double s = spline.duration() * i / n;
    if (!check(spline.Position(s), s)) return false;
  }
  return true;
}

// The same for a timed trajectory, sampled so that no joint moves more than kDenseStep between
// samples.
inline bool DenselyValid(const motion::CollisionChecker& checker,
                         const motion::JointTrajectory& trajectory, std::string* why) {
  if (trajectory.empty()) return checker.IsValid(trajectory.Start());
  const motion::JointVector speed = trajectory.MaxSpeed(0.0, trajectory.duration());
  const int n = std::max(
      1, static_cast<int>(std::ceil(speed.maxCoeff() * trajectory.duration() / kDenseStep)));
  for (int i = 0; i <= n; ++i) {
    const double t = trajectory.duration() * i / n;
    const motion::JointVector q = trajectory.Position(t);
    if (!checker.IsValid(q)) {
      *why = "t = " + ::testing::PrintToString(t) + " s: " + checker.Describe(checker.Clearance(q));
      return false;
    }
  }
  return true;
}

// A timed trajectory within the velocity and acceleration limits (exact peaks).
inline void ExpectWithinDynamicLimits(const motion::RobotModel& model,
                                      const motion::JointTrajectory& trajectory) {
  const motion::TrajectoryPeaks peaks = trajectory.Peaks();
  for (int j = 0; j < motion::kNumJoints; ++j) {
    EXPECT_LE(peaks.velocity[j], model.joint(j).max_velocity * (1 + 1e-7)) << "joint " << j;
    EXPECT_LE(peaks.acceleration[j], model.joint(j).max_acceleration * (1 + 1e-7)) << "joint " << j;
  }
}

}  // namespace pickplace::testing
