// Registration: PnP for every camera model, base_T_camera recovered from twin corners within its
// reported uncertainty, outlier rejection, and bad input.
#include "pickplace/calib/registration.h"

#include <gtest/gtest.h>

#include "pickplace/camera/camera_io.h"
#include "pickplace/core/error.h"
#include "pickplace/testing/registration_twin_data.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

// chi-square with 6 degrees of freedom at p = 0.999: a correct covariance is exceeded once in a
// thousand trials.
constexpr double kChi2Six999 = 22.46;
constexpr int kTrials = 4;

// Exact-lens twin data (no residual), so the only error left is the corner noise.
testing::TwinDataOptions ExactLens() {
  testing::TwinDataOptions o;
  o.residual_amplitude_px = 0.0;
  return o;
}

TEST(RegistrationTest, PnPRecoversTheBoardPoseForEveryModel) {
  const cell::WorkCell cell = cell::LoadWorkCell("");
  const Eigen::Isometry3d camera_T_board = cell.base_T_camera.inverse() * cell.base_T_board;
  for (const camera::Camera& camera :
       {cell.camera, camera::LoadCamera("", "lab_camera_kb4.yaml")}) {
    SCOPED_TRACE(camera.ToString());
    std::vector<CornerObservation> corners;
    for (int id = 0; id < cell.board.NumInnerCorners(); ++id) {
      Eigen::Vector2d uv;
      if (camera.Project(camera_T_board * cell.board.CornerPoint(id), &uv) && camera.IsInImage(uv))
        corners.push_back({id, uv});
    }
    ASSERT_GE(corners.size(), 20u);
    std::string why;
    const auto pose = EstimateBoardPose(camera, cell.board, corners, &why);
    ASSERT_TRUE(pose) << why;
    const Eigen::Matrix<double, 6, 1> d = PoseDifference(*pose, camera_T_board);
    EXPECT_LT(d.head<3>().norm(), 1e-6);
    EXPECT_LT(d.tail<3>().norm(), 1e-4);
  }
}

TEST(RegistrationTest, NoiseFreeCornersGiveTheExactPose) {
  testing::TwinDataOptions o = ExactLens();
  o.corner_noise_px = 0.0;
  testing::TwinData data(o, testing::TestSeed());
  const cell::WorkCell& truth = data.true_cell();
  RegistrationSummary s;
  RegistrationOptions ro;
  ro.corner_sigma_px = 0.3;
  const auto base_T_camera =
      RegisterCamera(truth.camera, truth.board, truth.base_T_board, data.BoardViews(), ro, &s);
  ASSERT_TRUE(base_T_camera) << s.BriefReport();
  const Eigen::Matrix<double, 6, 1> e = PoseDifference(*base_T_camera, truth.base_T_camera);
  EXPECT_LT(e.head<3>().norm(), 1e-7) << e.transpose();
  EXPECT_LT(e.tail<3>().norm(), 1e-5) << e.transpose();
  EXPECT_LT(s.rms_px, 1e-6);
}

TEST(RegistrationTest, RecoversTrueBaseTCameraWithinItsUncertainty) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  for (int trial = 0; trial < kTrials; ++trial) {
    testing::TwinData data(ExactLens(), seed + trial);
    const cell::WorkCell& truth = data.true_cell();
    RegistrationSummary s;
    const auto base_T_camera =
        RegisterCamera(truth.camera, truth.board, truth.base_T_board, data.BoardViews(), {}, &s);
    ASSERT_TRUE(base_T_camera) << s.BriefReport();
    const Eigen::Matrix<double, 6, 1> e = PoseDifference(*base_T_camera, truth.base_T_camera);
    const double chi2 = e.dot(s.covariance.ldlt().solve(e));
    EXPECT_LT(chi2, kChi2Six999) << s.BriefReport() << "\nerror " << e.transpose();
    // The noise is 0.3 px: the camera centre is known to well under a millimetre ...
    EXPECT_LT(e.tail<3>().norm(), 1.0) << s.BriefReport();
    EXPECT_LT(s.translation_sigma_mm.maxCoeff(), 0.5);
    // ... and the residual estimate matches the noise that was added.
    EXPECT_NEAR(s.corner_sigma_px, 0.3, 0.05);
    // Gaussian noise beyond 4 sigma is rare: a handful of corners at most.
    EXPECT_LE(s.corners_rejected, 3);
  }
}

TEST(RegistrationTest, RejectsAGrossCornerOutlier) {
  testing::TwinData data(ExactLens(), testing::TestSeed() + 7);
  const cell::WorkCell& truth = data.true_cell();
  std::vector<CalibrationView> views = data.BoardViews();
  ASSERT_FALSE(views[0].corners.empty());
  views[0].corners[0].pixel += Eigen::Vector2d(25.0, -18.0);  // a mislabelled corner
  RegistrationSummary s;
  const auto base_T_camera =
      RegisterCamera(truth.camera, truth.board, truth.base_T_board, views, {}, &s);
  ASSERT_TRUE(base_T_camera) << s.BriefReport();
  EXPECT_GE(s.corners_rejected, 1);
  EXPECT_LT(PoseDifference(*base_T_camera, truth.base_T_camera).tail<3>().norm(), 1.0);
}

TEST(RegistrationTest, NoBoardIsAnExpectedFailure) {
  const cell::WorkCell cell = cell::LoadWorkCell("");
  RegistrationSummary s;
  std::vector<CalibrationView> views = {{"empty.png", {}}};
  EXPECT_FALSE(RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &s));
  EXPECT_EQ(s.termination, RegistrationTermination::kTooFewCorners);
  EXPECT_NE(s.BriefReport().find("corners"), std::string::npos);
}

TEST(RegistrationTest, BadInputThrowsNamingTheImage) {
  const cell::WorkCell cell = cell::LoadWorkCell("");
  RegistrationSummary s;
  std::vector<CalibrationView> views = {{"bad.png", {{999, {1.0, 2.0}}}}};
  try {
    RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &s);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
  views = {{"nan.png", {{3, {std::nan(""), 2.0}}}}};
  EXPECT_THROW(RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &s), Error);
  RegistrationOptions bad;
  bad.min_corners = 2;
  EXPECT_THROW(RegisterCamera(cell.camera, cell.board, cell.base_T_board, {}, bad, &s), Error);
}

}  // namespace
}  // namespace pickplace::calib
