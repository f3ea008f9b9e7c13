#include "pickplace/datasets/true_lens.h"

#include <fmt/format.h>
#include <cmath>
#include <numbers>

#include "pickplace/core/error.h"

namespace pickplace::datasets {
namespace {

// Newton on r + A sin(k r) = r' converges quadratically from r = r'; these bound the work.
constexpr int kMaxNewtonIterations = 20;
constexpr double kNewtonTolerancePx = 1e-12;
// Below this radius the displacement direction is undefined and the displacement is ~0.
constexpr double kMinRadiusPx = 1e-12;

}  // namespace

bool LensResidual::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (!std::isfinite(amplitude_px) || !std::isfinite(period_px) || !center_px.allFinite()) {
    return fail("lens residual values must be finite");
  }
  if (!(period_px > 0.0)) return fail(fmt::format("period_px must be > 0, got {}", period_px));
  const double slope = 2.0 * std::numbers::pi * std::abs(amplitude_px) / period_px;
  if (slope >= 1.0) {
    return fail(fmt::format(
        "2 pi amplitude_px / period_px = {:.3f} must be < 1 so the displacement is invertible",
        slope));
  }
  return true;
}

LensResidual LensResidual::Centered(int width_px, int height_px, double amplitude_px,
                                    double period_px) {
  LensResidual r;
  r.amplitude_px = amplitude_px;
  r.period_px = period_px;
  r.center_px = {0.5 * (width_px - 1), 0.5 * (height_px - 1)};
  return r;
}

TrueLens::TrueLens(camera::Camera camera, LensResidual residual)
    : camera_(std::move(camera)), residual_(residual) {
  std::string why;
  if (!residual_.IsValid(&why)) throw Error("lens_residual: " + why);
}

bool TrueLens::Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const {
  Eigen::Vector2d model_px;
  if (!camera_.Project(p_camera, &model_px)) return false;
  if (residual_.IsZero()) {
    *pixel = model_px;
    return true;
  }
  const Eigen::Vector2d offset = model_px - residual_.center_px;
  const double r = offset.norm();
  if (r < kMinRadiusPx) {
    *pixel = model_px;
    return true;
  }
  const double k = 2.0 * std::numbers::pi / residual_.period_px;
  const double r_out = r + residual_.amplitude_px * std::sin(k * r);
  *pixel = residual_.center_px + offset * (r_out / r);
  return true;
}

bool TrueLens::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  if (residual_.IsZero()) return camera_.Unproject(pixel, ray);
  const Eigen::Vector2d offset = pixel - residual_.center_px;
  const double r_out = offset.norm();
  if (r_out < kMinRadiusPx) return camera_.Unproject(pixel, ray);
  const double k = 2.0 * std::numbers::pi / residual_.period_px;
  const double a = residual_.amplitude_px;
  double r = r_out;
  for (int i = 0; i < kMaxNewtonIterations; ++i) {
    const double f = r + a * std::sin(k * r) - r_out;
    const double step = f / (1.0 + a * k * std::cos(k * r));
    r -= step;
    if (std::abs(step) < kNewtonTolerancePx) break;
  }
  return camera_.Unproject(residual_.center_px + offset * (r / r_out), ray);
}

}  // namespace pickplace::datasets
