// Fitting one camera model to another: exact recovery of a model from itself, the lab camera's
// kb4 twin in config/lab_camera_kb4.yaml, and the failure when a model cannot see the image.
#include "pickplace/calib/camera_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "pickplace/camera/camera_io.h"
#include "pickplace/core/error.h"

namespace pickplace::calib {
namespace {

namespace fs = std::filesystem;

// Coarser grids than the defaults keep the test fast; the fit itself is the same.
CameraFitOptions FastOptions() {
  CameraFitOptions options;
  options.grid_step_px = 10.0;
  options.evaluation_step_px = 5.0;
  return options;
}

camera::Camera LabCamera() {
  return camera::ReadCameraFile(fs::path(PICKPLACE_SOURCE_DIR) / "config" / "lab_camera.yaml");
}

// Largest pixel difference between two cameras for the same rays, over a grid of the image.
double MaxDifferencePx(const camera::Camera& a, const camera::Camera& b, double step_px) {
  double max_difference = 0.0;
  for (double y = -0.5; y <= a.height() - 0.5; y += step_px) {
    for (double x = -0.5; x <= a.width() - 0.5; x += step_px) {
      Eigen::Vector3d ray;
      Eigen::Vector2d uv;
      if (!a.Unproject({x, y}, &ray) || !b.Project(ray, &uv)) return camera::internal::kInfinity;
      max_difference = std::max(max_difference, (uv - Eigen::Vector2d(x, y)).norm());
    }
  }
  return max_difference;
}

TEST(CameraFitTest, RecoversEachModelFromItself) {
  Eigen::VectorXd kb4(8);
  kb4 << 568.2, 569.1, 401.3, 302.6, -0.052, 0.011, -0.0031, 0.00042;
  Eigen::VectorXd pinhole(9);
  pinhole << 512.4, 513.0, 398.7, 301.1, -0.31, 0.12, 0.0011, -0.00052, -0.021;
  for (const camera::Camera& truth :
       {camera::Camera(camera::CameraModelType::kKannalaBrandt4, 800, 600, kb4),
        camera::Camera(camera::CameraModelType::kPinholeRadtan, 800, 600, pinhole), LabCamera()}) {
    CameraFitSummary summary;
    const camera::Camera fitted = FitCameraModel(truth, truth.type(), FastOptions(), &summary);
    SCOPED_TRACE(summary.BriefReport());
    ASSERT_TRUE(summary.IsUsable());
    EXPECT_LT(summary.rms_error_px, 1e-9);
    EXPECT_LT(summary.max_error_px, 1e-8);
    EXPECT_GT(summary.num_samples, 4000);
    for (int i = 0; i < truth.num_params(); ++i) {
      // Relative to the parameter's effect: higher coefficients are weakly determined.
      EXPECT_NEAR(fitted.params()[i], truth.params()[i],
                  1e-6 * std::max(1.0, std::abs(truth.params()[i])))
          << truth.model_name() << " " << truth.ParamName(i);
    }
  }
}

TEST(CameraFitTest, LabKb4ConfigIsTheFitOfTheLabCamera) {
  const camera::Camera lab = LabCamera();
  const camera::Camera committed =
      camera::ReadCameraFile(fs::path(PICKPLACE_SOURCE_DIR) / "config" / "lab_camera_kb4.yaml");
  ASSERT_EQ(committed.type(), camera::CameraModelType::kKannalaBrandt4);
  EXPECT_EQ(committed.width(), lab.width());
  EXPECT_EQ(committed.height(), lab.height());

  // The config's own fit grid (the default); errors measured on a coarser one.
  CameraFitOptions options;
  options.evaluation_step_px = FastOptions().evaluation_step_px;
  CameraFitSummary summary;
  const camera::Camera refitted =
      FitCameraModel(lab, camera::CameraModelType::kKannalaBrandt4, options, &summary);
  SCOPED_TRACE(summary.BriefReport());
  ASSERT_EQ(summary.termination, CameraFitSummary::Termination::kConverged);
  // The numbers in the config's header: RMS 0.0078 px, max 0.126 px.
  EXPECT_LT(summary.rms_error_px, 0.009);
  EXPECT_LT(summary.max_error_px, 0.13);
  // The committed file is that fit (to a thousandth of a pixel: only rounding may differ).
  EXPECT_LT(MaxDifferencePx(lab, committed, 5.0), 0.13);
  EXPECT_LT(MaxDifferencePx(committed, refitted, 5.0), 2e-3);
}

TEST(CameraFitTest, ReportsAModelThatCannotSeeTheImage) {
  // A 230-degree fisheye on the image diagonal: no pinhole reaches its corners.
  Eigen::VectorXd kb4(8);
  kb4 << 200.0, 200.0, 399.5, 299.5, 0.0, 0.0, 0.0, 0.0;
  const camera::Camera fisheye(camera::CameraModelType::kKannalaBrandt4, 800, 600, kb4);
  CameraFitSummary summary;
  FitCameraModel(fisheye, camera::CameraModelType::kPinholeRadtan, FastOptions(), &summary);
  EXPECT_EQ(summary.termination, CameraFitSummary::Termination::kFailed);
  EXPECT_FALSE(summary.IsUsable());
  EXPECT_THAT(summary.BriefReport(), ::testing::HasSubstr("camera fit failed"));
  EXPECT_THAT(summary.message, ::testing::HasSubstr("degrees off the optical axis"));
}

TEST(CameraFitTest, RejectsInvalidOptions) {
  CameraFitOptions options;
  options.grid_step_px = 0.0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("grid_step_px"));
  CameraFitSummary summary;
  EXPECT_THROW(
      FitCameraModel(LabCamera(), camera::CameraModelType::kKannalaBrandt4, options, &summary),
      Error);
}

}  // namespace
}  // namespace pickplace::calib
