#include "pickplace/camera/radial_correction.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "pickplace/core/error.h"

namespace pickplace::camera {
namespace {

// Newton iterations of Remove(); quadratic convergence from r_observed needs 3-4 for any
// invertible map of a few px, the rest is margin.
constexpr int kMaxInverseIterations = 20;
constexpr double kInverseTolerancePx = 1e-12;
// Radii sampled per spline segment when checking that the map does not fold over.
constexpr int kMonotonicitySamplesPerSegment = 32;

// Uniform cubic B-spline basis at fraction u of a segment, and its derivative d/du.
Eigen::Vector4d BasisAt(double u) {
  const double v = 1.0 - u;
  return Eigen::Vector4d(v * v * v, 3 * u * u * u - 6 * u * u + 4,
                         -3 * u * u * u + 3 * u * u + 3 * u + 1, u * u * u) /
         6.0;
}
Eigen::Vector4d BasisSlopeAt(double u) {
  const double v = 1.0 - u;
  return Eigen::Vector4d(-v * v, 3 * u * u - 4 * u, -3 * u * u + 2 * u + 1, u * u) / 2.0;
}

}  // namespace

RadialCorrection::RadialCorrection(const Eigen::Vector2d& centre_px, double max_radius_px,
                                   Eigen::VectorXd coefficients_px, std::string_view source)
    : centre_px_(centre_px),
      max_radius_px_(max_radius_px),
      coefficients_(std::move(coefficients_px)) {
  if (!centre_px_.allFinite())
    throw Error(fmt::format("{}: centre_px must be finite, got [{}, {}]", source, centre_px_.x(),
                            centre_px_.y()));
  if (!(max_radius_px_ > 0.0) || !std::isfinite(max_radius_px_))
    throw Error(fmt::format("{}: max_radius_px must be a finite number > 0, got {}", source,
                            max_radius_px_));
  if (coefficients_.size() != 0 && coefficients_.size() < kMinCoefficients)
    throw Error(fmt::format("{}: coefficients_px needs none or at least {} values, got {}", source,
                            kMinCoefficients, coefficients_.size()));
  for (int i = 0; i < coefficients_.size(); ++i) {
    if (!std::isfinite(coefficients_[i]))
      throw Error(fmt::format("{}: coefficients_px[{}] must be finite, got {}", source, i,
                              coefficients_[i]));
  }
  std::string why;
  if (!IsInvertible(&why)) throw Error(fmt::format("{}: {}", source, why));
}

RadialCorrection RadialCorrection::Zero(const Eigen::Vector2d& centre_px, double max_radius_px,
                                        int num_coefficients) {
  return RadialCorrection(centre_px, max_radius_px, Eigen::VectorXd::Zero(num_coefficients));
}

RadialCorrection RadialCorrection::Unchecked(const Eigen::Vector2d& centre_px, double max_radius_px,
                                             Eigen::VectorXd coefficients_px) {
  assert(max_radius_px > 0.0);
  assert(coefficients_px.size() == 0 || coefficients_px.size() >= kMinCoefficients);
  RadialCorrection c;
  c.centre_px_ = centre_px;
  c.max_radius_px_ = max_radius_px;
  c.coefficients_ = std::move(coefficients_px);
  return c;
}

void RadialCorrection::Basis(double r_px, int* first, Eigen::Vector4d* weights) const {
  if (empty() || !(r_px < max_radius_px_)) {
    *first = -1;
    weights->setZero();
    return;
  }
  const double h = KnotSpacing();
  const double rc = std::max(r_px, 0.0);
  const int i = std::min(static_cast<int>(rc / h), num_coefficients() - 1);
  *first = i;
  *weights = BasisAt(rc / h - i) * (r_px / max_radius_px_);
}

double RadialCorrection::Delta(double r_px, double* slope) const {
  // Beyond R the spline has reached its implicit zero coefficients: no displacement.
  if (empty() || !(r_px < max_radius_px_)) {
    if (slope != nullptr) *slope = 0.0;
    return 0.0;
  }
  const double h = KnotSpacing();
  const double rc = std::max(r_px, 0.0);
  const int i = std::min(static_cast<int>(rc / h), num_coefficients() - 1);
  const double u = rc / h - i;
  const Eigen::Vector4d c(Coefficient(i), Coefficient(i + 1), Coefficient(i + 2),
                          Coefficient(i + 3));
  const double s = BasisAt(u).dot(c);
  // delta = r s(r) / R.
  if (slope != nullptr) *slope = (s + r_px * BasisSlopeAt(u).dot(c) / h) / max_radius_px_;
  return r_px * s / max_radius_px_;
}

Eigen::Vector2d RadialCorrection::Apply(const Eigen::Vector2d& model_px,
                                        Eigen::Matrix2d* J_pixel) const {
  if (empty()) {
    if (J_pixel != nullptr) J_pixel->setIdentity();
    return model_px;
  }
  // observed = p + g(r) d with g = delta / r = s / R: smooth through the centre.
  const Eigen::Vector2d d = model_px - centre_px_;
  const double r = d.norm();
  double slope = 0.0;
  const double delta = Delta(r, &slope);
  // At the centre g = s(0) / R, which is the slope there.
  const double g = r > 0.0 ? delta / r : slope;
  if (J_pixel != nullptr) {
    // dg/dr = (slope - g) / r.
    J_pixel->setIdentity();
    *J_pixel *= 1.0 + g;
    if (r > 0.0) *J_pixel += ((slope - g) / (r * r)) * d * d.transpose();
  }
  return model_px + g * d;
}

void RadialCorrection::CoefficientJacobian(const Eigen::Vector2d& model_px, int* first,
                                           Eigen::Matrix<double, 2, 4>* J) const {
  const Eigen::Vector2d d = model_px - centre_px_;
  const double r = d.norm();
  Eigen::Vector4d w;
  Basis(r, first, &w);
  if (*first < 0 || r == 0.0) {
    J->setZero();
    return;
  }
  // observed = p + (delta / r) d and delta = w . c; the implicit zeros are not parameters.
  for (int k = 0; k < 4; ++k)
    if (*first + k >= num_coefficients()) w[k] = 0.0;
  *J = d * (w.transpose() / r);
}

Eigen::Vector2d RadialCorrection::Remove(const Eigen::Vector2d& observed_px) const {
  if (empty()) return observed_px;
  const Eigen::Vector2d d = observed_px - centre_px_;
  const double r_obs = d.norm();
  if (r_obs == 0.0) return observed_px;
  // Solve r + delta(r) = r_obs; the direction is unchanged.
  double r = r_obs;
  for (int it = 0; it < kMaxInverseIterations; ++it) {
    double slope = 0.0;
    const double f = r + Delta(r, &slope) - r_obs;
    const double step = f / (1.0 + slope);
    r -= step;
    if (std::abs(step) < kInverseTolerancePx) break;
  }
  return centre_px_ + d * (r / r_obs);
}

bool RadialCorrection::IsInvertible(std::string* why) const {
  if (empty()) return true;
  // Beyond R the map is the identity; inside, it must not fold.
  const int samples = num_coefficients() * kMonotonicitySamplesPerSegment;
  for (int k = 0; k <= samples; ++k) {
    const double r = max_radius_px_ * k / samples;
    double slope = 0.0;
    Delta(r, &slope);
    if (!(1.0 + slope > 0.0)) {
      if (why != nullptr)
        *why =
            fmt::format("the correction folds over near radius {:.1f} px (1 + d delta/dr = {:.3g})",
                        r, 1.0 + slope);
      return false;
    }
  }
  return true;
}

std::string RadialCorrection::ToString() const {
  if (empty()) return "none";
  double max_abs = 0.0;
  constexpr int kSamples = 200;
  for (int k = 0; k <= kSamples; ++k)
    max_abs = std::max(max_abs, std::abs(Delta(max_radius_px_ * k / kSamples)));
  return fmt::format("{} coefficients to {:.0f} px about ({:.1f}, {:.1f}), max |delta| {:.3f} px",
                     num_coefficients(), max_radius_px_, centre_px_.x(), centre_px_.y(), max_abs);
}

}  // namespace pickplace::camera
