// Pinhole camera with OpenCV's five radial-tangential distortion coefficients (cv::projectPoints
// with distCoeffs = [k1, k2, p1, p2, k3]).
//
//   mx = x / z, my = y / z, r2 = mx^2 + my^2, radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   dx = mx radial + 2 p1 mx my + p2 (r2 + 2 mx^2)
//   dy = my radial + p1 (r2 + 2 my^2) + 2 p2 mx my
//   u = fx dx + cx, v = fy dy + cy
//
// Parameters: fx, fy, cx, cy [px], k1, k2, p1, p2, k3 [1] (OpenCV's order after the intrinsics).
//
// Valid field of view: z > 0 and normalised radius r < r_max, the radius of the largest disc on
// which the distortion map does not fold (its Jacobian determinant stays positive; computed
// exactly per circle, see MinDeterminantOnCircle). Without tangential terms that is where the
// radial map r radial(r^2) stops increasing (1 + 3 k1 r2 + 5 k2 r2^2 + 7 k3 r2^3 = 0); the
// tangential terms fold it a little earlier. r_max is capped at 10 (84 degrees);
// MaxIncidenceAngle() = atan(r_max). The fold radius is found on a 64-step scan; each point is
// also checked for a positive determinant. Unproject inverts the radial map by a bracketed 1-D
// Newton solve, then the full map by 2-D Newton from there, which converges wherever the model is
// valid, not only near the centre as OpenCV's fixed-point undistortPoints does.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <string>
#include <string_view>
#include <type_traits>

#include "pickplace/camera/camera_model_type.h"
#include "pickplace/camera/internal/camera_math.h"

namespace pickplace::camera {

template <typename T>
class PinholeRadtan {
 public:
  static constexpr int kNumParams = 9;
  static constexpr CameraModelType kType = CameraModelType::kPinholeRadtan;
  static constexpr std::string_view kName = "pinhole";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"fx", "fy", "cx", "cy", "k1",
                                                                      "k2", "p1", "p2", "k3"};
  using Scalar = T;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  using Vec2 = Eigen::Matrix<T, 2, 1>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  explicit PinholeRadtan(const Params& params) : params_(params) {
    for (int i = 0; i < 5; ++i) dist_[i] = internal::ScalarPart(params[4 + i]);
    // d (r radial(r^2)) / dr as a polynomial in r2.
    const std::array<double, 4> slope = {1.0, 3.0 * dist_[0], 5.0 * dist_[1], 7.0 * dist_[4]};
    constexpr double kCap2 = kMaxNormalizedRadius * kMaxNormalizedRadius;
    const double r_radial =
        std::sqrt(std::min(internal::SmallestPositiveRoot(slope, kCap2), kCap2));
    const double r_max = FoldFreeRadius(r_radial);
    r2_max_ = r_max * r_max;
    max_theta_ = std::atan(r_max);
    rd_max_ = RadialMap(r_max);
  }

  const Params& params() const { return params_; }
  static const char* ParamName(int i) {
    assert(i >= 0 && i < kNumParams);
    return kParamNames[i];
  }
  // Largest valid angle between a ray and the optical axis [rad].
  double MaxIncidenceAngle() const { return max_theta_; }

  bool Project(const Vec3& p_camera, Vec2* uv, Eigen::Matrix<T, 2, 3>* J_p = nullptr,
               Eigen::Matrix<T, 2, kNumParams>* J_params = nullptr) const {
    const T& z = p_camera[2];
    if (!(internal::ScalarPart(z) > 0.0)) return false;
    const T& fx = params_[0];
    const T& fy = params_[1];
    const T inv_z = T(1) / z;
    const T mx = p_camera[0] * inv_z;
    const T my = p_camera[1] * inv_z;
    T dx;
    T dy;
    Eigen::Matrix<T, 2, 2> J_m;
    Distort(params_.data() + 4, mx, my, &dx, &dy, &J_m);
    (*uv) << fx * dx + params_[2], fy * dy + params_[3];

    if (J_p != nullptr) {
      Eigen::Matrix<T, 2, 3> dm_dp;
      dm_dp << inv_z, T(0), -mx * inv_z, T(0), inv_z, -my * inv_z;
      *J_p = J_m * dm_dp;
      J_p->row(0) *= fx;
      J_p->row(1) *= fy;
    }
    const T r2 = mx * mx + my * my;
    if (J_params != nullptr) {
      const T r4 = r2 * r2;
      const T mxy2 = T(2) * mx * my;
      *J_params << dx, T(0), T(1), T(0), fx * mx * r2, fx * mx * r4, fx * mxy2,
          fx * (r2 + T(2) * mx * mx), fx * mx * r4 * r2,  //
          T(0), dy, T(0), T(1), fy * my * r2, fy * my * r4, fy * (r2 + T(2) * my * my), fy * mxy2,
          fy * my * r4 * r2;
    }
    return internal::ScalarPart(r2) < r2_max_ &&
           internal::ScalarPart(internal::Determinant2x2(J_m)) > 0.0;
  }

  bool Unproject(const Vec2& uv, Vec3* ray) const {
    const T mdx = (uv[0] - params_[2]) / params_[0];
    const T mdy = (uv[1] - params_[3]) / params_[1];
    const Eigen::Vector2d md(internal::ScalarPart(mdx), internal::ScalarPart(mdy));
    Eigen::Vector2d m;
    if (!Undistort(md, &m)) return false;
    if constexpr (std::is_arithmetic_v<T>) {
      *ray = Vec3(m[0], m[1], 1.0).normalized();
    } else {
      // Derivatives by the implicit function theorem on Distort(m) - md = 0, per component.
      T dx;
      T dy;
      Eigen::Matrix<T, 2, 2> J_m;
      Distort(params_.data() + 4, T(m[0]), T(m[1]), &dx, &dy, &J_m);
      const Vec2 correction = internal::Solve2x2(J_m, Vec2(dx - mdx, dy - mdy));
      *ray = Vec3(internal::ImplicitRoot(m[0], correction[0], T(1)),
                  internal::ImplicitRoot(m[1], correction[1], T(1)), T(1))
                 .normalized();
    }
    return true;
  }

  // False, with a reason, when the parameters cannot describe a camera (fx or fy not positive).
  static bool ParamsAreValid(const Eigen::Matrix<double, kNumParams, 1>& params, std::string* why) {
    for (int i = 0; i < 2; ++i) {
      if (!(params[i] > 0.0)) {
        if (why != nullptr) *why = internal::BadParamMessage(kParamNames[i], "> 0", params[i]);
        return false;
      }
    }
    return true;
  }

 private:
  // Newton iterations of the 2-D undistortion after the radial start; it converges
  // quadratically, so a handful suffice and the rest only guard against pathological inputs.
  static constexpr int kMaxUndistortIterations = 20;
  // Accepted residual of the undistortion, in normalised image coordinates (about 1e-8 px).
  static constexpr double kUndistortTolerance = 1e-10;
  // Radii at which the fold determinant is sampled before refinement: its minimum over the
  // circle varies on the scale of the radial polynomial, coarser than 1/64 of the radius where
  // the radial map stops increasing. (32 steps missed the narrow dip of a test lens whose radial
  // slope nearly touches zero; the per-point determinant check still guards inside such dips.)
  static constexpr int kFoldScanSteps = 64;
  // Largest normalised radius ever valid, 84.3 degrees off axis: no pinhole calibration holds
  // out there, and the distortion polynomial grows (as r^7) past what doubles invert reliably.
  static constexpr double kMaxNormalizedRadius = 10.0;
  // Step halvings before the undistortion gives up (a step 2^-30 of Newton's makes no progress).
  static constexpr int kMaxStepHalvings = 30;

  // The distortion map (mx, my) -> (dx, dy) and its Jacobian; k = {k1, k2, p1, p2, k3}.
  template <typename S>
  static void Distort(const S* k, const S& mx, const S& my, S* dx, S* dy,
                      Eigen::Matrix<S, 2, 2>* J) {
    const S mx2 = mx * mx;
    const S my2 = my * my;
    const S mxy = mx * my;
    const S r2 = mx2 + my2;
    const S radial = S(1) + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    *dx = mx * radial + S(2) * k[2] * mxy + k[3] * (r2 + S(2) * mx2);
    *dy = my * radial + k[2] * (r2 + S(2) * my2) + S(2) * k[3] * mxy;
    if (J != nullptr) {
      const S d_radial = k[0] + r2 * (S(2) * k[1] + S(3) * k[4] * r2);  // d radial / d r2
      const S cross = S(2) * mxy * d_radial + S(2) * (k[2] * mx + k[3] * my);
      *J << radial + S(2) * mx2 * d_radial + S(2) * k[2] * my + S(6) * k[3] * mx, cross, cross,
          radial + S(2) * my2 * d_radial + S(6) * k[2] * my + S(2) * k[3] * mx;
    }
  }

  // The smallest determinant of the distortion Jacobian on the circle of radius r. In polar
  // coordinates (mx, my) = r (cos phi, sin phi), with A = radial, B = 2 r^2 radial' and
  // q = p1 sin phi + p2 cos phi in [-P, P], P = |(p1, p2)|, the determinant is exactly
  //   A (A + B) + r (8 A + 2 B) q + r^2 (16 q^2 - 4 P^2),
  // a convex quadratic in q: its minimum over the circle is at the clamped vertex.
  double MinDeterminantOnCircle(double r, double p) const {
    const double t = r * r;
    const double a = 1.0 + t * (dist_[0] + t * (dist_[1] + t * dist_[4]));
    const double b = 2.0 * t * (dist_[0] + t * (2.0 * dist_[1] + 3.0 * dist_[4] * t));
    const double linear = r * (8.0 * a + 2.0 * b);
    const double q = t > 0.0 ? std::clamp(-linear / (32.0 * t), -p, p) : 0.0;
    return a * (a + b) + linear * q + t * (16.0 * q * q - 4.0 * p * p);
  }

  // The radius of the largest disc, within r_limit (where the radial map stops increasing), on
  // which the distortion map does not fold: the first zero of MinDeterminantOnCircle, located on
  // a scan and refined by regula falsi (Illinois). Without tangential terms it is r_limit.
  double FoldFreeRadius(double r_limit) const {
    const double p = std::hypot(dist_[2], dist_[3]);
    if (p == 0.0) return r_limit;
    double lo = 0.0;
    double f_lo = 1.0;  // the determinant at the centre
    for (int i = 1; i <= kFoldScanSteps; ++i) {
      double hi = r_limit * i / kFoldScanSteps;
      double f_hi = MinDeterminantOnCircle(hi, p);
      if (f_hi > 0.0) {
        lo = hi;
        f_lo = f_hi;
        continue;
      }
      // Illinois: secant steps, halving the weight of an end that stays put.
      int side = 0;
      for (int k = 0; k < internal::kMaxRootIterations && hi - lo > kRootRelative * hi; ++k) {
        const double x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        const double f = MinDeterminantOnCircle(x, p);
        if (f > 0.0) {
          lo = x;
          f_lo = f;
          if (side == -1) f_hi *= 0.5;
          side = -1;
        } else {
          hi = x;
          f_hi = f;
          if (side == 1) f_lo *= 0.5;
          side = 1;
        }
      }
      return lo;
    }
    return r_limit;
  }

  // r radial(r^2), the radial part of the distortion.
  double RadialMap(double r) const {
    const double r2 = r * r;
    return r * (1.0 + r2 * (dist_[0] + r2 * (dist_[1] + r2 * dist_[4])));
  }

  // Normalised undistorted coordinates m with Distort(m) = md, inside the valid radius.
  bool Undistort(const Eigen::Vector2d& md, Eigen::Vector2d* m) const {
    const double rd = md.norm();
    // Start: invert the radial map alone, which has one root on [0, r_max].
    double r0 = 0.0;
    if (rd > 0.0) {
      const auto fn = [&](double r, double* f, double* df) {
        const double r2 = r * r;
        *f = RadialMap(r) - rd;
        *df = 1.0 + r2 * (3.0 * dist_[0] + r2 * (5.0 * dist_[1] + r2 * 7.0 * dist_[4]));
      };
      const double r_max = std::sqrt(r2_max_);
      // Tangential terms may push a valid point slightly past rd_max: start at the edge then.
      r0 = rd < rd_max_ ? internal::SolveBracketed(fn, 0.0, r_max, false, rd) : r_max;
    }
    *m = rd > 0.0 ? Eigen::Vector2d(md * (r0 / rd)) : Eigen::Vector2d::Zero();
    // Newton on Distort(m) = md, kept inside r_max and made to reduce the residual: near the
    // edge the tangential terms give the map a second preimage just outside r_max, which a plain
    // Newton step can jump to.
    Eigen::Vector2d residual;
    Eigen::Matrix2d J;
    Distort(dist_.data(), (*m)[0], (*m)[1], &residual[0], &residual[1], &J);
    residual -= md;
    // Residuals this small are rounding: stop, rather than demand that they still shrink.
    const double converged = kRootRelative * (1.0 + rd);
    for (int i = 0; i < kMaxUndistortIterations && residual.norm() > converged; ++i) {
      Eigen::Vector2d step = internal::Solve2x2(J, residual);
      Eigen::Vector2d candidate;
      Eigen::Vector2d candidate_residual;
      Eigen::Matrix2d candidate_J;
      bool improved = false;
      for (int halving = 0; halving <= kMaxStepHalvings && !improved; ++halving) {
        candidate = *m - step;
        if (candidate.squaredNorm() < r2_max_) {
          Distort(dist_.data(), candidate[0], candidate[1], &candidate_residual[0],
                  &candidate_residual[1], &candidate_J);
          candidate_residual -= md;
          improved = candidate_residual.norm() < std::max(residual.norm(), converged);
        }
        if (!improved) step *= 0.5;
      }
      if (!improved) break;  // stalled: rounding (accepted below) or no solution (rejected)
      *m = candidate;
      residual = candidate_residual;
      J = candidate_J;
      if (!(step.norm() > kRootRelative * (1.0 + m->norm()))) break;
    }
    return residual.norm() <= kUndistortTolerance * (1.0 + rd) && internal::Determinant2x2(J) > 0.0;
  }

  static constexpr double kRootRelative = internal::kRootRelativeTolerance;

  Params params_;
  std::array<double, 5> dist_{};  // k1, k2, p1, p2, k3 as doubles, for the undistortion
  double r2_max_ = 0.0;           // valid squared normalised radii are [0, r2_max_)
  double rd_max_ = 0.0;           // radial map at r_max
  double max_theta_ = 0.0;        // atan(r_max) [rad]
};

}  // namespace pickplace::camera
