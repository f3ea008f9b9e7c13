// Localization and the radial correction: analytic vs numeric Jacobians and inverses of the
// correction, the silhouette model against the twin's independent truth, pixel -> base round
// trips, the height and silhouette terms against twin truth, the work-cell file, bad input.
#include "pickplace/calib/localization.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "pickplace/camera/radial_correction.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/testing/registration_twin_data.h"
#include "pickplace/testing/registration_twin_detection.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

constexpr double kNumericStepPx = 1e-5;
constexpr double kJacobianTolerance = 1e-6;

camera::RadialCorrection RandomCorrection(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Eigen::VectorXd c(10);
  for (int i = 0; i < c.size(); ++i) c[i] = u(*rng);
  return camera::RadialCorrection(Eigen::Vector2d(399.5, 299.5), 500.0, c);
}

TEST(RadialCorrectionTest, JacobiansMatchCentralDifferencesAndRemoveInvertsApply) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> px(-200.0, 1000.0);
  for (int trial = 0; trial < 50; ++trial) {
    const camera::RadialCorrection c = RandomCorrection(&rng);
    const Eigen::Vector2d p(px(rng), px(rng));
    Eigen::Matrix2d J;
    const Eigen::Vector2d q = c.Apply(p, &J);
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[k] = kNumericStepPx;
      const Eigen::Vector2d numeric = (c.Apply(p + d) - c.Apply(p - d)) / (2 * kNumericStepPx);
      EXPECT_LT((J.col(k) - numeric).norm(), kJacobianTolerance) << p.transpose();
    }
    int first = -1;
    Eigen::Matrix<double, 2, 4> Jc;
    c.CoefficientJacobian(p, &first, &Jc);
    // Beyond the range nothing depends on the coefficients (see VanishesSmoothly... below).
    ASSERT_EQ(first < 0, (p - c.centre_px()).norm() >= c.max_radius_px());
    for (int k = 0; k < 4 && first >= 0; ++k) {
      if (first + k >= c.num_coefficients()) {
        EXPECT_TRUE(Jc.col(k).isZero(0.0));  // an implicit zero, not a parameter
        continue;
      }
      Eigen::VectorXd plus = c.coefficients_px(), minus = c.coefficients_px();
      plus[first + k] += 1e-4;
      minus[first + k] -= 1e-4;
      const Eigen::Vector2d numeric =
          (camera::RadialCorrection(c.centre_px(), c.max_radius_px(), plus).Apply(p) -
           camera::RadialCorrection(c.centre_px(), c.max_radius_px(), minus).Apply(p)) /
          2e-4;
      EXPECT_LT((Jc.col(k) - numeric).norm(), kJacobianTolerance);
    }
    EXPECT_LT((c.Remove(q) - p).norm(), 1e-9);
  }
}

TEST(RadialCorrectionTest, ZeroIsTheIdentityAndTheCentreStaysPut) {
  const camera::RadialCorrection zero = camera::RadialCorrection::Zero({400, 300}, 500, 8);
  EXPECT_TRUE(zero.IsZero());
  EXPECT_EQ(zero.Apply({123.4, 56.7}), Eigen::Vector2d(123.4, 56.7));
  std::mt19937_64 rng(testing::TestSeed() + 1);
  const camera::RadialCorrection c = RandomCorrection(&rng);
  EXPECT_EQ(c.Apply(c.centre_px()), c.centre_px());
}

TEST(RadialCorrectionTest, VanishesSmoothlyAtAndBeyondItsRange) {
  std::mt19937_64 rng(testing::TestSeed() + 5);
  for (int trial = 0; trial < 20; ++trial) {
    const camera::RadialCorrection c = RandomCorrection(&rng);
    const double R = c.max_radius_px();
    // Value and slope reach zero at R (the implicit zero coefficients), so the map is smooth
    // there and the identity beyond, whatever the coefficients.
    double slope = 1.0;
    EXPECT_NEAR(c.Delta(R - 1e-3, &slope), 0.0, 1e-9);
    EXPECT_NEAR(slope, 0.0, 1e-6);
    for (double r : {R, R + 0.5, 1.5 * R, 10.0 * R}) {
      EXPECT_EQ(c.Delta(r, &slope), 0.0) << r;
      EXPECT_EQ(slope, 0.0);
      const Eigen::Vector2d p = c.centre_px() + r * Eigen::Vector2d(0.6, -0.8);
      EXPECT_EQ(c.Apply(p), p);
      EXPECT_EQ(c.Remove(p), p);
      int first = 0;
      Eigen::Matrix<double, 2, 4> J;
      c.CoefficientJacobian(p, &first, &J);
      EXPECT_TRUE(J.isZero(0.0));
    }
    // Inside, the correction is not trivially zero.
    double max_abs = 0.0;
    for (double r = 0.0; r < R; r += 5.0) max_abs = std::max(max_abs, std::abs(c.Delta(r)));
    EXPECT_GT(max_abs, 0.05);
  }
}

TEST(RadialCorrectionTest, RejectsBadValues) {
  EXPECT_THROW(camera::RadialCorrection({400, 300}, 0.0, Eigen::VectorXd::Zero(8)), Error);
  EXPECT_THROW(camera::RadialCorrection({400, 300}, 500.0, Eigen::VectorXd::Zero(3)), Error);
  Eigen::VectorXd nan = Eigen::VectorXd::Zero(8);
  nan[2] = std::nan("");
  EXPECT_THROW(camera::RadialCorrection({400, 300}, 500.0, nan), Error);
  // A correction that folds the image over is not invertible.
  Eigen::VectorXd fold = Eigen::VectorXd::Zero(8);
  fold[4] = 400.0;
  fold[5] = -400.0;
  EXPECT_THROW(camera::RadialCorrection({400, 300}, 500.0, fold), Error);
}

TEST(LocalizationTest, SilhouetteModelMatchesTheTwinsTruth) {
  testing::TwinDataOptions o;
  o.residual_amplitude_px = 0.0;
  testing::TwinData data(o, testing::TestSeed());
  const cell::WorkCell& cell = data.true_cell();
  const BallLocalizer localizer(cell);
  double max_offset = 0.0;
  for (const testing::TwinBall& b : data.GridBalls()) {
    Eigen::Vector2d centroid;
    ASSERT_TRUE(localizer.PredictCentroid(b.p_base, b.observation.radius_mm, &centroid));
    EXPECT_LT((centroid - b.silhouette_px).norm(), 0.02) << b.observation.label;
    max_offset = std::max(max_offset, (b.silhouette_px - b.centre_px).norm());
  }
  // The offset being modelled is real: far above the model's error.
  EXPECT_GT(max_offset, 0.3);
}

TEST(LocalizationTest, LocateInvertsTheObservationModel) {
  std::mt19937_64 rng(testing::TestSeed() + 2);
  cell::WorkCell cell = cell::LoadWorkCell("");
  cell.radial_correction = RandomCorrection(&rng);
  const BallLocalizer localizer(cell);
  std::uniform_real_distribution<double> x(-25.0, 225.0), y(-25.0, 150.0), r(5.0, 15.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double radius = r(rng);
    const Eigen::Vector3d p_base = cell.BallOnBoard(x(rng), y(rng), radius);
    Eigen::Vector2d centroid;
    ASSERT_TRUE(localizer.PredictCentroid(p_base, radius, &centroid));
    const BallLocation at = localizer.Locate(centroid, radius);
    ASSERT_TRUE(at.ok()) << at.reason;
    // The fixed point converges to well under a micrometre.
    EXPECT_LT((at.p_base - p_base).norm(), 1e-3) << trial;
  }
}

TEST(LocalizationTest, EachTermRemovesItsErrorOnTwinTruth) {
  testing::TwinDataOptions o;
  o.residual_amplitude_px = 0.0;
  testing::TwinData data(o, testing::TestSeed() + 3);
  const cell::WorkCell& cell = data.true_cell();
  LocalizationOptions none;
  none.height_compensation = false;
  none.silhouette_correction = false;
  LocalizationOptions height = none;
  height.height_compensation = true;
  const LocalizationOptions full;
  double err_none = 0.0, err_height = 0.0, err_full = 0.0;
  const std::vector<testing::TwinBall> balls = data.GridBalls();
  ASSERT_GE(balls.size(), 40u);
  for (const testing::TwinBall& b : balls) {
    const double radius = b.observation.radius_mm;
    // Exact silhouette centroids (no noise): what is left is the model's own error.
    auto error = [&](const LocalizationOptions& opt) {
      const BallLocation at = BallLocalizer(cell, opt).Locate(b.silhouette_px, radius);
      EXPECT_TRUE(at.ok()) << at.reason;
      return (at.p_base - b.p_base).head<2>().norm();
    };
    err_none = std::max(err_none, error(none));
    err_height = std::max(err_height, error(height));
    err_full = std::max(err_full, error(full));
  }
  RecordProperty("max_error_no_height_mm", std::to_string(err_none));
  RecordProperty("max_error_no_silhouette_mm", std::to_string(err_height));
  RecordProperty("max_error_full_mm", std::to_string(err_full));
  EXPECT_GT(err_none, 3.0);     // a 10 mm ball seen 20-40 degrees off vertical
  EXPECT_GT(err_height, 0.05);  // the silhouette offset, up to a pixel
  EXPECT_LT(err_height, 1.0);
  EXPECT_LT(err_full, 0.01);  // exact camera, exact pose: exact
}

// The goal for the localization itself: the real detector's centroids in a rendered image
// of a ball on every corner intersection, located through the true cell (exact lens), are within
// the goal everywhere on the board; what is left is the detector's error against the silhouette
// model, measured here as its radial bias (positive: outward).
TEST(LocalizationTest, DetectedCentroidsOfRenderedGridBallsMeetTheGoals) {
  testing::TwinDataOptions o;
  o.residual_amplitude_px = 0.0;
  o.ball_finder = testing::DetectorBallFinder(testing::TwinData(o, 0).true_cell());
  testing::TwinData data(o, testing::TestSeed() + 6);
  const cell::WorkCell& cell = data.true_cell();
  const std::vector<testing::TwinBall> balls = data.GridBalls();
  // Every ball in the image is found: 54 of the 70 corners are in the lab image.
  EXPECT_EQ(data.grid_counts().detected, data.grid_counts().known);
  ASSERT_GE(balls.size(), 50u);
  const BallLocalizer localizer(cell);
  const Eigen::Vector2d centre(0.5 * (cell.camera.width() - 1), 0.5 * (cell.camera.height() - 1));
  double sum = 0.0, max_error = 0.0, radial_bias = 0.0;
  for (const testing::TwinBall& b : balls) {
    const BallLocation at = localizer.Locate(b.observation.pixel, b.observation.radius_mm);
    ASSERT_TRUE(at.ok()) << at.reason;
    const double e = (at.p_base - b.p_base).norm();
    sum += e;
    max_error = std::max(max_error, e);
    radial_bias +=
        (b.observation.pixel - b.silhouette_px).dot((b.silhouette_px - centre).normalized());
  }
  const double mean_error = sum / balls.size();
  radial_bias /= balls.size();
  RecordProperty("mean_error_mm", std::to_string(mean_error));
  RecordProperty("max_error_mm", std::to_string(max_error));
  RecordProperty("radial_bias_px", std::to_string(radial_bias));
  EXPECT_LE(mean_error, 0.3);
  EXPECT_LE(max_error, 1.0);
  EXPECT_LT(std::abs(radial_bias), 0.3);
}

TEST(LocalizationTest, BadInputAndRaysThatMiss) {
  const cell::WorkCell cell = cell::LoadWorkCell("");
  const BallLocalizer localizer(cell);
  EXPECT_THROW(localizer.Locate({std::nan(""), 3.0}, 10.0), Error);
  EXPECT_THROW(localizer.Locate({300.0, 300.0}, -1.0), Error);
  // Far outside the fisheye's field of view: an expected failure with a reason.
  const BallLocation at = localizer.Locate({1e5, 1e5}, 10.0);
  EXPECT_FALSE(at.ok());
  EXPECT_FALSE(at.reason.empty());
  LocalizationOptions bad;
  bad.silhouette_points = 3;
  EXPECT_THROW(BallLocalizer(cell, bad), Error);
}

TEST(LocalizationTest, WorkCellFileCarriesTheCorrection) {
  std::mt19937_64 rng(testing::TestSeed() + 4);
  cell::WorkCell cell = cell::LoadWorkCell("");
  cell.radial_correction = RandomCorrection(&rng);
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "loc_cell";
  std::filesystem::create_directories(dir);
  cell::WriteWorkCellFile(dir / "cell.yaml", cell);
  const cell::WorkCell back = cell::ReadWorkCellFile(dir / "cell.yaml");
  EXPECT_EQ(back.radial_correction.coefficients_px(), cell.radial_correction.coefficients_px());
  EXPECT_EQ(back.radial_correction.centre_px(), cell.radial_correction.centre_px());
  EXPECT_EQ(back.radial_correction.max_radius_px(), cell.radial_correction.max_radius_px());
  // A cell without a correction writes none (the lab cell's file is unchanged).
  cell::WriteWorkCellFile(dir / "plain.yaml", cell::LoadWorkCell(""));
  EXPECT_TRUE(cell::ReadWorkCellFile(dir / "plain.yaml").radial_correction.empty());
  // A correction from another camera size is caught.
  cell::WorkCell small = cell;
  small.camera = camera::Camera(cell.camera.type(), 320, 240, cell.camera.params());
  EXPECT_THROW(small.Validate("small"), Error);
  // A bad value names the field.
  {
    std::ifstream in(dir / "cell.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const size_t at = text.find("max_radius_px: ");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, text.find('\n', at) - at, "max_radius_px: .nan");
    std::ofstream(dir / "bad.yaml") << text;
  }
  try {
    cell::ReadWorkCellFile(dir / "bad.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_radius_px"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pickplace::calib
