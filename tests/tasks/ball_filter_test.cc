// The ball filter on simulated rolling balls with known truth: it converges, its covariance is
// honest (NEES), outliers are gated out, a real jump restarts it, and missed frames only predict.
#include "pickplace/tasks/ball_filter.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "pickplace/testing/test_support.h"

namespace pickplace::tasks {
namespace {

constexpr double kFrameS = 1.0 / 30.0;

TEST(BallFilterTest, ConvergesOnAConstantVelocityBallWithAnHonestCovariance) {
  std::mt19937_64 rng(testing::TestSeed());
  std::normal_distribution<double> noise(0.0, BallFilterOptions().measurement_sigma_mm);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double nees_sum = 0.0;
  double v_err_sum = 0.0;
  int nees_count = 0;
  for (int run = 0; run < 50; ++run) {
    const Eigen::Vector2d p0(100.0 * u(rng), 100.0 * u(rng));
    const Eigen::Vector2d v(50.0 * u(rng), 50.0 * u(rng));
    BallFilter filter;
    for (int k = 0; k < 60; ++k) {
      const double t = k * kFrameS;
      const Eigen::Vector2d truth = p0 + t * v;
      const FilterUpdate up = filter.Update(t, truth + Eigen::Vector2d(noise(rng), noise(rng)));
      ASSERT_NE(up, FilterUpdate::kRestarted) << "run " << run << " frame " << k;
      if (k >= 15) {
        Eigen::Vector4d err;
        err << filter.position() - truth, filter.velocity() - v;
        nees_sum += err.dot(filter.covariance().inverse() * err);
        ++nees_count;
      }
    }
    // After two seconds the errors are within five of the filter's own standard deviations, and
    // the position is better than one detection's.
    const Eigen::Matrix4d& P = filter.covariance();
    const double p_err = (filter.position() - (p0 + 59 * kFrameS * v)).norm();
    const double v_err = (filter.velocity() - v).norm();
    EXPECT_LT(p_err, 5.0 * std::sqrt(P(0, 0) + P(1, 1))) << run;
    EXPECT_LT(v_err, 5.0 * std::sqrt(P(2, 2) + P(3, 3))) << run;
    EXPECT_LT(std::sqrt(P(0, 0)), BallFilterOptions().measurement_sigma_mm);
    v_err_sum += v_err;
  }
  // On average the velocity is known to within a few mm/s.
  EXPECT_LT(v_err_sum / 50, 8.0);
  // 4 states: a consistent filter's mean NEES is about 4 (the process noise makes it smaller on a
  // truly constant-velocity ball).
  const double nees = nees_sum / nees_count;
  EXPECT_GT(nees, 0.5);
  EXPECT_LT(nees, 6.0);
}

TEST(BallFilterTest, AnOutlierIsGatedOutAndAJumpRestarts) {
  BallFilter filter;
  for (int k = 0; k < 30; ++k) filter.Update(k * kFrameS, Eigen::Vector2d(10.0 + k, 0.0));
  const Eigen::Vector2d before = filter.PredictPosition(30 * kFrameS);
  // A false detection 60 mm away: rejected, the estimate only predicts.
  EXPECT_EQ(filter.Update(30 * kFrameS, Eigen::Vector2d(40.0, 60.0)), FilterUpdate::kRejected);
  EXPECT_LT((filter.position() - before).norm(), 1e-9);
  // The next real detection is accepted again.
  EXPECT_EQ(filter.Update(31 * kFrameS, Eigen::Vector2d(41.0, 0.0)), FilterUpdate::kAccepted);
  // The ball is put down elsewhere: three detections there restart the filter on the third.
  EXPECT_EQ(filter.Update(32 * kFrameS, Eigen::Vector2d(-80, 90)), FilterUpdate::kRejected);
  EXPECT_EQ(filter.Update(33 * kFrameS, Eigen::Vector2d(-80, 90)), FilterUpdate::kRejected);
  EXPECT_EQ(filter.Update(34 * kFrameS, Eigen::Vector2d(-80, 90)), FilterUpdate::kRestarted);
  EXPECT_LT((filter.position() - Eigen::Vector2d(-80, 90)).norm(), 1e-9);
}

TEST(BallFilterTest, MissedFramesOnlyPredictAndGrowTheUncertainty) {
  BallFilter filter;
  for (int k = 0; k < 30; ++k) filter.Update(k * kFrameS, Eigen::Vector2d(k * 1.0, 0.0));
  const double var_before = filter.covariance()(0, 0);
  const Eigen::Vector2d v = filter.velocity();
  const Eigen::Vector2d p = filter.position();
  filter.Predict(filter.time_s() + 0.2);
  EXPECT_LT((filter.position() - (p + 0.2 * v)).norm(), 1e-9);
  EXPECT_GT(filter.covariance()(0, 0), var_before);
}

TEST(BallFilterTest, InvalidOptionsAreErrors) {
  BallFilterOptions o;
  o.measurement_sigma_mm = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("measurement_sigma_mm"), std::string::npos);
  EXPECT_THROW(BallFilter{o}, std::exception);
}

}  // namespace
}  // namespace pickplace::tasks
