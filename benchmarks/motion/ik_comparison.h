// The workload both sides of the IK comparison solve: the RBE3001, 10,000 random reachable
// targets (FK of random in-limit configurations) and one fixed random seed configuration.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/testing/motion_models.h"

namespace pickplace::motion::bench {

inline constexpr int kComparisonTargets = 10000;
inline constexpr uint64_t kComparisonSeed = 20261213;
// Benchmark function names the report pairs up to print the speed ratio.
inline constexpr const char* kAnalyticComparison = "BM_IkComparison_Analytic";
inline constexpr const char* kKdlComparison = "BM_IkComparison_KdlLma";
// A solve counts as successful when FK of its answer is this close to the target [mm].
inline constexpr double kAnalyticSuccessTolerance = 1e-9;

inline const RobotModel& Rbe3001() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

struct IkComparisonSet {
  JointVector q_seed;  // initial guess for the numeric solver, current configuration for ours
  std::vector<Eigen::Vector3d> targets;
};

inline const IkComparisonSet& ComparisonSet() {
  static const IkComparisonSet set = [] {
    std::mt19937_64 rng(kComparisonSeed);
    IkComparisonSet s;
    s.q_seed = testing::RandomWithinLimits(Rbe3001(), rng);
    s.targets.reserve(kComparisonTargets);
    for (int i = 0; i < kComparisonTargets; ++i) {
      s.targets.push_back(ToolPosition(Rbe3001(), testing::RandomWithinLimits(Rbe3001(), rng)));
    }
    return s;
  }();
  return set;
}

}  // namespace pickplace::motion::bench
