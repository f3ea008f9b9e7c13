// The least-squares loop the calib solvers share (calib/src/internal/robust_solve.h): the scaled
// manifold against Ceres' own invariants, known answers of a linear fit (solution, residual
// variance, covariance) with badly scaled columns, the outlier test, and the loop's rounds.
#include "internal/robust_solve.h"

#include <ceres/manifold_test_utils.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <random>
#include <vector>

#include "pickplace/testing/test_support.h"

namespace pickplace::calib::internal {
namespace {

// What EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD names unqualified.
using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::Vector;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

// y = p . (1, t, t^4): columns from 1 to ~1e10 at t = 300, what Scaramuzza's a4 meets.
class PolynomialResidual final : public ceres::SizedCostFunction<1, 3> {
 public:
  PolynomialResidual(double t, double y) : t_(t), y_(y) {}
  static Eigen::Vector3d Row(double t) { return {1.0, t, t * t * t * t}; }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d a = Row(t_);
    residuals[0] = a.dot(Eigen::Map<const Eigen::Vector3d>(parameters[0])) - y_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::RowVector3d> J(jacobians[0]);
      J = a.transpose();
    }
    return true;
  }

 private:
  double t_, y_;
};

// An observed 2D point of an unknown centre c: r = c - p.
class PointResidual final : public ceres::SizedCostFunction<2, 2> {
 public:
  explicit PointResidual(const Eigen::Vector2d& p) : p_(p) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    Eigen::Map<Eigen::Vector2d> r(residuals);
    r = Eigen::Map<const Eigen::Vector2d>(parameters[0]) - p_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> J(jacobians[0]);
      J.setIdentity();
    }
    return true;
  }

 private:
  Eigen::Vector2d p_;
};

TEST(ScaledManifoldTest, SatisfiesCeresManifoldInvariants) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> log_scale(-9.0, 3.0), u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 6;
    std::vector<double> scale(n);
    for (double& s : scale) s = std::pow(10.0, log_scale(rng));
    std::vector<int> fixed;
    for (int i = 0; i < n; ++i) {
      if (i + 1 < n && u(rng) > 0.5) fixed.push_back(i);
    }
    const ScaledManifold manifold(scale, fixed);
    ASSERT_EQ(manifold.AmbientSize(), n);
    ASSERT_EQ(manifold.TangentSize(), n - static_cast<int>(fixed.size()));
    Vector x(n), delta(manifold.TangentSize()), step(manifold.TangentSize()), y(n);
    for (int i = 0; i < n; ++i) x[i] = 100.0 * u(rng) * scale[i];
    for (int k = 0; k < delta.size(); ++k) {
      delta[k] = u(rng);
      step[k] = u(rng);
    }
    manifold.Plus(x.data(), step.data(), y.data());  // on the same leaf: fixed coordinates equal
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
    for (int i : fixed) EXPECT_EQ(y[i], x[i]);
  }
}

TEST(RobustSolverTest, ScaledLinearFitMatchesTheNormalEquations) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> t_dist(0.0, 300.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  const Eigen::Vector3d truth(200.0, -0.3, 2e-8);
  constexpr int kSamples = 200;
  Eigen::MatrixXd A(kSamples, 3);
  Eigen::VectorXd y(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    A.row(i) = PolynomialResidual::Row(t_dist(rng)).transpose();
    y[i] = A.row(i).dot(truth) + noise(rng);
  }
  // The reference: least squares on unit-norm columns (QR), mapped back.
  const Eigen::Vector3d norms = A.colwise().norm().transpose();
  const Eigen::MatrixXd An = A * norms.cwiseInverse().asDiagonal();
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(An);
  const Eigen::Vector3d p_ref = qr.solve(y).cwiseQuotient(norms);
  const double rss = (A * p_ref - y).squaredNorm();
  const Eigen::Matrix3d AtA_n_inv = (An.transpose() * An).inverse();
  const Eigen::Matrix3d cov_ref = rss / (kSamples - 3) * norms.cwiseInverse().asDiagonal() *
                                  AtA_n_inv * norms.cwiseInverse().asDiagonal();

  SolveSettings settings;
  settings.robust_loss = RobustLoss::kNone;
  Eigen::Vector3d p(100.0, 0.0, 0.0);
  RobustSolver solver(settings, [&](ceres::Problem* problem, ceres::LossFunction* loss) {
    for (int i = 0; i < kSamples; ++i) {
      problem->AddResidualBlock(new PolynomialResidual(A(i, 1), y[i]), loss, p.data());
    }
  });
  solver.ScaleBlock(p.data(), 3);
  // The scale is the inverse RMS of each column.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(solver.Scale(p.data())[i] * norms[i] / std::sqrt(kSamples), 1.0, 1e-12) << i;
  }
  ASSERT_TRUE(solver.Run(0)) << solver.failure();
  EXPECT_EQ(solver.solves().size(), 1u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], p_ref[i], 1e-4 * std::sqrt(cov_ref(i, i))) << i;
  EXPECT_NEAR(solver.ResidualVariance(), rss / (kSamples - 3), 1e-9 * rss);
  const std::unique_ptr<ceres::Covariance> covariance =
      solver.Covariance({p.data()}, ceres::DENSE_SVD);
  ASSERT_NE(covariance, nullptr);
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> cov;
  ASSERT_TRUE(covariance->GetCovarianceBlock(p.data(), p.data(), cov.data()));
  cov *= solver.ResidualVariance();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(cov(i, j), cov_ref(i, j), 1e-6 * std::sqrt(cov_ref(i, i) * cov_ref(j, j)))
          << i << ", " << j;
    }
  }

  // A fixed coordinate keeps its value and has no variance; the rest fit around it.
  Eigen::Vector3d q(truth[0], 0.0, 0.0);
  RobustSolver fixed_solver(settings, [&](ceres::Problem* problem, ceres::LossFunction* loss) {
    for (int i = 0; i < kSamples; ++i) {
      problem->AddResidualBlock(new PolynomialResidual(A(i, 1), y[i]), loss, q.data());
    }
  });
  fixed_solver.ScaleBlock(q.data(), 3, {0});
  ASSERT_TRUE(fixed_solver.Run(0));
  EXPECT_EQ(q[0], truth[0]);
  const Eigen::Vector2d q_ref = (A.rightCols<2>() * norms.tail<2>().cwiseInverse().asDiagonal())
                                    .colPivHouseholderQr()
                                    .solve(y - A.col(0) * truth[0])
                                    .cwiseQuotient(norms.tail<2>());
  EXPECT_NEAR(q[1], q_ref[0], 1e-4 * std::sqrt(cov_ref(1, 1)));
  EXPECT_NEAR(q[2], q_ref[1], 1e-4 * std::sqrt(cov_ref(2, 2)));
  const std::unique_ptr<ceres::Covariance> fixed_covariance =
      fixed_solver.Covariance({q.data()}, ceres::DENSE_SVD);
  ASSERT_NE(fixed_covariance, nullptr);
  ASSERT_TRUE(fixed_covariance->GetCovarianceBlock(q.data(), q.data(), cov.data()));
  EXPECT_EQ(cov.row(0).norm(), 0.0);
  EXPECT_EQ(cov.col(0).norm(), 0.0);
  EXPECT_GT(cov(1, 1), 0.0);
}

TEST(OutlierTestTest, SigmaThresholdAndReasons) {
  std::mt19937_64 rng(testing::TestSeed());
  constexpr double kSigma = 0.5;
  std::normal_distribution<double> noise(0.0, kSigma);
  std::vector<Eigen::Vector2d> residuals(4000);
  for (Eigen::Vector2d& r : residuals) r = {noise(rng), noise(rng)};
  const OutlierTest test(residuals, 4.0, kMinCornerOutlierPx);
  // 1.4826 median(|r|) / sqrt(2) = 1.4826 sqrt(ln 4) / sqrt(2) sigma = 1.234 sigma.
  const double expected = 1.4826 * std::sqrt(std::log(4.0)) / std::sqrt(2.0) * kSigma;
  EXPECT_NEAR(test.sigma(), expected, 0.03 * expected);
  EXPECT_DOUBLE_EQ(test.threshold(), 4.0 * test.sigma());
  EXPECT_FALSE(test.Reason(Eigen::Vector2d(1.0, -1.0)));
  const std::optional<std::string> reason = test.Reason(Eigen::Vector2d(10.0, 0.0));
  ASSERT_TRUE(reason);
  EXPECT_THAT(*reason, ::testing::HasSubstr("10.000 px > 4.0 sigma"));
  EXPECT_TRUE(test.Reason(Eigen::Vector2d(std::nan(""), 0.0)));

  // Nearly exact residuals: nothing below the floor is an outlier.
  std::vector<Eigen::Vector2d> tiny(100, Eigen::Vector2d(1e-6, 0.0));
  const OutlierTest floor_test(tiny, 4.0, kMinCornerOutlierPx);
  EXPECT_EQ(floor_test.threshold(), kMinCornerOutlierPx);
  EXPECT_FALSE(floor_test.Reason(Eigen::Vector2d(0.2, 0.0)));
  EXPECT_TRUE(floor_test.Reason(Eigen::Vector2d(0.3, 0.0)));
}

TEST(RobustSolverTest, RejectionRoundsRecoverTheCentreDespiteGrossOutliers) {
  std::mt19937_64 rng(testing::TestSeed());
  constexpr double kSigma = 0.3;
  std::normal_distribution<double> noise(0.0, kSigma);
  std::uniform_real_distribution<double> gross(-40.0, 40.0);
  const Eigen::Vector2d truth(400.0, 300.0);
  struct Point {
    Eigen::Vector2d p;
    bool outlier, active = true;
  };
  std::vector<Point> points;
  for (int i = 0; i < 400; ++i) {
    const bool outlier = i % 10 == 0;
    const Eigen::Vector2d e =
        outlier ? Eigen::Vector2d(gross(rng), gross(rng)) : Eigen::Vector2d(noise(rng), noise(rng));
    points.push_back({truth + e, outlier});
  }
  Eigen::Vector2d c(0.0, 0.0);
  SolveSettings settings;  // Huber, 1 px
  RobustSolver solver(settings, [&](ceres::Problem* problem, ceres::LossFunction* loss) {
    for (const Point& pt : points) {
      if (pt.active) problem->AddResidualBlock(new PointResidual(pt.p), loss, c.data());
    }
  });
  int dropped_inliers = 0;
  ASSERT_TRUE(solver.Run(4, [&] {
    std::vector<Eigen::Vector2d> residuals;
    for (const Point& pt : points) {
      if (pt.active) residuals.push_back(c - pt.p);
    }
    const OutlierTest test(residuals, 4.0, kMinCornerOutlierPx);
    bool changed = false;
    for (Point& pt : points) {
      if (!pt.active || !test.Reason(c - pt.p)) continue;
      pt.active = false;
      dropped_inliers += pt.outlier ? 0 : 1;
      changed = true;
    }
    return changed ? RobustSolver::Round::kChanged : RobustSolver::Round::kUnchanged;
  }));
  int kept_outliers = 0;
  for (const Point& pt : points)
    kept_outliers += pt.outlier && pt.active && (pt.p - truth).norm() > 2.0;
  EXPECT_EQ(kept_outliers, 0);
  EXPECT_LE(dropped_inliers, 2);
  // Mean of ~360 inliers: standard error 0.3 / sqrt(360) per coordinate.
  EXPECT_LT((c - truth).norm(), 5.0 * kSigma / std::sqrt(360.0));
  EXPECT_FALSE(solver.solves().back().robust);
  EXPECT_TRUE(solver.solves().front().robust);
  // The squared-loss residual variance is the inliers' (per coordinate).
  EXPECT_NEAR(std::sqrt(solver.ResidualVariance()), kSigma, 0.1 * kSigma);
}

TEST(RobustSolverTest, TheLoopRunsTheRoundsItsUpdatesAskFor) {
  using Round = RobustSolver::Round;
  Eigen::Vector2d c(0.0, 0.0);
  const std::vector<Eigen::Vector2d> points = {{1.0, 2.0}, {3.0, 2.0}, {2.0, 5.0}};
  auto run = [&](RobustLoss loss, int max_rounds, std::vector<Round> rounds, bool with_prepare,
                 int* prepares) {
    SolveSettings settings;
    settings.robust_loss = loss;
    RobustSolver solver(settings, [&](ceres::Problem* problem, ceres::LossFunction* l) {
      for (const Eigen::Vector2d& p : points)
        problem->AddResidualBlock(new PointResidual(p), l, c.data());
    });
    size_t next = 0;
    std::function<bool()> prepare;
    if (with_prepare) prepare = [&] { return ++*prepares > 0; };
    const bool ok = solver.Run(
        max_rounds, [&] { return rounds.at(next++); }, prepare);
    EXPECT_EQ(next, rounds.size()) << "updates asked";
    std::vector<bool> robust;
    for (const SolveRecord& s : solver.solves()) robust.push_back(s.robust);
    return std::make_pair(ok, robust);
  };
  int prepares = 0;
  // Robust solves until an update changes nothing, then the squared-loss solve.
  EXPECT_EQ(run(RobustLoss::kHuber, 4, {Round::kChanged, Round::kChanged, Round::kUnchanged}, false,
                &prepares),
            std::make_pair(true, std::vector<bool>{true, true, true, false}));
  // At most max_rounds updates.
  EXPECT_EQ(run(RobustLoss::kHuber, 1, {Round::kChanged}, false, &prepares),
            std::make_pair(true, std::vector<bool>{true, true, false}));
  // The squared loss throughout: no extra final solve when nothing changed since the last.
  EXPECT_EQ(run(RobustLoss::kNone, 4, {Round::kChanged, Round::kUnchanged}, false, &prepares),
            std::make_pair(true, std::vector<bool>{false, false}));
  // A stopping update fails the loop without a solver failure.
  EXPECT_EQ(run(RobustLoss::kHuber, 4, {Round::kStop}, false, &prepares),
            std::make_pair(false, std::vector<bool>{true}));
  // A prepare step runs before every solve, and asks for the final solve even with kNone.
  EXPECT_EQ(run(RobustLoss::kNone, 0, {}, true, &prepares),
            std::make_pair(true, std::vector<bool>{false, false}));
  EXPECT_EQ(prepares, 2);
  EXPECT_NEAR((c - Eigen::Vector2d(2.0, 3.0)).norm(), 0.0, 1e-6);  // the mean of the points
}

}  // namespace
}  // namespace pickplace::calib::internal
