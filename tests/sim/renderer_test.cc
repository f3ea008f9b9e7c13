#include "pickplace/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"
#include "sim_test_support.h"

namespace pickplace::sim {
namespace {

// cornerSubPix settings for the accuracy check: a 5 px half-window fits inside the smallest
// squares of the calibration views; the start is off by up to a pixel.
constexpr int kSubPixHalfWindow = 5;
constexpr double kStartOffsetPx = 1.0;
constexpr double kCornerRmsGoalPx = 0.05;  // the goal on sharp renders
constexpr int kViews = 8;
// The lab lens's softness. With no blur at all cornerSubPix itself scatters by 0.043-0.062 px
// RMS (its gradients alias on perfectly sharp edges): the render is then still exact (see
// AnalyticCheckerMatchesDenseSupersampling), the finder is not.
constexpr double kLensBlurPx = 0.5;

using testing::kSanitized;
using testing::LabTwin;
using testing::SmallTwin;

TEST(RendererTest, InterpolatedSubpixelRaysAreExact) {
  // Bilinear interpolation between the exact corner rays of a pixel, normalised.
  EXPECT_LT(LabTwin().renderer().MaxInterpolationErrorPx(), 1e-3);
}

TEST(RendererTest, CornerSubPixOnSharpRendersFindsTheTrueCorners) {
  if (kSanitized) GTEST_SKIP() << "a statistical goal: checked in the Release run";
  const Twin& twin = LabTwin();
  CalibrationViewOptions view;
  view.arm_probability = 0.0;
  const uint64_t seed = ::pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  double sum2 = 0.0;
  int n = 0;
  for (int v = 0; v < kViews; ++v) {
    const Scene scene = SampleCalibrationView(twin, view, seed + v);
    RenderOptions sharp = RenderOptions::Sharp();
    sharp.blur_sigma_px = kLensBlurPx;
    const SyntheticImage shot = twin.Render(scene, sharp, seed + v);
    cv::Mat gray;
    cv::cvtColor(shot.image, gray, cv::COLOR_BGR2GRAY);
    std::vector<cv::Point2f> start;
    std::vector<Eigen::Vector2d> truth;
    for (size_t k = 0; k < shot.truth.corners.size(); ++k) {
      const datasets::CornerTruth& c = shot.truth.corners[k];
      if (!c.visible || !twin.lens().IsInImage(c.pixel, 3 * kSubPixHalfWindow)) continue;
      const double phase = 2.399963 * static_cast<double>(k + 7 * v);  // golden-angle spread
      start.emplace_back(c.pixel.x() + kStartOffsetPx * std::cos(phase),
                         c.pixel.y() + kStartOffsetPx * std::sin(phase));
      truth.push_back(c.pixel);
    }
    ASSERT_GT(start.size(), 10u);
    cv::cornerSubPix(gray, start, cv::Size(kSubPixHalfWindow, kSubPixHalfWindow), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    for (size_t i = 0; i < start.size(); ++i) {
      sum2 += (Eigen::Vector2d(start[i].x, start[i].y) - truth[i]).squaredNorm();
      ++n;
    }
  }
  const double rms = std::sqrt(sum2 / n);
  RecordProperty("corner_rms_px", std::to_string(rms));
  EXPECT_LT(rms, kCornerRmsGoalPx) << n << " corners";
}

TEST(RendererTest, SameSeedSameBytesOtherSeedOtherNoise) {
  const Twin& twin = SmallTwin();
  const Scene scene = twin.EmptyScene();
  const RenderOutput a = twin.renderer().Render(scene, RenderOptions(), 7);
  const RenderOutput b = twin.renderer().Render(scene, RenderOptions(), 7);
  const RenderOutput c = twin.renderer().Render(scene, RenderOptions(), 8);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_INF), 0.0);
  // Noise is noise: a small mean difference, no structure.
  cv::Mat diff;
  cv::absdiff(a.image, c.image, diff);
  EXPECT_GT(cv::mean(diff)[1], 0.5);
  EXPECT_LT(cv::mean(diff)[1], 6.0);
}

TEST(RendererTest, AdaptiveSupersamplingMatchesFullSupersampling) {
  const Twin& twin = SmallTwin();
  BallSceneOptions balls;
  balls.gripper_probability = 1.0;
  const Scene scene = SampleBallScene(twin, balls, ::pickplace::testing::TestSeed());
  RenderOptions adaptive = RenderOptions::Sharp();
  RenderOptions full = adaptive;
  full.adaptive = false;
  const RenderOutput a = twin.renderer().Render(scene, adaptive, 1);
  const RenderOutput f = twin.renderer().Render(scene, full, 1);
  EXPECT_LT(a.stats.rays * 4, f.stats.rays);  // the point of it
  cv::Mat diff;
  cv::absdiff(a.image, f.image, diff);
  cv::Mat gray;
  cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
  // Interiors differ by the box filter of smooth shading only; edges by the jitter pattern.
  EXPECT_LT(cv::mean(gray)[0], 0.5);
  EXPECT_LT(cv::countNonZero(gray > 12), static_cast<int>(gray.total() / 200));
}

// The closed-form checker filter against brute force: 16 x 16 rays in every pixel of a sharp,
// linear render of a tilted board. They differ by the brute force's sampling noise only.
TEST(RendererTest, AnalyticCheckerMatchesDenseSupersampling) {
  if (kSanitized) GTEST_SKIP() << "256 rays per pixel: checked in the Release run";
  const Twin& twin = SmallTwin();
  CalibrationViewOptions view;
  view.arm_probability = 0.0;
  const Scene scene = SampleCalibrationView(twin, view, ::pickplace::testing::TestSeed() + 100);
  // Same N in both: pixels that are supersampled in both get the same rays, so only the
  // checker pixels filtered in closed form can differ.
  RenderOptions analytic = RenderOptions::Sharp();
  analytic.supersampling = 16;
  RenderOptions dense = analytic;
  dense.adaptive = false;
  const RenderOutput a = twin.renderer().Render(scene, analytic, 1);
  const RenderOutput d = twin.renderer().Render(scene, dense, 1);
  ASSERT_GT(a.stats.analytic_pixels, 300);
  cv::Mat ga, gd;
  cv::cvtColor(a.image, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(d.image, gd, cv::COLOR_BGR2GRAY);
  cv::Mat diff;
  cv::absdiff(ga, gd, diff);
  // 256 stratified samples put an edge pixel within ~1/64 of its true coverage: 3-4 levels of
  // the ~190-level black-white step, rarely more.
  const double differing = std::max(1, cv::countNonZero(diff > 0));
  EXPECT_LT(cv::sum(diff)[0] / differing, 4.0);
  EXPECT_LT(cv::countNonZero(diff > 8), static_cast<int>(diff.total() / 1000));
  // No bias: the signed differences average out.
  cv::Mat signed_diff;
  cv::subtract(ga, gd, signed_diff, cv::noArray(), CV_32F);
  EXPECT_LT(std::abs(cv::sum(signed_diff)[0]) / differing, 0.3);
}

TEST(RendererTest, InvalidOptionsAreRejected) {
  RenderOptions o;
  std::string why;
  o.supersampling = 0;
  EXPECT_FALSE(o.IsValid(&why));
  o = RenderOptions();
  o.blur_sigma_px = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("blur_sigma_px"), std::string::npos);
  o = RenderOptions();
  o.vignetting = 1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(LabTwin().renderer().Render(LabTwin().EmptyScene(), o, 1), Error);
}

}  // namespace
}  // namespace pickplace::sim
