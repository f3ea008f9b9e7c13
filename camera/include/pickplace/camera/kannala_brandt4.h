// Kannala-Brandt camera model with four radial coefficients: OpenCV's cv::fisheye model.
//
//   theta = atan2(r, z), r = hypot(x, y)          (angle from the optical axis; atan2 so that rays
//                                                  beyond 90 degrees work, unlike cv::fisheye)
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d x / r + cx,  v = fy theta_d y / r + cy       (no skew: OpenCV's alpha = 0)
//
// Parameters: fx, fy, cx, cy [px], k1..k4 [1]. For z > 0 it equals cv::fisheye::projectPoints.
//
// Valid field of view: incidence angles theta < MaxIncidenceAngle(), the first angle at which
// theta_d stops increasing (d theta_d / d theta = 0), or pi when it increases all the way. Inside
// it Project and Unproject are exact inverses; outside Project returns false (uv is still written,
// so a solver sees where the point went).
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
class KannalaBrandt4 {
 public:
  static constexpr int kNumParams = 8;
  static constexpr CameraModelType kType = CameraModelType::kKannalaBrandt4;
  static constexpr std::string_view kName = "kb4";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"fx", "fy", "cx", "cy",
                                                                      "k1", "k2", "k3", "k4"};
  using Scalar = T;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  using Vec2 = Eigen::Matrix<T, 2, 1>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  explicit KannalaBrandt4(const Params& params) : params_(params) {
    const double k1 = internal::ScalarPart(params[4]);
    const double k2 = internal::ScalarPart(params[5]);
    const double k3 = internal::ScalarPart(params[6]);
    const double k4 = internal::ScalarPart(params[7]);
    // d theta_d / d theta as a polynomial in t = theta^2.
    const std::array<double, 5> slope = {1.0, 3.0 * k1, 5.0 * k2, 7.0 * k3, 9.0 * k4};
    constexpr double kPi = std::numbers::pi;
    const double t_max = internal::SmallestPositiveRoot(slope, kPi * kPi);
    max_theta_ = t_max < kPi * kPi ? std::sqrt(t_max) : kPi;
    max_theta_d_ = ThetaD(max_theta_);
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
    using std::atan2;
    using std::sqrt;
    const T& fx = params_[0];
    const T& fy = params_[1];
    const T& cx = params_[2];
    const T& cy = params_[3];
    const T& x = p_camera[0];
    const T& y = p_camera[1];
    const T& z = p_camera[2];
    const T r2 = x * x + y * y;

    if (internal::ScalarPart(r2) == 0.0) {
      // On the optical axis theta_d / r -> 1 / z: the pinhole limit, written so that Jets get
      // the right derivatives (sqrt has none at 0).
      if (!(internal::ScalarPart(z) > 0.0)) return false;
      const T inv_z = T(1) / z;
      const T mx = x * inv_z;
      const T my = y * inv_z;
      (*uv) << fx * mx + cx, fy * my + cy;
      if (J_p != nullptr) {
        *J_p << fx * inv_z, T(0), -fx * mx * inv_z, T(0), fy * inv_z, -fy * my * inv_z;
      }
      if (J_params != nullptr) {
        J_params->setZero();
        (*J_params)(0, 0) = mx;
        (*J_params)(1, 1) = my;
        (*J_params)(0, 2) = T(1);
        (*J_params)(1, 3) = T(1);
      }
      return true;
    }

    const T r = sqrt(r2);
    const T theta = atan2(r, z);
    const T t = theta * theta;
    const T poly = T(1) + t * (params_[4] + t * (params_[5] + t * (params_[6] + t * params_[7])));
    const T g = theta * poly / r;  // theta_d / r
    const T mx = g * x;
    const T my = g * y;
    (*uv) << fx * mx + cx, fy * my + cy;

    if (J_p != nullptr) {
      const T slope = ThetaDSlope(t);
      const T rho2 = r2 + z * z;
      // g(r, z): dg/dr = (slope * dtheta/dr - g) / r with dtheta/dr = z / rho2;
      // dg/dz = slope * dtheta/dz / r = -slope / rho2.
      const T dg_dr_over_r = (slope * z / rho2 - g) / r2;
      const T dg_dz = -slope / rho2;
      const T dmx_dx = g + dg_dr_over_r * x * x;
      const T dmxy = dg_dr_over_r * x * y;
      const T dmy_dy = g + dg_dr_over_r * y * y;
      *J_p << fx * dmx_dx, fx * dmxy, fx * x * dg_dz, fy * dmxy, fy * dmy_dy, fy * y * dg_dz;
    }
    if (J_params != nullptr) {
      const T base = theta / r;  // d mx / d k_i = x theta^(2i+1) / r
      J_params->setZero();
      (*J_params)(0, 0) = mx;
      (*J_params)(1, 1) = my;
      (*J_params)(0, 2) = T(1);
      (*J_params)(1, 3) = T(1);
      T power = t;
      for (int i = 0; i < 4; ++i) {
        (*J_params)(0, 4 + i) = fx * x * base * power;
        (*J_params)(1, 4 + i) = fy * y * base * power;
        power *= t;
      }
    }
    return internal::ScalarPart(theta) < max_theta_;
  }

  bool Unproject(const Vec2& uv, Vec3* ray) const {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T mx = (uv[0] - params_[2]) / params_[0];
    const T my = (uv[1] - params_[3]) / params_[1];
    const T rd2 = mx * mx + my * my;
    if (internal::ScalarPart(rd2) == 0.0) {
      // At the centre theta = theta_d to first order: the pinhole ray has the right derivatives.
      *ray = Vec3(mx, my, T(1)).normalized();
      return true;
    }
    const T rd = sqrt(rd2);
    const double rd_value = internal::ScalarPart(rd);
    if (!(rd_value < max_theta_d_)) return false;
    // theta_d(theta) = rd has one root in [0, max_theta_], where theta_d increases.
    const auto fn = [&](double theta, double* f, double* df) {
      *f = ThetaD(theta) - rd_value;
      *df = ThetaDSlopeValue(theta);
    };
    const double theta0 = internal::SolveBracketed(fn, 0.0, max_theta_, false, rd_value);
    T theta;
    // Derivatives by the implicit function theorem on theta_d(theta) - rd = 0.
    if constexpr (std::is_arithmetic_v<T>) {
      theta = T(theta0);
    } else {
      const T t0 = T(theta0 * theta0);
      const T g =
          T(theta0) *
              (T(1) + t0 * (params_[4] + t0 * (params_[5] + t0 * (params_[6] + t0 * params_[7])))) -
          rd;
      theta = internal::ImplicitRoot(theta0, g, ThetaDSlope(t0));
    }
    const T scale = sin(theta) / rd;
    *ray << scale * mx, scale * my, cos(theta);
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
  // theta_d(theta) in double, for the domain limit and the inverse.
  double ThetaD(double theta) const {
    const double t = theta * theta;
    const std::array<double, 5> c = {
        1.0, internal::ScalarPart(params_[4]), internal::ScalarPart(params_[5]),
        internal::ScalarPart(params_[6]), internal::ScalarPart(params_[7])};
    return theta * internal::EvalPolynomial(c, t);
  }
  double ThetaDSlopeValue(double theta) const {
    const double t = theta * theta;
    const std::array<double, 5> c = {
        1.0, 3.0 * internal::ScalarPart(params_[4]), 5.0 * internal::ScalarPart(params_[5]),
        7.0 * internal::ScalarPart(params_[6]), 9.0 * internal::ScalarPart(params_[7])};
    return internal::EvalPolynomial(c, t);
  }
  // d theta_d / d theta at t = theta^2.
  T ThetaDSlope(const T& t) const {
    return T(1) + t * (T(3) * params_[4] +
                       t * (T(5) * params_[5] + t * (T(7) * params_[6] + t * T(9) * params_[7])));
  }

  Params params_;
  double max_theta_ = 0.0;    // valid incidence angles are [0, max_theta_) [rad]
  double max_theta_d_ = 0.0;  // theta_d at max_theta_, the largest valid normalised radius
};

}  // namespace pickplace::camera
