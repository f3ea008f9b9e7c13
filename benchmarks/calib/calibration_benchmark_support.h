// Shared by the calibration benchmarks: synthetic views of the lab lens and OpenCV's
// cv::fisheye::calibrate on the same corners.
#pragma once

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "pickplace/calib/calibration.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::calib::bench {

inline constexpr int kWidth = 800;
inline constexpr int kHeight = 600;

// The lab lens as KB4 (close to config/lab_camera_kb4.yaml).
inline camera::Camera LabKb4Camera() {
  Eigen::VectorXd p(8);
  p << 880.4, 880.1, 476.2, 303.5, -0.215, -0.19, 0.95, -1.9;
  return camera::Camera(camera::CameraModelType::kKannalaBrandt4, kWidth, kHeight, p);
}

struct OpenCvResult {
  bool ok = false;
  std::string error;
  double time_s = 0.0;
  double rms_px = 0.0;  // per corner: sqrt(mean squared error norm), as CalibrationSummary
};

// cv::fisheye::calibrate with CALIB_RECOMPUTE_EXTRINSIC (without it, it diverges on these
// lenses) and CALIB_FIX_SKEW (our KB4 has no skew), on the same corners.
inline OpenCvResult OpenCvFisheyeCalibrate(const cell::Board& board,
                                           const std::vector<CalibrationView>& views) {
  std::vector<std::vector<cv::Point3d>> object(views.size());
  std::vector<std::vector<cv::Point2d>> image(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    for (const CornerObservation& c : views[i].corners) {
      const Eigen::Vector3d p = board.CornerPoint(c.id);
      object[i].emplace_back(p.x(), p.y(), p.z());
      image[i].emplace_back(c.pixel.x(), c.pixel.y());
    }
  }
  OpenCvResult r;
  cv::Matx33d K;
  cv::Vec4d D;
  std::vector<cv::Vec3d> rvecs, tvecs;
  const Stopwatch watch;
  try {
    cv::fisheye::calibrate(
        object, image, cv::Size(kWidth, kHeight), K, D, rvecs, tvecs,
        cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    r.time_s = watch.ElapsedSeconds();
    r.error = e.what();
    return r;
  }
  r.time_s = watch.ElapsedSeconds();
  double sum = 0.0;
  int n = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    std::vector<cv::Point2d> projected;
    cv::fisheye::projectPoints(object[i], projected, rvecs[i], tvecs[i], K, D);
    for (size_t k = 0; k < projected.size(); ++k) {
      const double dx = projected[k].x - image[i][k].x, dy = projected[k].y - image[i][k].y;
      sum += dx * dx + dy * dy;
      ++n;
    }
  }
  r.rms_px = std::sqrt(sum / std::max(n, 1));
  r.ok = std::isfinite(r.rms_px);
  return r;
}

inline bool OpenCvAcceptsView(const cell::Board& board, const CalibrationView& view) {
  return OpenCvFisheyeCalibrate(board, {view}).ok;
}

struct SyntheticViewOptions {
  int views = 25;
  double noise_px = 0.2;
  // Board centres are aimed within this fraction of the image half-size around its centre;
  // OpenCV's fisheye initialisation fails on boards near the image corners.
  double aim_fraction = 0.5;
  double max_tilt_rad = 0.5;
  int min_corners = 40;
  // Keep only views cv::fisheye::calibrate can initialise on their own (its InitExtrinsics
  // asserts on some views, seemingly at random: the comparison needs a set it can run on).
  bool opencv_compatible = true;
};

// Boards 250-450 mm away, tilted and rolled, corners in the image with Gaussian noise.
inline std::vector<CalibrationView> SyntheticViews(const camera::Camera& camera,
                                                   const cell::Board& board,
                                                   const SyntheticViewOptions& o, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, o.noise_px);
  const Eigen::Vector3d centre(0.5 * (board.InnerCols() - 1) * board.square_mm,
                               0.5 * (board.InnerRows() - 1) * board.square_mm, 0.0);
  std::vector<CalibrationView> views;
  while (static_cast<int>(views.size()) < o.views) {
    const Eigen::Vector2d aim(0.5 * kWidth * (1.0 + o.aim_fraction * u(rng)),
                              0.5 * kHeight * (1.0 + o.aim_fraction * u(rng)));
    Eigen::Vector3d ray;
    if (!camera.Unproject(aim, &ray)) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(0.5 * u(rng), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(o.max_tilt_rad * u(rng), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(o.max_tilt_rad * u(rng), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix();
    T.translation() = (350.0 + 100.0 * u(rng)) * ray - T.linear() * centre;
    CalibrationView v;
    v.name = fmt::format("view{}", views.size());
    for (int id = 0; id < board.NumInnerCorners(); ++id) {
      Eigen::Vector2d uv;
      if (!camera.Project(T * board.CornerPoint(id), &uv) || !camera.IsInImage(uv, 2.0)) continue;
      v.corners.push_back({id, uv + Eigen::Vector2d(noise(rng), noise(rng))});
    }
    if (static_cast<int>(v.corners.size()) < o.min_corners) continue;
    if (o.opencv_compatible && !OpenCvAcceptsView(board, v)) continue;
    views.push_back(std::move(v));
  }
  return views;
}

// Our solve as compared with OpenCV: same corners, no outlier rejection (OpenCV has none), no
// covariance (OpenCV computes none for fisheye), one thread.
inline CalibrationOptions ComparableOptions() {
  CalibrationOptions o;
  o.model = camera::CameraModelType::kKannalaBrandt4;
  o.compute_uncertainty = false;
  o.reject_outliers = false;
  o.robust_loss = RobustLoss::kNone;
  o.num_threads = 1;
  return o;
}

}  // namespace pickplace::calib::bench
