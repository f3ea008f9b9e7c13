#include "pickplace/datasets/true_lens.h"

#include <gtest/gtest.h>

#include <random>

#include "pickplace/camera/camera_io.h"
#include "pickplace/core/error.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::datasets {
namespace {

TEST(TrueLensTest, ResidualIsInvertedExactlyOverTheImage) {
  const camera::Camera camera = camera::LoadCamera("", "lab_camera.yaml");
  const TrueLens lens(camera, LensResidual::Centered(800, 600, 0.6, 250.0));
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> ux(-0.5, 799.5), uy(-0.5, 599.5);
  double worst = 0.0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector2d px(ux(rng), uy(rng));
    Eigen::Vector3d ray;
    ASSERT_TRUE(lens.Unproject(px, &ray));
    EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
    Eigen::Vector2d back;
    ASSERT_TRUE(lens.Project(ray * 300.0, &back));
    worst = std::max(worst, (back - px).norm());
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(TrueLensTest, ResidualDisplacesRadiallyByItsAmplitude) {
  const camera::Camera camera = camera::LoadCamera("", "lab_camera.yaml");
  const LensResidual r = LensResidual::Centered(800, 600, 0.5, 200.0);
  const TrueLens plain(camera), rippled(camera, r);
  std::mt19937_64 rng(testing::TestSeed() + 1);
  std::uniform_real_distribution<double> u(-150, 150);
  double largest = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), 300.0);
    Eigen::Vector2d a, b;
    ASSERT_TRUE(plain.Project(p, &a));
    ASSERT_TRUE(rippled.Project(p, &b));
    const Eigen::Vector2d radial = (a - r.center_px).normalized();
    const double shift = (b - a).dot(radial);
    const double expected = 0.5 * std::sin(2 * std::numbers::pi * (a - r.center_px).norm() / 200.0);
    EXPECT_NEAR(shift, expected, 1e-9);
    EXPECT_NEAR((b - a - shift * radial).norm(), 0.0, 1e-9);  // no tangential part
    largest = std::max(largest, std::abs(shift));
  }
  EXPECT_GT(largest, 0.45);
}

TEST(TrueLensTest, NonInvertibleOrNonFiniteResidualsAreRejected) {
  const camera::Camera camera = camera::LoadCamera("", "lab_camera.yaml");
  std::string why;
  EXPECT_FALSE(LensResidual::Centered(800, 600, 40.0, 200.0).IsValid(&why));
  EXPECT_NE(why.find("invertible"), std::string::npos);
  EXPECT_THROW(TrueLens(camera, LensResidual::Centered(800, 600, 40.0, 200.0)), Error);
  EXPECT_THROW(TrueLens(camera, LensResidual::Centered(800, 600, 0.1, 0.0)), Error);
  EXPECT_THROW(TrueLens(camera, LensResidual::Centered(800, 600, NAN, 100.0)), Error);
}

}  // namespace
}  // namespace pickplace::datasets
