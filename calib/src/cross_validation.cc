#include "pickplace/calib/cross_validation.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/pose_math.h"
#include "pickplace/core/error.h"
#include "pickplace/core/statistics.h"

namespace pickplace::calib {
namespace {

// Gauss-Newton on the rotation: iterations, finite-difference step [rad] and convergence [rad].
constexpr int kRotationIterations = 20;
constexpr double kRotationStepRad = 1e-7;
constexpr double kRotationConvergedRad = 1e-12;
// The halves agree when the difference stays within this many combined sigmas.
constexpr double kConsistentSigmas = 2.0;

}  // namespace

ProjectionDifference CompareCameras(const camera::Camera& a, const camera::Camera& b, int cols,
                                    int rows, const std::vector<char>* region, bool fit_rotation) {
  if (a.width() != b.width() || a.height() != b.height()) {
    throw Error(fmt::format("compare cameras: image sizes differ ({}x{} and {}x{})", a.width(),
                            a.height(), b.width(), b.height()));
  }
  if (cols < 2 || rows < 2) {
    throw Error(fmt::format("compare cameras: grid must be at least 2x2, got {}x{}", cols, rows));
  }
  if (region != nullptr && static_cast<int>(region->size()) != cols * rows) {
    throw Error(fmt::format("compare cameras: region has {} cells, the grid {}", region->size(),
                            cols * rows));
  }
  ProjectionDifference d;
  d.cols = cols;
  d.rows = rows;
  d.in_region = region != nullptr ? *region : std::vector<char>(cols * rows, 1);
  const double cell_w = static_cast<double>(a.width()) / cols;
  const double cell_h = static_cast<double>(a.height()) / rows;
  std::vector<Eigen::Vector3d> rays(cols * rows);
  std::vector<char> valid(cols * rows, 0);
  for (int gy = 0; gy < rows; ++gy) {
    for (int gx = 0; gx < cols; ++gx) {
      const int k = gy * cols + gx;
      const Eigen::Vector2d q((gx + 0.5) * cell_w - 0.5, (gy + 0.5) * cell_h - 0.5);
      d.pixels.push_back(q);
      valid[k] = a.Unproject(q, &rays[k]) ? 1 : 0;
    }
  }
  auto residuals = [&](const Eigen::Matrix3d& R, std::vector<double>* out, bool region_only) {
    double sum = 0.0;
    int n = 0;
    out->assign(cols * rows, std::numeric_limits<double>::quiet_NaN());
    for (int k = 0; k < cols * rows; ++k) {
      if (!valid[k]) continue;
      Eigen::Vector2d uv;
      if (!b.Project(R * rays[k], &uv) || !uv.allFinite()) continue;
      (*out)[k] = (uv - d.pixels[k]).norm();
      if (region_only && !d.in_region[k]) continue;
      sum += (*out)[k] * (*out)[k];
      ++n;
    }
    return n > 0 ? sum / n : std::numeric_limits<double>::infinity();
  };
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (fit_rotation) {
    // Gauss-Newton on a rotation vector applied on the left, with a numeric Jacobian.
    for (int it = 0; it < kRotationIterations; ++it) {
      Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
      Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
      for (int k = 0; k < cols * rows; ++k) {
        if (!valid[k] || !d.in_region[k]) continue;
        Eigen::Vector2d uv;
        if (!b.Project(R * rays[k], &uv) || !uv.allFinite()) continue;
        Eigen::Matrix<double, 2, 3> J;
        bool ok = true;
        for (int c = 0; c < 3 && ok; ++c) {
          Eigen::Vector3d w = Eigen::Vector3d::Zero();
          w(c) = kRotationStepRad;
          Eigen::Vector2d up, um;
          ok = b.Project(internal::RotationExp(w) * R * rays[k], &up) &&
               b.Project(internal::RotationExp(-w) * R * rays[k], &um);
          J.col(c) = (up - um) / (2.0 * kRotationStepRad);
        }
        if (!ok) continue;
        const Eigen::Vector2d r = uv - d.pixels[k];
        JtJ += J.transpose() * J;
        Jtr += J.transpose() * r;
      }
      const Eigen::Vector3d step = -JtJ.ldlt().solve(Jtr);
      if (!step.allFinite()) break;
      R = internal::RotationExp(step) * R;
      if (step.norm() < kRotationConvergedRad) break;
    }
  }
  d.b_R_a = R;
  residuals(R, &d.difference_px, false);
  double sum = 0.0, sum_region = 0.0;
  int n = 0, n_region = 0;
  for (int k = 0; k < cols * rows; ++k) {
    const double e = d.difference_px[k];
    if (std::isnan(e)) continue;
    sum += e * e;
    ++n;
    d.max_px = std::max(d.max_px, e);
    if (d.in_region[k]) {
      sum_region += e * e;
      ++n_region;
      d.max_region_px = std::max(d.max_region_px, e);
    }
  }
  d.rms_px = n > 0 ? std::sqrt(sum / n) : 0.0;
  d.rms_region_px = n_region > 0 ? std::sqrt(sum_region / n_region) : 0.0;
  return d;
}

std::string_view CrossValidationSplitName(CrossValidationSplit split) {
  switch (split) {
    case CrossValidationSplit::kOddEven:
      return "odd-even";
  }
  return "unknown";
}

CrossValidationSplit ParseCrossValidationSplit(std::string_view name) {
  if (name == "odd-even") return CrossValidationSplit::kOddEven;
  throw Error(fmt::format("unknown cross-validation split '{}': expected odd-even", name));
}

CrossValidationResult CrossValidate(const cell::Board& board, int width_px, int height_px,
                                    const std::vector<CalibrationView>& views,
                                    const CalibrationOptions& options, CrossValidationSplit split) {
  std::vector<CalibrationView> halves[2];
  for (size_t i = 0; i < views.size(); ++i) {
    switch (split) {
      case CrossValidationSplit::kOddEven:
        halves[i % 2].push_back(views[i]);
        break;
    }
  }
  CrossValidationResult r;
  CalibrationOptions o = options;
  o.compute_uncertainty = true;
  r.first_camera = Calibrate(board, width_px, height_px, halves[0], o, &r.first);
  r.second_camera = Calibrate(board, width_px, height_px, halves[1], o, &r.second);
  if (!r.first_camera || !r.second_camera || !r.first.uncertainty || !r.second.uncertainty) {
    return r;
  }
  const ProjectionUncertainty& ua = *r.first.uncertainty;
  const ProjectionUncertainty& ub = *r.second.uncertainty;
  std::vector<char> region(ua.cols * ua.rows, 0);
  for (size_t k = 0; k < region.size(); ++k) {
    region[k] = ua.in_board_region[k] || ub.in_board_region[k];
  }
  r.difference = CompareCameras(*r.first_camera, *r.second_camera, ua.cols, ua.rows, &region);
  // The difference of two independent calibrations after one rotation fitted over the union: each
  // half's projection covariance with the rotation taken out over that same region (not over its
  // own boards, as its own map does), and the two covariances add.
  const ProjectionUncertainty ca = ComputeProjectionUncertainty(
      *r.first_camera, r.first.param_covariance, ua.cols, ua.rows, region);
  const ProjectionUncertainty cb = ComputeProjectionUncertainty(
      *r.second_camera, r.second.param_covariance, ua.cols, ua.rows, region);
  r.combined_sigma_px.resize(region.size());
  std::vector<double> ratios;
  for (size_t k = 0; k < region.size(); ++k) {
    r.combined_sigma_px[k] = LargestSigma(ca.covariance_px2[k] + cb.covariance_px2[k]);
    const double diff = r.difference->difference_px[k];
    if (!region[k] || std::isnan(diff) || !(r.combined_sigma_px[k] > 0.0)) continue;
    ratios.push_back(diff / r.combined_sigma_px[k]);
    r.max_ratio_region = std::max(r.max_ratio_region, ratios.back());
  }
  r.median_ratio_region = ratios.empty() ? 0.0 : Median(ratios);
  r.consistent = !ratios.empty() && r.max_ratio_region <= kConsistentSigmas;
  return r;
}

}  // namespace pickplace::calib
