// Robot models and random joint configurations shared by the motion tests.
#pragma once

#include <numbers>
#include <random>
#include <string>

#include "pickplace/core/units.h"
#include "pickplace/core/yaml.h"
#include "pickplace/motion/robot_model.h"

namespace pickplace::testing {

// A yaw-pitch-pitch arm that exercises every constant of the closed form the RBE3001 leaves at
// zero: a tilted and rotated base row, a shoulder offset a1, a lateral tool offset
// w = d2 + d3, upward pitch axes (alpha = +90), unequal links (so the shoulder is unreachable),
// non-zero theta offsets and a tilted tool frame.
inline constexpr const char* kSkewedArmYaml = R"(
name: skewed
dh:
  - {theta_offset_deg: 30, d_mm: 70, a_mm: 15, alpha_deg: 12}
  - {joint: A, theta_offset_deg: 20, d_mm: 35, a_mm: 12, alpha_deg: 90}
  - {joint: B, theta_offset_deg: -60, d_mm: 8, a_mm: 120, alpha_deg: 0}
  - {joint: C, theta_offset_deg: 45, d_mm: -3, a_mm: 80, alpha_deg: 25}
joints:
  - {name: A, limits_deg: [-150, 150], max_velocity_deg_s: 60, max_acceleration_deg_s2: 200}
  - {name: B, limits_deg: [-100, 120], max_velocity_deg_s: 60, max_acceleration_deg_s2: 200}
  - {name: C, limits_deg: [-160, 170], max_velocity_deg_s: 60, max_acceleration_deg_s2: 200}
gripper: {command_range: [10, 200], open_command: 20, closed_command: 190}
collision:
  clearance_mm: 2
  self_clearance_mm: 1
  column_radius_mm: 20
  upper_arm_radius_mm: 12
  forearm_radius_mm: 10
  forearm_end_mm: -20
  gripper_box: {center_mm: [-15, 3, 0], size_mm: [30, 20, 25]}
)";

inline motion::RobotModel SkewedArm() {
  return motion::RobotModel::FromYaml(YamlNode::LoadString(kSkewedArmYaml, "skewed.yaml"));
}

// Uniform within the joint limits.
inline motion::JointVector RandomWithinLimits(const motion::RobotModel& model,
                                              std::mt19937_64& rng) {
  motion::JointVector q;
  for (int i = 0; i < motion::kNumJoints; ++i) {
    q[i] = std::uniform_real_distribution<double>(model.joint(i).min, model.joint(i).max)(rng);
  }
  return q;
}

// Uniform over (-pi, pi] per joint, limits ignored.
inline motion::JointVector RandomAngles(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  return motion::JointVector(angle(rng), angle(rng), angle(rng));
}

inline motion::JointVector Deg(double q1, double q2, double q3) {
  return motion::JointVector(DegToRad(q1), DegToRad(q2), DegToRad(q3));
}

}  // namespace pickplace::testing
