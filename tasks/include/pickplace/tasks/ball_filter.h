// A constant-velocity Kalman filter for a ball rolling on the board, with gating: a detection far
// from where the ball should be (a false detection, another ball) is not let in, and a missed
// frame only predicts, so neither jerks the arm that follows the estimate.
//
//   BallFilter filter(BallFilterOptions{});
//   filter.Update(t_s, p_base_xy);                   // each detection, with its capture time
//   const Eigen::Vector2d ahead = filter.PredictPosition(t_s + 0.3);
//
// State: position and velocity in the base frame's x-y plane [mm, mm/s]; the process noise is a
// white acceleration (the nearly-constant-velocity model).
#pragma once

#include <Eigen/Core>
#include <string>

namespace pickplace::tasks {

struct BallFilterOptions {
  // Standard deviation of a detection's position [mm]: localisation noise on the board.
  double measurement_sigma_mm = 1.5;
  // Spectral density of the white acceleration: how hard the ball may change velocity
  // [mm^2/s^3]; a hand pushing the ball at 50-100 mm/s changes it within a fraction of a second.
  double acceleration_psd = 1000.0;
  // The first detection's velocity is unknown: its standard deviation [mm/s].
  double initial_velocity_sigma_mm_s = 150.0;
  // A detection whose squared Mahalanobis distance from the prediction exceeds this is an
  // outlier (chi-square with 2 degrees of freedom: 13.8 is 99.9 %).
  double gate_chi2 = 13.8;
  // After this many outliers in a row the ball has really jumped (picked up and put down): the
  // filter restarts from the next detection.
  int max_consecutive_outliers = 3;

  bool IsValid(std::string* why) const;
};

enum class FilterUpdate { kInitialised, kAccepted, kRejected, kRestarted };
const char* ToString(FilterUpdate update);

class BallFilter {
 public:
  explicit BallFilter(const BallFilterOptions& options = BallFilterOptions());

  // A detection of the ball at `p_xy` [mm] captured at `t_s` [s] (non-decreasing). Returns what
  // was done with it.
  FilterUpdate Update(double t_s, const Eigen::Vector2d& p_xy);
  // Advances the estimate to `t_s` without a detection (a missed frame).
  void Predict(double t_s);

  bool initialised() const { return initialised_; }
  double time_s() const { return t_s_; }
  Eigen::Vector2d position() const { return x_.head<2>(); }  // [mm]
  Eigen::Vector2d velocity() const { return x_.tail<2>(); }  // [mm/s]
  const Eigen::Matrix4d& covariance() const { return P_; }
  // Where the ball will be at `t_s` >= time_s() under the constant-velocity model [mm].
  Eigen::Vector2d PredictPosition(double t_s) const;
  int consecutive_outliers() const { return outliers_; }
  // Squared Mahalanobis distance of the last detection from its prediction.
  double last_innovation_chi2() const { return last_chi2_; }

 private:
  void Reset(double t_s, const Eigen::Vector2d& p_xy);

  BallFilterOptions options_;
  bool initialised_ = false;
  double t_s_ = 0.0;
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  Eigen::Matrix4d P_ = Eigen::Matrix4d::Identity();
  int outliers_ = 0;
  double last_chi2_ = 0.0;
};

}  // namespace pickplace::tasks
