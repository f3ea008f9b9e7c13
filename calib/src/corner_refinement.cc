#include "pickplace/calib/corner_refinement.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "internal/option_checks.h"
#include "internal/saddle_model.h"
#include "internal/symmetry_refinement.h"
#include "pickplace/core/error.h"

namespace pickplace::calib {
namespace {

struct MethodName {
  CornerRefinementMethod method;
  const char* name;
};
constexpr MethodName kMethodNames[] = {
    {CornerRefinementMethod::kSaddleModel, "saddle"},
    {CornerRefinementMethod::kPointSymmetry, "symmetry"},
    {CornerRefinementMethod::kOpenCvCornerSubPix, "cornersubpix"},
    {CornerRefinementMethod::kNone, "none"},
};

// cornerSubPix termination, as OpenCV's samples use it.
constexpr int kCornerSubPixIterations = 40;
constexpr double kCornerSubPixEpsilon = 1e-3;
// The pre-blur patch extends this many blur sigmas beyond the window (the kernel's support).
constexpr double kBlurKernelSigmas = 3.0;

RefinedCorner RefineWithCornerSubPix(const cv::Mat& gray, const CornerSeed& seed, double radius,
                                     const CornerRefinementOptions& options) {
  RefinedCorner out;
  out.window_radius_px = radius;
  std::vector<cv::Point2f> pts = {
      cv::Point2f(static_cast<float>(seed.pixel.x()), static_cast<float>(seed.pixel.y()))};
  const int half = static_cast<int>(std::round(radius));
  cv::cornerSubPix(gray, pts, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                    kCornerSubPixIterations, kCornerSubPixEpsilon));
  out.pixel = Eigen::Vector2d(pts[0].x, pts[0].y);
  out.status = (out.pixel - seed.pixel).norm() > options.max_shift_fraction * radius
                   ? RefinementStatus::kMovedTooFar
                   : RefinementStatus::kOk;
  return out;
}

// The saddle and symmetry fits on a patch around the seed, smoothed by pre_blur_px.
RefinedCorner RefineOnPatch(const cv::Mat& gray, const CornerSeed& seed, double radius,
                            const CornerRefinementOptions& options) {
  auto fit = [&](const cv::Mat& image, const CornerSeed& s) {
    return options.method == CornerRefinementMethod::kSaddleModel
               ? internal::FitSaddleModel(image, s, radius, options)
               : internal::RefineBySymmetry(image, s, radius, options);
  };
  if (options.pre_blur_px <= 0.0) return fit(gray, seed);
  // Room for the window, the blur kernel and re-centring.
  const int half =
      static_cast<int>(std::ceil(radius + kBlurKernelSigmas * options.pre_blur_px)) + 2;
  const int x0 = std::max(0, static_cast<int>(std::floor(seed.pixel.x())) - half);
  const int y0 = std::max(0, static_cast<int>(std::floor(seed.pixel.y())) - half);
  const int x1 = std::min(gray.cols, static_cast<int>(std::floor(seed.pixel.x())) + half + 2);
  const int y1 = std::min(gray.rows, static_cast<int>(std::floor(seed.pixel.y())) + half + 2);
  cv::Mat patch;
  cv::GaussianBlur(gray(cv::Rect(x0, y0, x1 - x0, y1 - y0)), patch, cv::Size(0, 0),
                   options.pre_blur_px);
  const Eigen::Vector2d origin(x0, y0);
  CornerSeed local = seed;
  local.pixel -= origin;
  if (local.pattern_to_image) {
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift.block<2, 1>(0, 2) = -origin;
    local.pattern_to_image = shift * *seed.pattern_to_image;
  }
  RefinedCorner out = fit(patch, local);
  out.pixel += origin;
  return out;
}

}  // namespace

std::string_view CornerRefinementMethodName(CornerRefinementMethod method) {
  for (const MethodName& m : kMethodNames) {
    if (m.method == method) return m.name;
  }
  return "unknown";
}

CornerRefinementMethod ParseCornerRefinementMethod(std::string_view name) {
  std::string valid;
  for (const MethodName& m : kMethodNames) {
    if (name == m.name) return m.method;
    valid += valid.empty() ? m.name : fmt::format(", {}", m.name);
  }
  throw Error(fmt::format("unknown corner refinement '{}': expected one of {}", name, valid));
}

bool CornerRefinementOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.Require(window_fraction > 0.0 && window_fraction < 0.5, "window_fraction",
                       window_fraction, "in (0, 0.5)") &&
         ((min_window_radius_px >= 1.5 && max_window_radius_px >= min_window_radius_px) ||
          check.Fail(fmt::format("window radii must satisfy 1.5 <= min <= max, got {} and {}",
                                 min_window_radius_px, max_window_radius_px))) &&
         check.AtLeast("max_iterations", max_iterations, 1) &&
         check.Positive("convergence_px", convergence_px) &&
         check.Positive("max_shift_fraction", max_shift_fraction) &&
         check.Positive("max_residual_fraction", max_residual_fraction) &&
         check.Require(pre_blur_px >= 0.0 && pre_blur_px <= 3.0, "pre_blur_px", pre_blur_px,
                       "in [0, 3]") &&
         ((min_blur_px > 0.0 && max_blur_px > min_blur_px) ||
          check.Fail(fmt::format("blur limits must satisfy 0 < min < max, got {} and {}",
                                 min_blur_px, max_blur_px)));
}

RefinedCorner RefineCorner(const cv::Mat& gray, const CornerSeed& seed,
                           const CornerRefinementOptions& options) {
  // The window shrinks near the image border instead of losing the corner: corners near the edge
  // carry most of the information about the distortion.
  const double to_border = std::min({seed.pixel.x(), seed.pixel.y(), gray.cols - 1 - seed.pixel.x(),
                                     gray.rows - 1 - seed.pixel.y()}) -
                           1.0;
  double radius = seed.square_px > 0.0 ? options.window_fraction * seed.square_px
                                       : options.min_window_radius_px;
  radius = std::clamp(radius, options.min_window_radius_px, options.max_window_radius_px);
  radius = std::min(radius, to_border);
  if (radius < options.min_window_radius_px) {
    RefinedCorner out;
    out.status = RefinementStatus::kOutsideImage;
    out.pixel = seed.pixel;
    return out;
  }
  switch (options.method) {
    case CornerRefinementMethod::kSaddleModel:
    case CornerRefinementMethod::kPointSymmetry:
      return RefineOnPatch(gray, seed, radius, options);
    case CornerRefinementMethod::kOpenCvCornerSubPix:
      return RefineWithCornerSubPix(gray, seed, radius, options);
    case CornerRefinementMethod::kNone:
      break;
  }
  RefinedCorner out;
  out.status = RefinementStatus::kOk;
  out.pixel = seed.pixel;
  out.window_radius_px = radius;
  return out;
}

}  // namespace pickplace::calib
