// Analytic inverse kinematics for a tool position: every solution, each flagged within the joint
// limits or not, and a reason when no solution within the limits exists.
//
//   const IkSummary ik = SolveIk(model, p_base, q_current);
//   if (const IkSolution* best = ik.Best()) Move(best->q);   // within limits, nearest q_current
//   else spdlog::warn("{}", ik.message);                       // out of reach / outside limits
//
// Derivation (constants in ArmGeometry). With the target p1 in frame T1, the pitch plane is
// v = sigma (z1 - d1) high and U = +-sqrt(x1^2 + y1^2 - w^2) out along the base angle's direction,
// so the base angle has two branches: kFront (U >= 0, the tool on the side the base faces) and
// kBack (U < 0, reaching over the base axis). Base angle: th1 = atan2(U y1 + sigma w x1,
// U x1 - sigma w y1). In the pitch plane the tool sits at (u, v) = (U - a1, v) from the shoulder;
// the law of cosines gives cos(th3) = (u^2 + v^2 - a2^2 - a3^2) / (2 a2 a3), th3 = +-acos, two
// elbow branches, and then th2 = atan2(v, u) -+ atan2(k2, k1), k1 = a2 + a3 cos(th3),
// k2 = a3 |sin(th3)|: the direction to the target minus the angle between it and the upper arm.
// Joint angles are q_i = th_i - theta_offset_i wrapped to (-pi, pi].
//
// Degenerate targets are handled deliberately: on the base axis (x1 = y1 = 0 with w = 0) the base
// angle is free and the current one is kept; at the shoulder (possible when a2 = a3) the shoulder
// angle is free and the current one is kept. Both are reported in IkSummary.
#pragma once

#include <array>
#include <span>
#include <string>

#include "pickplace/motion/robot_model.h"

namespace pickplace::motion {

enum class IkTermination {
  kSuccess,             // at least one solution lies within the joint limits
  kOutOfReach,          // no joint angles put the tool there (too far, too close, or within
                        // the lateral offset around the base axis)
  kOutsideJointLimits,  // solutions exist, but every one violates a joint limit
};
const char* ToString(IkTermination termination);

// Which side of the base axis the tool is on, seen along the base angle's direction.
enum class BaseBranch { kFront, kBack };
// Whether the elbow lies above (kUp) or below (kDown) the straight line from the shoulder to the
// tool, seen from the side; "above" is along the base axis (the base frame's +z for the RBE3001).
enum class ElbowBranch { kUp, kDown };
const char* ToString(BaseBranch branch);
const char* ToString(ElbowBranch branch);

struct IkSolution {
  JointVector q = JointVector::Zero();  // [rad], each in (-pi, pi]
  BaseBranch base = BaseBranch::kFront;
  ElbowBranch elbow = ElbowBranch::kUp;
  unsigned limit_violations = 0;  // bit i set: joint i outside its limits (RobotModel)
  bool within_limits() const { return limit_violations == 0; }
};

inline constexpr int kMaxIkSolutions = 4;  // two base branches x two elbow branches

struct IkOptions {
  // Targets up to this far outside the reachable shell are put on it [mm]: absorbs rounding in
  // targets that came from forward kinematics at a fully stretched or folded arm.
  double reach_tolerance_mm = 1e-9;
  // Joint angles up to this far outside a limit still count as within it [rad] (rounding).
  double limit_tolerance_rad = 1e-9;
  // Closer than this to the base axis the base angle is free, closer than this to the shoulder
  // the shoulder angle is free [mm]; the current angle is kept. Keep it below the accuracy you
  // need: the tool then lands within this distance of the target.
  double free_angle_tolerance_mm = 1e-10;

  bool IsValid(std::string* why) const;
};

struct IkSummary {
  IkTermination termination = IkTermination::kOutOfReach;
  std::string message;  // why there is no solution within the limits; empty on success
  // Solutions, those within the limits first, each group nearest to q_current first.
  std::array<IkSolution, kMaxIkSolutions> solutions;
  int num_solutions = 0;
  bool base_angle_free = false;      // target on the base axis: q1 was kept from q_current
  bool shoulder_angle_free = false;  // target at the shoulder: q2 was kept from q_current

  std::span<const IkSolution> Solutions() const& {
    return {solutions.data(), size_t(num_solutions)};
  }
  // Not on a temporary: `for (auto& s : SolveIk(...).Solutions())` would dangle.
  std::span<const IkSolution> Solutions() const&& = delete;
  int NumWithinLimits() const;
  // The first solution within the limits (nearest q_current), or nullptr.
  const IkSolution* Best() const;
  // One line, e.g. "success: 1 of 4 solutions within the joint limits".
  std::string BriefReport() const;
};

// All joint configurations that put the tool origin at `p_base` [mm, base frame]. `q_current`
// [rad] decides free angles and the order of the solutions.
IkSummary SolveIk(const RobotModel& model, const Eigen::Vector3d& p_base,
                  const JointVector& q_current = JointVector::Zero(),
                  const IkOptions& options = IkOptions());

}  // namespace pickplace::motion
