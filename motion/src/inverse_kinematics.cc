#include "pickplace/motion/inverse_kinematics.h"

#include <fmt/format.h>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"

namespace pickplace::motion {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// More than any squared distance between two wrapped configurations (3 pi^2): added to the sort
// key of solutions outside the limits, it orders them after every solution within; candidates
// that do not exist (one elbow solution only, or out of reach) sort after both.
constexpr double kOutsideLimitsPenalty = 4.0 * kPi * kPi;
constexpr double kNoSolutionKey = 4.0 * kOutsideLimitsPenalty;

// To (-pi, pi] for a in (-3 pi, 3 pi].
double Wrap(double a) {
  a = a > kPi ? a - kTwoPi : a;
  return a <= -kPi ? a + kTwoPi : a;
}

// Any finite angle to [-pi, pi]; std::remainder is slow, and current angles are usually in range.
double WrapAnyAngle(double a) { return std::abs(a) <= kPi ? a : std::remainder(a, kTwoPi); }

// The two-link problem in the pitch plane, the tool at (u, v) from the shoulder, up to the three
// angles it needs: phi = atan2(v, u), psi = atan2(k2, k1) and th3 = atan2(s3, c3). Then
// th2 = phi -+ psi for th3 = +-|th3|: the complex number u + i v times (k1 -+ i k2),
// k1 = a2 + a3 cos(th3), k2 = a3 sin(th3).
struct PlanarProblem {
  double u = 0.0;          // the tool's offset from the shoulder along the base direction [mm]
  double v = 0.0;          // ... along the base axis, times sigma [mm]
  double distance2 = 0.0;  // squared distance from the shoulder [mm^2]
  double c3 = 1.0;
  double s3 = 0.0;  // >= 0
  double k1 = 1.0;
  double k2 = 0.0;
  int count = 0;  // solutions: 2, 1 when both elbows coincide, 0 out of reach
  bool shoulder_free = false;
};

PlanarProblem SetUpPlanar(const ArmGeometry& g, double u, double v, const IkOptions& options) {
  PlanarProblem p;
  p.u = u;
  p.v = v;
  p.distance2 = u * u + v * v;
  const double too_far = g.a2 + g.a3 + options.reach_tolerance_mm;
  const double too_close = std::max(0.0, std::abs(g.a2 - g.a3) - options.reach_tolerance_mm);
  if (p.distance2 > too_far * too_far || p.distance2 < too_close * too_close) {
    return p;  // count = 0: out of reach in this branch
  }
  if (p.distance2 <= options.free_angle_tolerance_mm * options.free_angle_tolerance_mm) {
    // Folded onto the shoulder (a2 = a3): any shoulder angle works; the caller keeps the current.
    p.shoulder_free = true;
    p.c3 = -1.0;
    p.count = 1;
    return p;
  }
  p.c3 = std::clamp((p.distance2 - g.a2 * g.a2 - g.a3 * g.a3) / (2.0 * g.a2 * g.a3), -1.0, 1.0);
  // (1 - c)(1 + c) keeps precision near a straight or folded arm, where c3 -> +-1.
  p.s3 = std::sqrt((1.0 - p.c3) * (1.0 + p.c3));
  p.k1 = g.a2 + g.a3 * p.c3;
  p.k2 = g.a3 * p.s3;
  p.count = p.s3 > 0.0 ? 2 : 1;
  return p;
}

// The four angles of one base branch: the base angle and (phi, psi, th3) in the pitch plane.
struct BranchAngles {
  double base = 0.0;
  double phi = 0.0;
  double psi = 0.0;
  double th3 = 0.0;
};

BranchAngles Angles(double base_y, double base_x, const PlanarProblem& p) {
  return {std::atan2(base_y, base_x), std::atan2(p.v, p.u), std::atan2(p.k2, p.k1),
          std::atan2(p.s3, p.c3)};
}

std::string FormatTarget(const Eigen::Vector3d& p) {
  return fmt::format("target ({:.3f}, {:.3f}, {:.3f}) mm", p.x(), p.y(), p.z());
}

[[gnu::cold, gnu::noinline]] std::string OutOfReachMessage(const RobotModel& model,
                                                           const Eigen::Vector3d& p_base,
                                                           double front_distance2,
                                                           double back_distance2) {
  const double min_reach = model.MinPlanarReach();
  const double max_reach = model.MaxPlanarReach();
  const double front_distance = std::sqrt(front_distance2);
  const double back_distance = std::sqrt(back_distance2);
  const std::string distance =
      front_distance == back_distance
          ? fmt::format("{:.3f} mm", front_distance)
          : fmt::format("{:.3f} mm (front) and {:.3f} mm (back)", front_distance, back_distance);
  return fmt::format(
      "{} is out of reach: it lies {} from the shoulder, the arm reaches {:.3f} to "
      "{:.3f} mm",
      FormatTarget(p_base), distance, min_reach, max_reach);
}

[[gnu::cold, gnu::noinline]] std::string LateralOffsetMessage(const Eigen::Vector3d& p_base,
                                                              double axis_distance, double w) {
  return fmt::format(
      "{} is out of reach: it lies {:.3f} mm from the base axis, inside the arm's lateral offset "
      "of {:.3f} mm",
      FormatTarget(p_base), axis_distance, std::abs(w));
}

[[gnu::cold, gnu::noinline]] std::string OutsideLimitsMessage(const RobotModel& model,
                                                              const Eigen::Vector3d& p_base,
                                                              const IkSummary& result) {
  std::string text = fmt::format("{} needs joint angles outside the limits:", FormatTarget(p_base));
  const char* solution_separator = " ";
  for (const IkSolution& s : result.Solutions()) {
    text += fmt::format("{}{} {} (", solution_separator, ToString(s.base), ToString(s.elbow));
    solution_separator = "; ";
    const char* joint_separator = "";
    for (int i = 0; i < kNumJoints; ++i) {
      if ((s.limit_violations & (1u << i)) == 0) continue;
      const JointSpec& j = model.joint(i);
      text += fmt::format("{}{} = {:.2f} deg outside [{:g}, {:g}]", joint_separator, j.name,
                          RadToDeg(s.q[i]), RadToDeg(j.min), RadToDeg(j.max));
      joint_separator = ", ";
    }
    text += ")";
  }
  return text;
}

[[gnu::cold, gnu::noinline]] void ThrowNotFinite(const Eigen::Vector3d& p_base,
                                                 const JointVector& q_current) {
  throw Error(
      fmt::format("inverse kinematics: target ({}, {}, {}) mm and current joints ({}, {}, "
                  "{}) rad must be finite",
                  p_base.x(), p_base.y(), p_base.z(), q_current[0], q_current[1], q_current[2]));
}

}  // namespace

const char* ToString(IkTermination termination) {
  switch (termination) {
    case IkTermination::kSuccess:
      return "success";
    case IkTermination::kOutOfReach:
      return "out_of_reach";
    case IkTermination::kOutsideJointLimits:
      return "outside_joint_limits";
  }
  return "unknown";
}

const char* ToString(BaseBranch branch) { return branch == BaseBranch::kFront ? "front" : "back"; }

const char* ToString(ElbowBranch branch) {
  return branch == ElbowBranch::kUp ? "elbow_up" : "elbow_down";
}

bool IkOptions::IsValid(std::string* why) const {
  const auto fail = [why](const char* text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (!(reach_tolerance_mm >= 0.0) || !std::isfinite(reach_tolerance_mm)) {
    return fail("reach_tolerance_mm must be finite and >= 0");
  }
  if (!(limit_tolerance_rad >= 0.0) || !std::isfinite(limit_tolerance_rad)) {
    return fail("limit_tolerance_rad must be finite and >= 0");
  }
  if (!(free_angle_tolerance_mm >= 0.0) || !std::isfinite(free_angle_tolerance_mm)) {
    return fail("free_angle_tolerance_mm must be finite and >= 0");
  }
  return true;
}

int IkSummary::NumWithinLimits() const {
  int n = 0;
  for (const IkSolution& s : Solutions()) n += s.within_limits() ? 1 : 0;
  return n;
}

const IkSolution* IkSummary::Best() const {
  return num_solutions > 0 && solutions[0].within_limits() ? &solutions[0] : nullptr;
}

std::string IkSummary::BriefReport() const {
  std::string text = fmt::format("{}: {} of {} solutions within the joint limits",
                                 ToString(termination), NumWithinLimits(), num_solutions);
  if (base_angle_free) text += ", base angle kept (target on the base axis)";
  if (shoulder_angle_free) text += ", shoulder angle kept (target at the shoulder)";
  if (!message.empty()) text += "; " + message;
  return text;
}

IkSummary SolveIk(const RobotModel& model, const Eigen::Vector3d& p_base,
                  const JointVector& q_current, const IkOptions& options) {
  assert(options.IsValid(nullptr));
  if (!p_base.allFinite() || !q_current.allFinite()) ThrowNotFinite(p_base, q_current);
  const ArmGeometry& g = model.geometry();
  IkSummary result;

  const Eigen::Vector3d p_1 = g.base_R_1.transpose() * (p_base - g.base_t_1);
  const double x1 = p_1.x();
  const double y1 = p_1.y();
  const double v = g.sigma * (p_1.z() - g.d1);
  const double axis_distance2 = x1 * x1 + y1 * y1;
  const double lateral = g.sigma * g.w;

  // The tool's signed distance U out along the base angle's direction (front: U >= 0), and the
  // atan2 arguments of the base angle th1 = atan2(U y1 + sigma w x1, U x1 - sigma w y1).
  double radial = 0.0;
  double base_y = y1;
  double base_x = x1;
  if (g.w == 0.0 &&
      axis_distance2 <= options.free_angle_tolerance_mm * options.free_angle_tolerance_mm) {
    // On the base axis: keep the current base angle (atan2(sin, cos) returns it, wrapped).
    result.base_angle_free = true;
    const double th1 = q_current[0] + g.theta_offset[0];
    base_y = std::sin(th1);
    base_x = std::cos(th1);
    radial = x1 * base_x + y1 * base_y;
  } else if (g.w == 0.0) {
    radial = std::sqrt(axis_distance2);
  } else {
    const double axis_distance = std::sqrt(axis_distance2);
    if (axis_distance < std::abs(g.w) - options.reach_tolerance_mm) {
      result.message = LateralOffsetMessage(p_base, axis_distance, g.w);
      return result;
    }
    radial = std::sqrt(std::max(0.0, axis_distance2 - g.w * g.w));
    base_y = radial * y1 + lateral * x1;
    base_x = radial * x1 - lateral * y1;
  }

  // The back branch (U -> -U) has its own base angle and pitch-plane problem.
  const std::array<PlanarProblem, 2> planar = {SetUpPlanar(g, radial - g.a1, v, options),
                                               SetUpPlanar(g, -radial - g.a1, v, options)};
  const double back_y = result.base_angle_free ? -base_y : -radial * y1 + lateral * x1;
  const double back_x = result.base_angle_free ? -base_x : -radial * x1 - lateral * y1;
  const std::array<BranchAngles, 2> angles = {Angles(base_y, base_x, planar[0]),
                                              Angles(back_y, back_x, planar[1])};
  result.shoulder_angle_free = planar[0].shoulder_free || planar[1].shoulder_free;
  result.num_solutions = planar[0].count + planar[1].count;
  if (result.num_solutions == 0) {
    result.message = OutOfReachMessage(model, p_base, planar[0].distance2, planar[1].distance2);
    return result;
  }

  // Four candidates, c = 2 * branch + elbow (th3 = +|th3| for elbow 0, -|th3| for elbow 1), each
  // with its limit flags and a sort key: within the limits first, then nearest to the current
  // configuration.
  const double th2_current = WrapAnyAngle(q_current[1] + g.theta_offset[1]);
  const JointVector q_reference(WrapAnyAngle(q_current[0]), WrapAnyAngle(q_current[1]),
                                WrapAnyAngle(q_current[2]));
  std::array<IkSolution, kMaxIkSolutions> candidates;
  std::array<double, kMaxIkSolutions> key{};
  for (int b = 0; b < 2; ++b) {
    const BranchAngles& a = angles[b];
    const PlanarProblem& p = planar[b];
    // In the arm's plane (r, h) = (u, sigma v) the elbow is left of the shoulder-to-tool line
    // when sigma sin(th3) < 0; that side is "above" for a tool in front of the shoulder (u >= 0).
    // Elbow 0 has sin(th3) >= 0, so it is the elbow-up solution when u >= 0 and sigma < 0, or
    // u < 0 and sigma > 0.
    const bool first_up = (p.u >= 0.0) == (g.sigma < 0.0);
    for (int e = 0; e < 2; ++e) {
      const double sign = e == 0 ? 1.0 : -1.0;
      const double th2 = p.shoulder_free ? th2_current : a.phi - sign * a.psi;
      const double th3 = p.shoulder_free ? kPi : sign * a.th3;
      IkSolution& s = candidates[2 * b + e];
      s.q = JointVector(Wrap(a.base - g.theta_offset[0]), Wrap(th2 - g.theta_offset[1]),
                        Wrap(th3 - g.theta_offset[2]));
      s.base = b == 0 ? BaseBranch::kFront : BaseBranch::kBack;
      s.elbow = (e == 0) == first_up ? ElbowBranch::kUp : ElbowBranch::kDown;
      s.limit_violations = model.LimitViolations(s.q, options.limit_tolerance_rad);
      double distance2 = 0.0;
      for (int i = 0; i < kNumJoints; ++i) {
        const double d = Wrap(s.q[i] - q_reference[i]);
        distance2 += d * d;
      }
      key[2 * b + e] = e >= p.count              ? kNoSolutionKey
                       : s.limit_violations != 0 ? distance2 + kOutsideLimitsPenalty
                                                 : distance2;
    }
  }
  // A stable sort by key: candidates that do not exist rank last.
  std::array<int, kMaxIkSolutions> order = {0, 1, 2, 3};
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return key[i] < key[j]; });
  for (int i = 0; i < kMaxIkSolutions; ++i) result.solutions[i] = candidates[order[i]];

  if (result.solutions[0].within_limits()) {
    result.termination = IkTermination::kSuccess;
  } else {
    result.termination = IkTermination::kOutsideJointLimits;
    result.message = OutsideLimitsMessage(model, p_base, result);
  }
  return result;
}

}  // namespace pickplace::motion
