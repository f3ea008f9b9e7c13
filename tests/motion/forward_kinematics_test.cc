#include "pickplace/motion/forward_kinematics.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <random>

#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using testing::Deg;

// Rounding only: positions are a few hundred mm, composed from a handful of products.
constexpr double kPositionTolerance = 1e-12;  // [mm]
constexpr double kRotationTolerance = 1e-14;
// Central differences with step h: truncation ~ |p| h^2 / 6, rounding ~ eps |p| / h.
constexpr double kDifferenceStep = 1e-6;       // [rad]
constexpr double kDifferenceTolerance = 1e-6;  // [mm/rad]
constexpr int kRandomCases = 10000;

std::vector<RobotModel> Models() { return {RobotModel::Load(), testing::SkewedArm()}; }

TEST(ForwardKinematicsTest, KnownPositionsOfTheRbe3001) {
  const RobotModel model = RobotModel::Load();
  const struct {
    JointVector q;
    Eigen::Vector3d p;
  } cases[] = {
      {Deg(0, 0, 0), {100, 0, 195}},     // home: upper arm up, forearm forward
      {Deg(90, 0, 0), {0, 100, 195}},    // base turned left
      {Deg(-90, 0, 0), {0, -100, 195}},  // base turned right
      {Deg(0, 90, -90), {200, 0, 95}},   // stretched forward at shoulder height
      {Deg(0, 0, -90), {0, 0, 295}},     // stretched straight up
      {Deg(0, 90, 0), {100, 0, -5}},     // upper arm forward, forearm down
  };
  for (const auto& c : cases) {
    EXPECT_LT((ToolPosition(model, c.q) - c.p).norm(), kPositionTolerance) << c.q.transpose();
    EXPECT_LT((ForwardKinematics(model, c.q)[kToolFrame].translation() - c.p).norm(),
              kPositionTolerance)
        << c.q.transpose();
  }
}

TEST(ForwardKinematicsTest, EveryFrameOfTheRbe3001AtHome) {
  const RobotModel model = RobotModel::Load();
  const LinkFrames<double> frames = ForwardKinematics(model, JointVector::Zero().eval());
  const Eigen::Vector3d origins[kNumFrames] = {
      {0, 0, 0}, {0, 0, 55}, {0, 0, 95}, {0, 0, 195}, {100, 0, 195}};
  for (int i = 0; i < kNumFrames; ++i) {
    EXPECT_LT((frames[i].translation() - origins[i]).norm(), kPositionTolerance) << i;
  }
  EXPECT_TRUE(frames[0].matrix().isIdentity(0.0));
  // Each x axis points along the link that ends at the frame's origin: the upper arm up, the
  // forearm forward.
  EXPECT_LT((frames[2].linear().col(0) - Eigen::Vector3d::UnitX()).norm(), kRotationTolerance);
  EXPECT_LT((frames[3].linear().col(0) - Eigen::Vector3d::UnitZ()).norm(), kRotationTolerance);
  EXPECT_LT((frames[4].linear().col(0) - Eigen::Vector3d::UnitX()).norm(), kRotationTolerance);
}

TEST(ForwardKinematicsTest, PitchAxesTurnWithTheBase) {
  const RobotModel model = RobotModel::Load();
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  for (int n = 0; n < 100; ++n) {
    const JointVector q = testing::RandomAngles(rng);
    const LinkFrames<double> frames = ForwardKinematics(model, q);
    const Eigen::Vector3d pitch_axis(-std::sin(q[0]), std::cos(q[0]), 0.0);
    EXPECT_LT((frames[2].linear().col(2) - pitch_axis).norm(), kRotationTolerance);
    EXPECT_LT((frames[3].linear().col(2) - pitch_axis).norm(), kRotationTolerance);
    EXPECT_LT((frames[1].linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), kRotationTolerance);
  }
}

// The frame chain against the DH convention written out with Eigen's own rotations.
TEST(ForwardKinematicsTest, FrameChainMatchesTextbookDh) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    for (int n = 0; n < 1000; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      const LinkFrames<double> frames = ForwardKinematics(model, q);
      Eigen::Isometry3d base_T_i = Eigen::Isometry3d::Identity();
      for (int r = 0; r < kNumDhRows; ++r) {
        const DhRow& dh = model.dh(r);
        const double theta = dh.theta_offset + (r == 0 ? 0.0 : q[r - 1]);
        base_T_i = base_T_i * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) *
                   Eigen::Translation3d(0, 0, dh.d) * Eigen::Translation3d(dh.a, 0, 0) *
                   Eigen::AngleAxisd(dh.alpha, Eigen::Vector3d::UnitX());
        EXPECT_LT((frames[r + 1].matrix() - base_T_i.matrix()).cwiseAbs().maxCoeff(), 1e-11)
            << model.name() << " frame " << r + 1 << " q " << q.transpose();
      }
      for (int i = 1; i < kNumFrames; ++i) {
        const Eigen::Matrix3d rotation = frames[i].linear();
        EXPECT_LT((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm(), 1e-14);
        EXPECT_NEAR(rotation.determinant(), 1.0, 1e-14);
      }
    }
  }
}

TEST(ForwardKinematicsTest, ClosedFormMatchesFrameChain) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    double worst = 0.0;
    for (int n = 0; n < kRandomCases; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      const Eigen::Vector3d closed = ToolPosition(model, q);
      const Eigen::Vector3d chain = ForwardKinematics(model, q)[kToolFrame].translation();
      worst = std::max(worst, (closed - chain).norm());
    }
    EXPECT_LT(worst, kPositionTolerance) << model.name();
  }
}

TEST(ForwardKinematicsTest, DoubleOverloadMatchesTheTemplate) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    double worst_position = 0.0, worst_rotation = 0.0;
    for (int n = 0; n < kRandomCases; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      const LinkFrames<double> fast = ForwardKinematics(model, q);
      const LinkFrames<double> chain = ForwardKinematics<double>(model, q);
      for (int f = 0; f < kNumFrames; ++f) {
        worst_position =
            std::max(worst_position, (fast[f].translation() - chain[f].translation()).norm());
        worst_rotation =
            std::max(worst_rotation, (fast[f].linear() - chain[f].linear()).cwiseAbs().maxCoeff());
        EXPECT_EQ(fast[f].matrix().row(3), chain[f].matrix().row(3));
      }
    }
    EXPECT_LT(worst_position, 1e-12) << model.name();  // [mm]
    EXPECT_LT(worst_rotation, 1e-14) << model.name();
  }
}

TEST(ForwardKinematicsTest, DhTransformOfJetsAndDoublesAgree) {
  using Jet = ceres::Jet<double, 4>;
  const Isometry3<double> t = DhTransform(0.3, 12.0, 40.0, -0.7);
  const Isometry3<Jet> tj = DhTransform(Jet(0.3, 0), Jet(12.0, 1), Jet(40.0, 2), Jet(-0.7, 3));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) EXPECT_DOUBLE_EQ(tj.matrix()(r, c).a, t.matrix()(r, c));
  }
  // d(translation)/d(d) = e_z, d(translation)/d(a) = (cos theta, sin theta, 0).
  EXPECT_DOUBLE_EQ(tj.translation().z().v[1], 1.0);
  EXPECT_DOUBLE_EQ(tj.translation().x().v[2], std::cos(0.3));
  EXPECT_DOUBLE_EQ(tj.translation().y().v[2], std::sin(0.3));
}

// Written once in T: with Ceres Jets the same code returns the exact derivative of the tool
// position, which must match central differences of the double version.
TEST(ForwardKinematicsTest, JetDerivativesMatchCentralDifferences) {
  using Jet = ceres::Jet<double, kNumJoints>;
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (const RobotModel& model : Models()) {
    for (int n = 0; n < 200; ++n) {
      const JointVector q = testing::RandomAngles(rng);
      Vector3<Jet> qj;
      for (int i = 0; i < kNumJoints; ++i) qj[i] = Jet(q[i], i);
      const Vector3<Jet> p = ToolPosition(model, qj);
      const Vector3<Jet> p_chain = ForwardKinematics(model, qj)[kToolFrame].translation();
      const Eigen::Vector3d p_double = ToolPosition(model, q);
      for (int i = 0; i < kNumJoints; ++i) {
        const JointVector h = JointVector::Unit(i) * kDifferenceStep;
        const Eigen::Vector3d numeric =
            (ToolPosition(model, (q + h).eval()) - ToolPosition(model, (q - h).eval())) /
            (2 * kDifferenceStep);
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(p[k].a, p_double[k], kPositionTolerance);
          EXPECT_NEAR(p[k].v[i], numeric[k], kDifferenceTolerance) << model.name();
          EXPECT_NEAR(p_chain[k].v[i], p[k].v[i], 1e-10) << model.name();
        }
      }
    }
  }
}

}  // namespace
}  // namespace pickplace::motion
