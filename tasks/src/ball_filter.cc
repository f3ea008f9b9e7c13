#include "pickplace/tasks/ball_filter.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>

#include "pickplace/core/error.h"

namespace pickplace::tasks {

bool BallFilterOptions::IsValid(std::string* why) const {
  const auto fail = [&](const char* field, double value) {
    if (why)
      *why = fmt::format("BallFilterOptions::{} must be positive and finite, got {}", field, value);
    return false;
  };
  if (!(measurement_sigma_mm > 0 && std::isfinite(measurement_sigma_mm))) {
    return fail("measurement_sigma_mm", measurement_sigma_mm);
  }
  if (!(acceleration_psd > 0 && std::isfinite(acceleration_psd))) {
    return fail("acceleration_psd", acceleration_psd);
  }
  if (!(initial_velocity_sigma_mm_s > 0 && std::isfinite(initial_velocity_sigma_mm_s))) {
    return fail("initial_velocity_sigma_mm_s", initial_velocity_sigma_mm_s);
  }
  if (!(gate_chi2 > 0 && std::isfinite(gate_chi2))) return fail("gate_chi2", gate_chi2);
  if (max_consecutive_outliers < 1)
    return fail("max_consecutive_outliers", max_consecutive_outliers);
  return true;
}

const char* ToString(FilterUpdate update) {
  switch (update) {
    case FilterUpdate::kInitialised:
      return "initialised";
    case FilterUpdate::kAccepted:
      return "accepted";
    case FilterUpdate::kRejected:
      return "rejected";
    case FilterUpdate::kRestarted:
      return "restarted";
  }
  return "?";
}

BallFilter::BallFilter(const BallFilterOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
}

void BallFilter::Reset(double t_s, const Eigen::Vector2d& p_xy) {
  initialised_ = true;
  t_s_ = t_s;
  x_ << p_xy, 0.0, 0.0;
  const double r2 = options_.measurement_sigma_mm * options_.measurement_sigma_mm;
  const double v2 = options_.initial_velocity_sigma_mm_s * options_.initial_velocity_sigma_mm_s;
  P_ = Eigen::Vector4d(r2, r2, v2, v2).asDiagonal();
  outliers_ = 0;
  last_chi2_ = 0.0;
}

void BallFilter::Predict(double t_s) {
  if (!initialised_ || t_s <= t_s_) return;
  const double dt = t_s - t_s_;
  Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
  F(0, 2) = F(1, 3) = dt;
  // Discrete white-acceleration noise: q [dt^3/3, dt^2/2; dt^2/2, dt] per axis.
  const double q = options_.acceleration_psd;
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  for (int axis = 0; axis < 2; ++axis) {
    Q(axis, axis) = q * dt * dt * dt / 3.0;
    Q(axis, axis + 2) = Q(axis + 2, axis) = q * dt * dt / 2.0;
    Q(axis + 2, axis + 2) = q * dt;
  }
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
  t_s_ = t_s;
}

FilterUpdate BallFilter::Update(double t_s, const Eigen::Vector2d& p_xy) {
  if (!initialised_) {
    Reset(t_s, p_xy);
    return FilterUpdate::kInitialised;
  }
  Predict(t_s);
  const Eigen::Vector2d innovation = p_xy - x_.head<2>();
  const double r2 = options_.measurement_sigma_mm * options_.measurement_sigma_mm;
  const Eigen::Matrix2d S = P_.topLeftCorner<2, 2>() + r2 * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d S_inv = S.inverse();
  last_chi2_ = innovation.dot(S_inv * innovation);
  if (last_chi2_ > options_.gate_chi2) {
    if (++outliers_ >= options_.max_consecutive_outliers) {
      Reset(t_s, p_xy);
      return FilterUpdate::kRestarted;
    }
    return FilterUpdate::kRejected;
  }
  outliers_ = 0;
  const Eigen::Matrix<double, 4, 2> K = P_.leftCols<2>() * S_inv;
  x_ += K * innovation;
  // Joseph form: stays symmetric and positive definite.
  Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
  H(0, 0) = H(1, 1) = 1.0;
  const Eigen::Matrix4d I_KH = Eigen::Matrix4d::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + r2 * K * K.transpose();
  return FilterUpdate::kAccepted;
}

Eigen::Vector2d BallFilter::PredictPosition(double t_s) const {
  const double dt = std::max(0.0, t_s - t_s_);
  return x_.head<2>() + dt * x_.tail<2>();
}

}  // namespace pickplace::tasks
