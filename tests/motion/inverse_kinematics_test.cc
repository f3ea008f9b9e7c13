#include "pickplace/motion/inverse_kinematics.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "pickplace/core/error.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using testing::Deg;
using ::testing::HasSubstr;

constexpr double kFkOfIkTolerance = 1e-9;  // [mm], the goal
// Recovering q is as well conditioned as the arm: near a straight arm an error of eps in
// cos(th3) becomes sqrt(eps) in th3. Uniform samples stay far enough from it for this bound.
constexpr double kJointTolerance = 1e-7;  // [rad]
constexpr int kRoundTrips = 100000;

double JointError(const JointVector& a, const JointVector& b) {
  double worst = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    worst = std::max(worst, std::abs(std::remainder(a[i] - b[i], 2 * std::numbers::pi)));
  }
  return worst;
}

// Euclidean joint-space distance with each difference wrapped to [-pi, pi].
double JointDistance(const JointVector& a, const JointVector& b) {
  double sum = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    sum += std::pow(std::remainder(a[i] - b[i], 2 * std::numbers::pi), 2);
  }
  return std::sqrt(sum);
}

// Every solution reaches the target, carries the model's own limit flags and lies in (-pi, pi].
void ExpectSolutionsReach(const RobotModel& model, const IkSummary& ik, const Eigen::Vector3d& p) {
  for (const IkSolution& s : ik.Solutions()) {
    EXPECT_LT((ToolPosition(model, s.q) - p).norm(), kFkOfIkTolerance)
        << model.name() << " target " << p.transpose() << " q " << s.q.transpose();
    EXPECT_EQ(s.limit_violations, model.LimitViolations(s.q, IkOptions().limit_tolerance_rad));
    EXPECT_TRUE((s.q.array() > -std::numbers::pi).all() && (s.q.array() <= std::numbers::pi).all());
  }
}

class IkRoundTripTest : public ::testing::TestWithParam<const char*> {
 protected:
  RobotModel Model() const {
    return std::string(GetParam()) == "rbe3001" ? RobotModel::Load() : testing::SkewedArm();
  }
};

// IK(FK(q)) contains q, flagged within limits, for random in-limit q; FK of every solution
// returns to the target.
TEST_P(IkRoundTripTest, RecoversEveryInLimitConfiguration) {
  const RobotModel model = Model();
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  double worst_joint = 0.0;
  double worst_position = 0.0;
  int failures = 0;
  for (int n = 0; n < kRoundTrips; ++n) {
    const JointVector q = testing::RandomWithinLimits(model, rng);
    const JointVector q_current = testing::RandomWithinLimits(model, rng);
    const Eigen::Vector3d p = ToolPosition(model, q);
    const IkSummary ik = SolveIk(model, p, q_current);
    double best = std::numeric_limits<double>::infinity();
    for (const IkSolution& s : ik.Solutions()) {
      worst_position = std::max(worst_position, (ToolPosition(model, s.q) - p).norm());
      if (s.within_limits()) best = std::min(best, JointError(s.q, q));
    }
    // On the base axis the base angle is free; q1 then comes from q_current by design.
    if (ik.base_angle_free) continue;
    worst_joint = std::max(worst_joint, best);
    if (ik.termination != IkTermination::kSuccess || !(best <= kJointTolerance)) {
      if (++failures <= 5) {
        ADD_FAILURE() << "q " << q.transpose() << " target " << p.transpose() << ": "
                      << ToString(ik.termination) << " " << ik.message << " best error " << best;
      }
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_LT(worst_position, kFkOfIkTolerance);
  RecordProperty("worst_joint_error_rad", ::testing::PrintToString(worst_joint));
  RecordProperty("worst_position_error_mm", ::testing::PrintToString(worst_position));
}

// Random targets in a box around the workspace: every returned solution reaches its target; a
// target is out of reach exactly when no joint angles can reach it.
TEST_P(IkRoundTripTest, FkOfIkReachesRandomTargets) {
  const RobotModel model = Model();
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(-350.0, 350.0);
  int reachable = 0;
  for (int n = 0; n < 20000; ++n) {
    const Eigen::Vector3d p(coordinate(rng), coordinate(rng), coordinate(rng));
    const IkSummary ik = SolveIk(model, p);
    ExpectSolutionsReach(model, ik, p);
    EXPECT_EQ(ik.num_solutions == 0, ik.termination == IkTermination::kOutOfReach);
    EXPECT_EQ(ik.termination == IkTermination::kSuccess, ik.NumWithinLimits() > 0);
    EXPECT_EQ(ik.message.empty(), ik.termination == IkTermination::kSuccess);
    reachable += ik.num_solutions > 0 ? 1 : 0;
  }
  EXPECT_GT(reachable, 1000);
}

INSTANTIATE_TEST_SUITE_P(Models, IkRoundTripTest, ::testing::Values("rbe3001", "skewed"),
                         [](const auto& info) { return std::string(info.param); });

// The RBE3001's shoulder (the origin of T2, on the base axis: the arm has no offsets) and its
// reach (upper arm plus forearm), from the robot file's DH rows.
Eigen::Vector3d Shoulder(const RobotModel& model) {
  return ForwardKinematics(model, JointVector::Zero().eval())[2].translation();
}
double Reach(const RobotModel& model) { return model.dh(2).a + model.dh(3).a; }

// For the RBE3001 (no offsets) reachability has an independent answer: within the reach of the
// shoulder.
TEST(InverseKinematicsTest, ReachMatchesTheShoulderSphere) {
  const RobotModel model = RobotModel::Load();
  const Eigen::Vector3d shoulder = Shoulder(model);
  const double reach = Reach(model);
  ASSERT_EQ(shoulder.head<2>(), Eigen::Vector2d::Zero()) << "the shoulder is on the base axis";
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(-250.0, 250.0);
  for (int n = 0; n < 20000; ++n) {
    const Eigen::Vector3d p =
        shoulder + Eigen::Vector3d(coordinate(rng), coordinate(rng), coordinate(rng));
    const double distance = (p - shoulder).norm();
    if (std::abs(distance - reach) < 1e-6) continue;
    const IkSummary ik = SolveIk(model, p);
    EXPECT_EQ(ik.termination == IkTermination::kOutOfReach, distance > reach) << p.transpose();
  }
}

TEST(InverseKinematicsTest, KnownAnswers) {
  const RobotModel model = RobotModel::Load();
  {
    const IkSummary ik = SolveIk(model, {100, 0, 195});
    ASSERT_EQ(ik.termination, IkTermination::kSuccess);
    ASSERT_NE(ik.Best(), nullptr);
    EXPECT_LT(JointError(ik.Best()->q, JointVector::Zero()), 1e-12);
    EXPECT_EQ(ik.Best()->base, BaseBranch::kFront);
    EXPECT_EQ(ik.Best()->elbow, ElbowBranch::kUp);
    EXPECT_EQ(ik.num_solutions, 4);
    EXPECT_EQ(ik.NumWithinLimits(), 1);
    EXPECT_EQ(ik.BriefReport(), "success: 1 of 4 solutions within the joint limits");
  }
  {
    // Stretched forward at shoulder height: one elbow solution per base branch.
    const IkSummary ik = SolveIk(model, {200, 0, 95});
    ASSERT_NE(ik.Best(), nullptr);
    EXPECT_LT(JointError(ik.Best()->q, Deg(0, 90, -90)), 1e-7);
    EXPECT_EQ(ik.num_solutions, 2);
  }
  {
    // Turned left, reaching forward and down.
    const JointVector q = Deg(60, 70, 20);
    const IkSummary ik = SolveIk(model, ToolPosition(model, q));
    ASSERT_NE(ik.Best(), nullptr);
    EXPECT_LT(JointError(ik.Best()->q, q), 1e-12);
  }
}

TEST(InverseKinematicsTest, SolutionsWithinLimitsComeFirstNearestCurrentFirst) {
  const RobotModel model = testing::SkewedArm();
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (int n = 0; n < 2000; ++n) {
    const JointVector q_current = testing::RandomWithinLimits(model, rng);
    const Eigen::Vector3d p = ToolPosition(model, testing::RandomWithinLimits(model, rng));
    const IkSummary ik = SolveIk(model, p, q_current);
    for (int i = 1; i < ik.num_solutions; ++i) {
      const IkSolution& a = ik.solutions[i - 1];
      const IkSolution& b = ik.solutions[i];
      EXPECT_GE(a.within_limits(), b.within_limits());
      if (a.within_limits() == b.within_limits()) {
        EXPECT_LE(JointDistance(a.q, q_current), JointDistance(b.q, q_current) + 1e-12);
      }
    }
  }
}

// The elbow label against geometry: kUp puts the elbow on the +z side of the shoulder-tool line.
TEST(InverseKinematicsTest, ElbowUpMeansTheElbowIsAboveTheShoulderToolLine) {
  for (const RobotModel& model : {RobotModel::Load(), testing::SkewedArm()}) {
    const uint64_t seed = pickplace::testing::TestSeed();
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    int checked = 0;
    for (int n = 0; n < 2000; ++n) {
      const Eigen::Vector3d p = ToolPosition(model, testing::RandomAngles(rng));
      const IkSummary ik = SolveIk(model, p);
      for (const IkSolution& s : ik.Solutions()) {
        // Everything projected into the pitch plane (the skewed arm's links sit off it by d2, d3);
        // "up" is the base axis direction, T1's z, which lies in that plane.
        const LinkFrames<double> frames = ForwardKinematics(model, s.q);
        const Eigen::Vector3d axis = frames[2].linear().col(2);
        const auto in_plane = [&axis](const Eigen::Vector3d& x) -> Eigen::Vector3d {
          return x - x.dot(axis) * axis;
        };
        const Eigen::Vector3d line =
            in_plane(frames[kToolFrame].translation() - frames[2].translation()).normalized();
        const Eigen::Vector3d shoulder_to_elbow =
            in_plane(frames[3].translation() - frames[2].translation());
        Eigen::Vector3d up = in_plane(frames[1].linear().col(2));
        up -= up.dot(line) * line;
        if (up.norm() < 0.1) continue;  // line nearly along the base axis: label ill-defined
        const double height = shoulder_to_elbow.dot(up.normalized());
        if (std::abs(height) < 1e-6) continue;  // straight arm
        EXPECT_EQ(s.elbow == ElbowBranch::kUp, height > 0.0)
            << model.name() << " q " << s.q.transpose() << " " << ToString(s.base);
        ++checked;
      }
    }
    EXPECT_GT(checked, 1000) << model.name();
  }
}

TEST(InverseKinematicsTest, TargetBehindTheBaseUsesTheBackBranch) {
  const RobotModel model = RobotModel::Load();
  const JointVector q = Deg(0, -40, -40);  // leaning back: the tool is behind the base axis
  const Eigen::Vector3d p = ToolPosition(model, q);
  ASSERT_LT(p.x(), 0.0);
  const IkSummary ik = SolveIk(model, p);
  ASSERT_EQ(ik.termination, IkTermination::kSuccess);
  EXPECT_LT(JointError(ik.Best()->q, q), 1e-12);
  EXPECT_EQ(ik.Best()->base, BaseBranch::kBack);
  // The front branch turns the base to 180 deg, outside J1.
  for (const IkSolution& s : ik.Solutions()) {
    if (s.base == BaseBranch::kFront) {
      EXPECT_TRUE(s.limit_violations & 1u);
    }
  }
}

TEST(InverseKinematicsTest, BaseAxisKeepsTheCurrentBaseAngle) {
  const RobotModel model = RobotModel::Load();
  for (double q1_deg : {-60.0, 0.0, 25.0, 90.0}) {
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d(0, 0, 295), Eigen::Vector3d(0, 0, 250), Eigen::Vector3d(0, 0, 120)}) {
      const JointVector q_current = Deg(q1_deg, 10, 10);
      const IkSummary ik = SolveIk(model, p, q_current);
      EXPECT_TRUE(ik.base_angle_free);
      ASSERT_GT(ik.num_solutions, 0);
      ExpectSolutionsReach(model, ik, p);
      EXPECT_NEAR(ik.solutions[0].q[0], q_current[0], 1e-15) << p.transpose();
      if (p.z() == 295) {  // straight up: J3 at its lower limit
        ASSERT_EQ(ik.termination, IkTermination::kSuccess);
        EXPECT_LT(JointError(ik.Best()->q, Deg(q1_deg, 0, -90)), 1e-7);
      }
    }
  }
  // A hair off the axis the base angle is no longer free, and the answer is still exact.
  const Eigen::Vector3d near_axis(1e-7, -1e-7, 250);
  const IkSummary ik = SolveIk(model, near_axis, Deg(30, 0, 0));
  EXPECT_FALSE(ik.base_angle_free);
  ExpectSolutionsReach(model, ik, near_axis);
}

TEST(InverseKinematicsTest, ShoulderKeepsTheCurrentShoulderAngle) {
  const RobotModel model = RobotModel::Load();
  const Eigen::Vector3d shoulder = Shoulder(model);
  const IkSummary ik = SolveIk(model, shoulder, Deg(10, 20, 0));
  EXPECT_TRUE(ik.base_angle_free);
  EXPECT_TRUE(ik.shoulder_angle_free);
  ExpectSolutionsReach(model, ik, shoulder);
  // Folding onto the shoulder needs q3 = 90 deg, beyond J3's 63 deg.
  EXPECT_EQ(ik.termination, IkTermination::kOutsideJointLimits);
  EXPECT_NEAR(ik.solutions[0].q[1], DegToRad(20.0), 1e-15);
  EXPECT_NEAR(ik.solutions[0].q[2], DegToRad(90.0), 1e-15);
  EXPECT_THAT(ik.message, HasSubstr("J3 = 90.00 deg outside [-90, 63]"));
}

TEST(InverseKinematicsTest, UnreachableTargetsSayWhy) {
  const RobotModel model = RobotModel::Load();
  const Eigen::Vector3d shoulder = Shoulder(model);
  const double reach = Reach(model);
  const std::string range = fmt::format("reaches 0.000 to {:.3f} mm", reach);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(shoulder + Eigen::Vector3d(0, 0, 1.5 * reach)),
        Eigen::Vector3d(shoulder + Eigen::Vector3d(1.5 * reach, 0, 0)),
        Eigen::Vector3d(shoulder + Eigen::Vector3d(0.75 * reach, -0.75 * reach, -shoulder.z()))}) {
    const IkSummary ik = SolveIk(model, p);
    EXPECT_EQ(ik.termination, IkTermination::kOutOfReach) << p.transpose();
    EXPECT_EQ(ik.num_solutions, 0);
    EXPECT_EQ(ik.Best(), nullptr);
    EXPECT_THAT(ik.message, HasSubstr("out of reach"));
    EXPECT_THAT(ik.message, HasSubstr(range));
    EXPECT_THAT(ik.BriefReport(), HasSubstr("out_of_reach: 0 of 0 solutions"));
  }
  // Just outside the stretched arm, beyond the rounding tolerance.
  EXPECT_EQ(SolveIk(model, shoulder + Eigen::Vector3d(reach + 1e-6, 0, 0)).termination,
            IkTermination::kOutOfReach);
  EXPECT_EQ(SolveIk(model, shoulder + Eigen::Vector3d(reach + 1e-12, 0, 0)).termination,
            IkTermination::kSuccess);

  const RobotModel skewed = testing::SkewedArm();
  // Too close to the shoulder for unequal links, and inside the lateral offset around the axis.
  const IkSummary too_close =
      SolveIk(skewed, ForwardKinematics(skewed, JointVector::Zero().eval())[2].translation());
  EXPECT_EQ(too_close.termination, IkTermination::kOutOfReach);
  EXPECT_THAT(too_close.message, HasSubstr("reaches 40.000 to 200.000 mm"));
  const Eigen::Isometry3d base_T_1 = ForwardKinematics(skewed, JointVector::Zero().eval())[1];
  const IkSummary on_axis = SolveIk(skewed, base_T_1 * Eigen::Vector3d(0, 0, 100));
  EXPECT_EQ(on_axis.termination, IkTermination::kOutOfReach);
  EXPECT_THAT(on_axis.message, HasSubstr("lateral offset of 5.000 mm"));
}

TEST(InverseKinematicsTest, OutOfLimitTargetsNameTheJoints) {
  const RobotModel model = RobotModel::Load();
  // Behind the base at shoulder height: the base would turn 180 deg, or the shoulder lean back
  // further than J2's -45 deg.
  const Eigen::Vector3d p(-150, 0, 95);
  const IkSummary ik = SolveIk(model, p);
  EXPECT_EQ(ik.termination, IkTermination::kOutsideJointLimits);
  EXPECT_EQ(ik.num_solutions, 4);
  EXPECT_EQ(ik.NumWithinLimits(), 0);
  EXPECT_EQ(ik.Best(), nullptr);
  ExpectSolutionsReach(model, ik, p);
  EXPECT_THAT(ik.message, HasSubstr("outside the limits"));
  EXPECT_THAT(ik.message, HasSubstr("J1 = 180.00 deg outside [-90, 90]"));
  EXPECT_THAT(ik.message, HasSubstr("J2 = "));
  // Below the table, in front: J2 would pass 100 deg.
  const IkSummary below = SolveIk(model, {60, 0, -80});
  EXPECT_EQ(below.termination, IkTermination::kOutsideJointLimits);
  ExpectSolutionsReach(model, below, {60, 0, -80});
}

TEST(InverseKinematicsTest, BadInputThrowsAndOptionsValidate) {
  const RobotModel model = RobotModel::Load();
  EXPECT_THROW(SolveIk(model, {std::nan(""), 0, 0}), Error);
  EXPECT_THROW(SolveIk(model, {100, 0, 195}, JointVector(0, INFINITY, 0)), Error);
  std::string why;
  EXPECT_TRUE(IkOptions().IsValid(&why));
  IkOptions bad;
  bad.reach_tolerance_mm = -1;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("reach_tolerance_mm"));
  EXPECT_STREQ(ToString(IkTermination::kOutsideJointLimits), "outside_joint_limits");
  EXPECT_STREQ(ToString(ElbowBranch::kDown), "elbow_down");
}

}  // namespace
}  // namespace pickplace::motion
