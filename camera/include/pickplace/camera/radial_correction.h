// A smooth radial correction on top of a camera model: the part of the real lens that the fitted
// model cannot express, learned from balls at known positions (joint_refinement.h).
//
//   observed = model pixel + delta(r) * (model pixel - centre) / r,  r = |model pixel - centre|
//   delta(r) = (r / R) * s(r)
//
// s is a uniform cubic B-spline in r on [0, R] (R = max_radius_px) with n coefficients in px and
// three implicit zero coefficients after them, so s, its slope and its curvature reach zero at R
// and s is zero beyond: the correction only acts on the radii it was learned from (the joint
// refinement sets R just beyond its farthest observation) and falls back to the bare model
// elsewhere, whatever the coefficients. The r / R factor makes the displacement vanish at the
// centre, so the map is continuous there; all coefficients zero is the identity. The correction is
// invertible while 1 + d delta / dr > 0 at every radius (IsInvertible checks it).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

namespace pickplace::camera {

class RadialCorrection {
 public:
  static constexpr int kMinCoefficients = 4;  // one cubic segment

  // The identity: no coefficients.
  RadialCorrection() = default;
  // Throws pickplace::Error (prefixed by `source`) unless the values are finite, R > 0, there are
  // no coefficients or at least kMinCoefficients, and the map is invertible.
  RadialCorrection(const Eigen::Vector2d& centre_px, double max_radius_px,
                   Eigen::VectorXd coefficients_px, std::string_view source = "radial correction");
  // All-zero coefficients (the identity, but with a spline to be estimated).
  static RadialCorrection Zero(const Eigen::Vector2d& centre_px, double max_radius_px,
                               int num_coefficients);
  // No checks: for solvers that evaluate trial coefficients (and check IsInvertible after).
  // Needs max_radius_px > 0 and zero or >= kMinCoefficients coefficients (asserted).
  static RadialCorrection Unchecked(const Eigen::Vector2d& centre_px, double max_radius_px,
                                    Eigen::VectorXd coefficients_px);

  bool IsZero() const { return coefficients_.size() == 0 || coefficients_.isZero(0.0); }
  bool empty() const { return coefficients_.size() == 0; }
  const Eigen::Vector2d& centre_px() const { return centre_px_; }
  double max_radius_px() const { return max_radius_px_; }
  const Eigen::VectorXd& coefficients_px() const { return coefficients_; }
  int num_coefficients() const { return static_cast<int>(coefficients_.size()); }

  // The radial displacement delta(r) [px] and its slope d delta / dr.
  double Delta(double r_px, double* slope = nullptr) const;
  // The spline's basis at radius r: coefficients first..first+3 have weights w (the factor r / R
  // included), so delta(r) = sum w_i c_(first + i) over the indices below num_coefficients() (the
  // implicit zero coefficients have weights too). first is -1 without coefficients or beyond R.
  void Basis(double r_px, int* first, Eigen::Vector4d* weights) const;

  // Model pixel -> observed pixel, with d observed / d model (2x2) when asked.
  Eigen::Vector2d Apply(const Eigen::Vector2d& model_px, Eigen::Matrix2d* J_pixel = nullptr) const;
  // d observed / d coefficients at a model pixel: 2 x 4 for coefficients first..first+3; columns
  // of indices >= num_coefficients() (the implicit zeros) are zero.
  void CoefficientJacobian(const Eigen::Vector2d& model_px, int* first,
                           Eigen::Matrix<double, 2, 4>* J) const;
  // Observed pixel -> model pixel (Newton on the radius); exact to 1e-9 px inside the valid map.
  Eigen::Vector2d Remove(const Eigen::Vector2d& observed_px) const;

  // False with a reason when the map folds over (1 + d delta / dr <= 0 somewhere).
  bool IsInvertible(std::string* why) const;

  // "none" or "8 knots to 500 px, max |delta| 0.84 px".
  std::string ToString() const;

 private:
  // Knot spacing h = R / n (n segments: the last three reach into the implicit zeros); radius r
  // sits in segment floor(r / h) at fraction u.
  double KnotSpacing() const { return max_radius_px_ / num_coefficients(); }
  // Coefficient i, zero for the implicit ones (i >= n).
  double Coefficient(int i) const { return i < num_coefficients() ? coefficients_[i] : 0.0; }

  Eigen::Vector2d centre_px_ = Eigen::Vector2d::Zero();
  double max_radius_px_ = 1.0;
  Eigen::VectorXd coefficients_;
};

}  // namespace pickplace::camera
