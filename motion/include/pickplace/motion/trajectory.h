// A joint trajectory as polynomial segments (cubic or quintic per joint), and sampling it at the
// driver's rate into plain (t, q, qd, qdd) records without allocating.
//
//   const JointTrajectory& traj = result.trajectory;          // trajectory_generation.h
//   TrajectorySampler sampler(traj, 500.0);                   // 500 Hz
//   TrajectorySample s;
//   while (sampler.Next(&s)) SendSetpoint(s.t, s.q);          // no heap allocation per sample
//
// Segments are contiguous in time; position and velocity are continuous across them (the
// generators guarantee it; Append() expects it). Peaks() and MaxSpeed() are exact: extrema come
// from the roots of the derivative polynomials, not from samples.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "pickplace/motion/robot_model.h"

namespace pickplace::motion {

inline constexpr int kMaxPolynomialDegree = 5;

// One sample of a trajectory (Ruckig-style plain output).
struct TrajectorySample {
  double t = 0.0;                         // [s] from the trajectory's start
  JointVector q = JointVector::Zero();    // [rad]
  JointVector qd = JointVector::Zero();   // [rad/s]
  JointVector qdd = JointVector::Zero();  // [rad/s^2]
};

struct TrajectorySegment {
  double t0 = 0.0;        // [s] start time within the trajectory
  double duration = 0.0;  // [s], > 0
  // q_j(t0 + tau) = sum_k c[j][k] tau^k for tau in [0, duration] [rad; tau in s].
  std::array<std::array<double, kMaxPolynomialDegree + 1>, kNumJoints> c{};

  // Position, velocity and acceleration at local time tau [s].
  void Evaluate(double tau, TrajectorySample* out) const;
  JointVector Position(double tau) const;
};

// Largest |qd|, |qdd| and |qddd| each joint reaches.
struct TrajectoryPeaks {
  JointVector velocity = JointVector::Zero();      // [rad/s]
  JointVector acceleration = JointVector::Zero();  // [rad/s^2]
  JointVector jerk = JointVector::Zero();          // [rad/s^3]
};

class JointTrajectory {
 public:
  JointTrajectory() = default;
  // Throws pickplace::Error when a duration is not positive or the segments are not contiguous
  // in time (each t0 the previous end).
  explicit JointTrajectory(std::vector<TrajectorySegment> segments);

  bool empty() const { return segments_.empty(); }
  double duration() const;
  const std::vector<TrajectorySegment>& segments() const { return segments_; }
  int num_segments() const { return static_cast<int>(segments_.size()); }

  // At time t [s], clamped to [0, duration()].
  TrajectorySample Sample(double t) const;
  JointVector Position(double t) const;
  JointVector Start() const;
  JointVector End() const;
  // Index of the segment containing t (clamped).
  int SegmentAt(double t) const;

  // Appends `next` after this trajectory's end (its times shifted).
  void Append(const JointTrajectory& next);
  // Stays at End() for `duration_s` (> 0).
  void AppendHold(double duration_s);
  // The same motion backwards in time (end first).
  JointTrajectory Reversed() const;

  // Largest |qd_j| over [t0, t1] [rad/s]; exact.
  JointVector MaxSpeed(double t0, double t1) const;
  // Exact peaks over the whole trajectory.
  TrajectoryPeaks Peaks() const;
  // Lowest and highest position of each joint [rad]; exact.
  void PositionRange(JointVector* lo, JointVector* hi) const;

 private:
  std::vector<TrajectorySegment> segments_;
};

// Samples a trajectory at a fixed rate, t = 0, 1/rate, ..., and a last sample exactly at the
// end. Sequential: each Next() is O(1) (the segment is remembered and advanced only when the
// time passes its end; no search, no allocation).
class TrajectorySampler {
 public:
  TrajectorySampler(const JointTrajectory& trajectory, double rate_hz);
  // Writes the next sample; false (and nothing written) when all have been given.
  bool Next(TrajectorySample* out);
  int num_samples() const { return num_samples_; }

 private:
  const JointTrajectory* trajectory_;
  double period_s_;
  double end_s_ = 0.0;
  int num_samples_ = 0;
  int next_ = 0;
  int segment_ = 0;  // the current segment
};

}  // namespace pickplace::motion
