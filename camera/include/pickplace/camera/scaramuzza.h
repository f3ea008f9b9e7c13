// Scaramuzza's omnidirectional camera model as MATLAB's fisheyeIntrinsics defines it, so that
// MATLAB calibrations load unchanged (distortion centre converted to 0-based pixels).
//
// A pixel (px, py) maps to sensor coordinates [u; v] = S^-1 [px - cx; py - cy] with the stretch
// matrix S = [[c, d], [e, 1]], and to the ray (u, v, f(rho)), rho = hypot(u, v),
//   f(rho) = a0 + a2 rho^2 + a3 rho^3 + a4 rho^4              (a1 = 0, as in MATLAB).
// Projection inverts this: for p = (x, y, z), r = hypot(x, y), find the smallest positive root rho
// of r f(rho) - z rho = 0 (MATLAB's choice), then [u; v] = (rho / r) [x; y].
//
// Parameters: a0 [px], a2 [1/px], a3 [1/px^2], a4 [1/px^3], cx, cy [px], c, d, e [1].
//
// Valid field of view: sensor radii rho < rho_max, the first radius at which the incidence angle
// atan2(rho, f(rho)) stops increasing (f(rho) - rho f'(rho) = 0), or every radius when it never
// stops; MaxIncidenceAngle() is the angle there. Inside it the smallest root is the only root on
// the monotone branch, projection is smooth, and Project and Unproject are exact inverses. Beyond
// it MATLAB's smallest root jumps to another branch; Project returns false there.
//
// Projection is a bracketed Newton solve in double on [0, rho_max] (a few iterations from a
// stereographic first guess); Jets get the exact derivatives by the implicit function theorem,
// which the analytic Jacobians use too.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>
#include <type_traits>

#include "pickplace/camera/camera_model_type.h"
#include "pickplace/camera/internal/camera_math.h"

namespace pickplace::camera {

template <typename T>
class Scaramuzza {
 public:
  static constexpr int kNumParams = 9;
  static constexpr CameraModelType kType = CameraModelType::kScaramuzza;
  static constexpr std::string_view kName = "scaramuzza";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"a0", "a2", "a3", "a4", "cx",
                                                                      "cy", "c",  "d",  "e"};
  using Scalar = T;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  using Vec2 = Eigen::Matrix<T, 2, 1>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  explicit Scaramuzza(const Params& params) : params_(params) {
    for (int i = 0; i < 4; ++i) a_[i] = internal::ScalarPart(params[i]);
    if (!(a_[0] > 0.0)) {
      rho_max_ = 0.0;  // f(0) must be positive for the optical axis to look forward
      max_theta_ = 0.0;
      return;
    }
    // f(rho) - rho f'(rho) = a0 - a2 rho^2 - 2 a3 rho^3 - 3 a4 rho^4.
    const std::array<double, 5> h = {a_[0], 0.0, -a_[1], -2.0 * a_[2], -3.0 * a_[3]};
    rho_max_ = internal::SmallestPositiveRoot(h);
    if (rho_max_ < internal::kInfinity) {
      max_theta_ = std::atan2(rho_max_, F(rho_max_));
    } else {
      // The angle increases forever: its limit is set by the sign of the leading term of f.
      const double leading = a_[3] != 0.0 ? a_[3] : (a_[2] != 0.0 ? a_[2] : a_[1]);
      max_theta_ = leading < 0.0 ? std::numbers::pi : std::numbers::pi / 2.0;
    }
  }

  const Params& params() const { return params_; }
  static const char* ParamName(int i) {
    assert(i >= 0 && i < kNumParams);
    return kParamNames[i];
  }
  // Largest valid angle between a ray and the optical axis [rad].
  double MaxIncidenceAngle() const { return max_theta_; }
  // Largest valid sensor radius rho [px]; +infinity when unbounded.
  double MaxSensorRadius() const { return rho_max_; }

  bool Project(const Vec3& p_camera, Vec2* uv, Eigen::Matrix<T, 2, 3>* J_p = nullptr,
               Eigen::Matrix<T, 2, kNumParams>* J_params = nullptr) const {
    using std::sqrt;
    const T& x = p_camera[0];
    const T& y = p_camera[1];
    const T& z = p_camera[2];
    const T r2 = x * x + y * y;
    const double z_value = internal::ScalarPart(z);

    // s = rho / r solves K(s) = a0 - z s + a2 (r s)^2 + a3 (r s)^3 + a4 (r s)^4 = 0.
    T r = T(0);
    T s;
    if (internal::ScalarPart(r2) == 0.0) {
      // On the axis rho / r -> a0 / z; forward only.
      if (!(z_value > 0.0) || !(a_[0] > 0.0)) return false;
      s = params_[0] / z;
    } else {
      r = sqrt(r2);
      const double r_value = internal::ScalarPart(r);
      double rho = 0.0;
      if (!SolveSensorRadius(r_value, z_value, &rho)) return false;
      const double s0 = rho / r_value;
      if constexpr (std::is_arithmetic_v<T>) {
        s = T(s0);
      } else {
        // Derivatives by the implicit function theorem on K(s) = 0.
        const T q = r * s0;
        const T k = params_[0] - z * s0 + q * q * (params_[1] + q * (params_[2] + q * params_[3]));
        const T k_s =
            -z + r * q * (T(2) * params_[1] + q * (T(3) * params_[2] + T(4) * params_[3] * q));
        s = internal::ImplicitRoot(s0, k, k_s);
      }
    }
    const T u = x * s;
    const T v = y * s;
    const T& c = params_[6];
    const T& d = params_[7];
    const T& e = params_[8];
    (*uv) << c * u + d * v + params_[4], e * u + v + params_[5];

    if (J_p != nullptr || J_params != nullptr) {
      // Implicit function theorem on K(s; x, y, z, a) = 0: ds = -(dK/dq) dq / (dK/ds).
      const T q = r * s;
      const T k_s =
          -z + r * q * (T(2) * params_[1] + q * (T(3) * params_[2] + T(4) * params_[3] * q));
      const T inv_k_s = T(1) / k_s;
      if (J_p != nullptr) {
        // dK/dx = x w, dK/dy = y w, dK/dz = -s.
        const T w = s * s * (T(2) * params_[1] + q * (T(3) * params_[2] + T(4) * params_[3] * q));
        const T ds_dx = -x * w * inv_k_s;
        const T ds_dy = -y * w * inv_k_s;
        const T ds_dz = s * inv_k_s;
        Eigen::Matrix<T, 2, 3> duv;
        duv << s + x * ds_dx, x * ds_dy, x * ds_dz, y * ds_dx, s + y * ds_dy, y * ds_dz;
        J_p->row(0) = c * duv.row(0) + d * duv.row(1);
        J_p->row(1) = e * duv.row(0) + duv.row(1);
      }
      if (J_params != nullptr) {
        // dK/da0 = 1, dK/da2 = q^2, dK/da3 = q^3, dK/da4 = q^4.
        const T sx = c * x + d * y;  // S [x; y]
        const T sy = e * x + y;
        T power = T(1);
        for (int i = 0; i < 4; ++i) {
          const T ds = -power * inv_k_s;
          (*J_params)(0, i) = sx * ds;
          (*J_params)(1, i) = sy * ds;
          power *= (i == 0 ? q * q : q);
        }
        (*J_params)(0, 4) = T(1);
        (*J_params)(1, 4) = T(0);
        (*J_params)(0, 5) = T(0);
        (*J_params)(1, 5) = T(1);
        (*J_params)(0, 6) = u;
        (*J_params)(1, 6) = T(0);
        (*J_params)(0, 7) = v;
        (*J_params)(1, 7) = T(0);
        (*J_params)(0, 8) = T(0);
        (*J_params)(1, 8) = u;
      }
    }
    return true;
  }

  bool Unproject(const Vec2& uv, Vec3* ray) const {
    using std::sqrt;
    const T& c = params_[6];
    const T& d = params_[7];
    const T& e = params_[8];
    const T px = uv[0] - params_[4];
    const T py = uv[1] - params_[5];
    const T det = c - d * e;
    const T u = (px - d * py) / det;
    const T v = (c * py - e * px) / det;
    const T rho2 = u * u + v * v;
    T f = params_[0] + params_[1] * rho2;
    if (internal::ScalarPart(rho2) != 0.0) {
      // sqrt has no derivative at 0, and the rho^3 and rho^4 terms vanish to first order there.
      const T rho = sqrt(rho2);
      if (!(internal::ScalarPart(rho) < rho_max_)) return false;
      f += rho2 * rho * (params_[2] + params_[3] * rho);
    } else if (!(rho_max_ > 0.0)) {
      return false;
    }
    *ray = Vec3(u, v, f).normalized();
    return true;
  }

  // False, with a reason, when the parameters cannot describe a camera (a0 not positive, or a
  // stretch matrix that is singular or mirrors the image).
  static bool ParamsAreValid(const Eigen::Matrix<double, kNumParams, 1>& params, std::string* why) {
    if (!(params[0] > 0.0)) {
      if (why != nullptr) *why = internal::BadParamMessage("a0", "> 0", params[0]);
      return false;
    }
    const double det = params[6] - params[7] * params[8];
    if (!(det > 0.0)) {
      if (why != nullptr) {
        *why =
            internal::BadParamMessage("c - d e", "> 0 (the stretch matrix [[c, d], [e, 1]])", det);
      }
      return false;
    }
    return true;
  }

 private:
  // Upper end of the first bracket when rho_max is unbounded: doublings of the first guess.
  static constexpr int kMaxBracketDoublings = 64;

  double F(double rho) const { return a_[0] + rho * rho * (a_[1] + rho * (a_[2] + rho * a_[3])); }

  // The smallest positive root rho of P(rho) = r f(rho) - z rho (r > 0) on the valid branch.
  bool SolveSensorRadius(double r, double z, double* rho) const {
    const auto fn = [&](double x, double* p, double* dp) {
      *p = r * F(x) - z * x;
      *dp = r * (x * (2.0 * a_[1] + x * (3.0 * a_[2] + 4.0 * x * a_[3]))) - z;
    };
    // Stereographic guess rho = 2 a0 tan(theta / 2): finite for every direction but straight back.
    const double norm = std::sqrt(r * r + z * z);
    const double guess = 2.0 * a_[0] * r / (z + norm);
    double hi = rho_max_;
    double p_hi = 0.0;
    double dp = 0.0;
    if (hi < internal::kInfinity) {
      fn(hi, &p_hi, &dp);
      if (!(p_hi < 0.0)) return false;  // the ray is at or beyond the largest valid angle
    } else {
      hi = guess > 0.0 && guess < internal::kInfinity ? guess : a_[0];
      int doublings = 0;
      for (fn(hi, &p_hi, &dp); !(p_hi < 0.0); fn(hi, &p_hi, &dp)) {
        if (++doublings > kMaxBracketDoublings) return false;
        hi *= 2.0;
      }
    }
    // P(0) = r a0 > 0 and P < 0 at hi, with P / rho strictly decreasing in between.
    *rho = internal::SolveBracketed(fn, 0.0, hi, true, guess);
    return true;
  }

  Params params_;
  std::array<double, 4> a_{};  // a0, a2, a3, a4 as doubles, for the root solve
  double rho_max_ = 0.0;       // valid sensor radii are [0, rho_max_) [px]
  double max_theta_ = 0.0;     // incidence angle at rho_max_ [rad]
};

}  // namespace pickplace::camera
