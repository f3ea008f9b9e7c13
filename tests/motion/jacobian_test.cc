#include "pickplace/motion/jacobian.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using testing::Deg;

// Central differences with step h: truncation ~ |p| h^2 / 6, rounding ~ eps |p| / h.
constexpr double kDifferenceStep = 1e-6;     // [rad]
constexpr double kLinearTolerance = 1e-6;    // [mm/rad]
constexpr double kAngularTolerance = 1e-8;   // [rad/rad]
constexpr double kSingularTolerance = 1e-9;  // singular value that counts as zero [mm/rad]
constexpr int kRandomCases = 2000;

std::vector<RobotModel> Models() { return {RobotModel::Load(), testing::SkewedArm()}; }

// Numeric geometric Jacobian from the DH frame chain: the tool origin's velocity and the tool
// frame's angular velocity, w = vee(dR R^T).
Jacobian NumericJacobian(const RobotModel& model, const JointVector& q) {
  Jacobian numeric;
  for (int i = 0; i < kNumJoints; ++i) {
    const JointVector h = JointVector::Unit(i) * kDifferenceStep;
    const Eigen::Isometry3d plus = ForwardKinematics(model, (q + h).eval())[kToolFrame];
    const Eigen::Isometry3d minus = ForwardKinematics(model, (q - h).eval())[kToolFrame];
    numeric.col(i).head<3>() = (plus.translation() - minus.translation()) / (2 * kDifferenceStep);
    const Eigen::AngleAxisd turn(plus.linear() * minus.linear().transpose());
    numeric.col(i).tail<3>() = turn.axis() * turn.angle() / (2 * kDifferenceStep);
  }
  return numeric;
}

TEST(JacobianTest, KnownAnswerAtHome) {
  // At home the shoulder is at (0, 0, 95), the elbow at (0, 0, 195), the tool at (100, 0, 195)
  // and both pitch axes point along +y: J2 = y x (100, 0, 100), J3 = y x (100, 0, 0).
  Jacobian expected;
  expected << 0, 100, 0,  //
      100, 0, 0,          //
      0, -100, -100,      //
      0, 0, 0,            //
      0, 1, 1,            //
      1, 0, 0;
  const Jacobian j = GeometricJacobian(RobotModel::Load(), JointVector::Zero());
  EXPECT_LT((j - expected).cwiseAbs().maxCoeff(), 1e-12) << "\n" << j;
}

// The seed paper's printed Jacobian has J42 = sin(q1); the pitch axes are (-sin q1, cos q1, 0).
TEST(JacobianTest, PitchAxesInTheAngularPart) {
  const RobotModel model = RobotModel::Load();
  const JointVector q = Deg(30, 10, 20);
  const Jacobian j = GeometricJacobian(model, q);
  const Eigen::Vector3d pitch_axis(-std::sin(q[0]), std::cos(q[0]), 0);
  EXPECT_LT((j.col(1).tail<3>() - pitch_axis).norm(), 1e-15);
  EXPECT_LT((j.col(2).tail<3>() - pitch_axis).norm(), 1e-15);
  EXPECT_LT((j.col(0).tail<3>() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(JacobianTest, MatchesCentralDifferencesOfTheFrameChain) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    double worst_linear = 0.0;
    double worst_angular = 0.0;
    for (int n = 0; n < kRandomCases; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      const Jacobian analytic = GeometricJacobian(model, q);
      const Jacobian numeric = NumericJacobian(model, q);
      worst_linear = std::max(worst_linear,
                              (analytic.topRows<3>() - numeric.topRows<3>()).cwiseAbs().maxCoeff());
      worst_angular =
          std::max(worst_angular,
                   (analytic.bottomRows<3>() - numeric.bottomRows<3>()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst_linear, kLinearTolerance) << model.name();
    EXPECT_LT(worst_angular, kAngularTolerance) << model.name();
  }
}

TEST(JacobianTest, ConditioningMatchesSvd) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    for (int n = 0; n < kRandomCases; ++n) {
      const Jacobian j = GeometricJacobian(model, testing::RandomAngles(rng));
      const Eigen::Matrix3d jv = j.topRows<3>();
      const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(jv).singularValues();
      const Conditioning c = LinearConditioning(j);
      EXPECT_NEAR(c.max_singular_value, s[0], 1e-9 * s[0]);
      EXPECT_NEAR(c.min_singular_value, s[2], 1e-7);
      EXPECT_NEAR(c.manipulability, s[0] * s[1] * s[2], 1e-9 * s[0] * s[0] * s[0]);
      EXPECT_GE(c.InverseConditionNumber(), 0.0);
      EXPECT_LE(c.InverseConditionNumber(), 1.0);
    }
  }
}

// The RBE3001's singular poses: the arm straight (q3 = -90 deg) and the tool on the base axis
// (upper arm leaning back 30 deg, forearm 60 deg forward of it: U = -50 + 50 = 0).
std::vector<JointVector> SingularPoses() {
  return {Deg(0, 0, -90), Deg(40, 30, -90), Deg(-70, 90, -90), Deg(0, -30, -30), Deg(55, -30, -30)};
}

TEST(JacobianTest, SingularPosesHaveZeroSingularValue) {
  const RobotModel model = RobotModel::Load();
  for (const JointVector& q : SingularPoses()) {
    const Conditioning c = LinearConditioning(GeometricJacobian(model, q));
    EXPECT_LT(c.min_singular_value, kSingularTolerance) << q.transpose();
    EXPECT_LT(c.manipulability, kSingularTolerance) << q.transpose();
  }
  const Conditioning home = LinearConditioning(GeometricJacobian(model, JointVector::Zero()));
  EXPECT_GT(home.min_singular_value, 50.0);
}

TEST(InverseVelocityTest, ExactAwayFromSingularities) {
  const RobotModel model = RobotModel::Load();
  const IvkOptions options;
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> speed(0.0, 100.0);  // [mm/s]
  int undamped = 0;
  for (int n = 0; n < kRandomCases; ++n) {
    const JointVector q = testing::RandomWithinLimits(model, rng);
    const Eigen::Vector3d v(speed(rng), speed(rng), speed(rng));
    const Jacobian j = GeometricJacobian(model, q);
    const IvkResult ivk = InverseVelocity(j, v, options);
    if (ivk.min_singular_value < options.singular_value_threshold) continue;
    ++undamped;
    EXPECT_EQ(ivk.damping, 0.0);
    EXPECT_LT((j.topRows<3>() * ivk.q_dot - v).norm(), 1e-10 * v.norm());
    EXPECT_LT((ivk.tool_velocity - v).norm(), 1e-10 * v.norm());
  }
  EXPECT_GT(undamped, kRandomCases / 2);
}

// Near and at singularities the joint velocities stay within |v| / min(threshold, max_damping),
// the tool still moves towards the requested velocity (v . J q_dot >= 0), while the undamped
// inverse would ask for arbitrarily fast joints.
TEST(InverseVelocityTest, BoundedNearAndAtSingularities) {
  const RobotModel model = RobotModel::Load();
  const IvkOptions options;
  const double gain = 1.0 / std::min(options.singular_value_threshold, options.max_damping);
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> speed(0.0, 100.0);
  double worst_undamped_gain = 0.0;
  for (const JointVector& singular : SingularPoses()) {
    for (double offset : {0.0, 1e-12, 1e-9, 1e-6, 1e-3, 1e-2}) {
      for (int n = 0; n < 50; ++n) {
        const JointVector q = singular + testing::RandomAngles(rng) * offset;
        const Eigen::Vector3d v(speed(rng), speed(rng), speed(rng));
        const Jacobian j = GeometricJacobian(model, q);
        const IvkResult ivk = InverseVelocity(j, v, options);
        ASSERT_TRUE(ivk.q_dot.allFinite()) << q.transpose();
        EXPECT_LE(ivk.q_dot.norm(), gain * v.norm() * (1 + 1e-9)) << q.transpose();
        EXPECT_GE(v.dot(ivk.tool_velocity), -1e-9 * v.squaredNorm()) << q.transpose();
        EXPECT_GT(ivk.damping, 0.0) << q.transpose();
        if (offset > 0.0) {
          const Eigen::Vector3d undamped = j.topRows<3>().partialPivLu().solve(v);
          worst_undamped_gain = std::max(worst_undamped_gain, undamped.norm() / v.norm());
        }
      }
    }
  }
  // The test would fail without damping: plain inversion is orders of magnitude above the bound.
  EXPECT_GT(worst_undamped_gain, 1e3 * gain);
}

TEST(InverseVelocityTest, BoundedEverywhereOnBothModels) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  IvkOptions options;
  options.singular_value_threshold = 25.0;
  options.max_damping = 5.0;
  const double gain = 1.0 / std::min(options.singular_value_threshold, options.max_damping);
  std::normal_distribution<double> speed(0.0, 100.0);
  for (const RobotModel& model : Models()) {
    for (int n = 0; n < kRandomCases; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      const Eigen::Vector3d v(speed(rng), speed(rng), speed(rng));
      const IvkResult ivk = InverseVelocity(model, q, v, options);
      EXPECT_LE(ivk.q_dot.norm(), gain * v.norm() * (1 + 1e-9));
    }
  }
}

TEST(InverseVelocityTest, OptionsValidation) {
  std::string why;
  EXPECT_TRUE(IvkOptions().IsValid(&why));
  IvkOptions bad;
  bad.max_damping = 0.0;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_damping"), std::string::npos);
  bad = IvkOptions();
  bad.singular_value_threshold = std::nan("");
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("singular_value_threshold"), std::string::npos);
}

}  // namespace
}  // namespace pickplace::motion
