#include "pickplace/motion/trajectory.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/polynomial.h"
#include "pickplace/core/error.h"

namespace pickplace::motion {
namespace {

using internal::Poly;

// Segment start times may differ from the previous end by this much [s] (rounding of sums).
constexpr double kTimeTolerance = 1e-9;

Poly JointPoly(const TrajectorySegment& s, int j) {
  Poly p{};
  std::copy(s.c[j].begin(), s.c[j].end(), p.begin());
  return p;
}

}  // namespace

void TrajectorySegment::Evaluate(double tau, TrajectorySample* out) const {
  // Powers of tau shared by the joints; the sums are then independent multiply-adds rather than
  // Horner's serial chain.
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& k = c[j];
    out->q[j] = k[0] + k[1] * tau + k[2] * t2 + k[3] * t3 + k[4] * t4 + k[5] * t5;
    out->qd[j] = k[1] + 2.0 * k[2] * tau + 3.0 * k[3] * t2 + 4.0 * k[4] * t3 + 5.0 * k[5] * t4;
    out->qdd[j] = 2.0 * k[2] + 6.0 * k[3] * tau + 12.0 * k[4] * t2 + 20.0 * k[5] * t3;
  }
}

JointVector TrajectorySegment::Position(double tau) const {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& k = c[j];
    double p = k[5];
    for (int i = 4; i >= 0; --i) p = p * tau + k[i];
    q[j] = p;
  }
  return q;
}

JointTrajectory::JointTrajectory(std::vector<TrajectorySegment> segments)
    : segments_(std::move(segments)) {
  double t = 0.0;
  for (size_t i = 0; i < segments_.size(); ++i) {
    const TrajectorySegment& s = segments_[i];
    if (!(s.duration > 0.0) || !std::isfinite(s.duration)) {
      throw Error(
          fmt::format("trajectory: segment {} has duration {} s (must be > 0)", i, s.duration));
    }
    if (std::abs(s.t0 - t) > kTimeTolerance * std::max(1.0, t)) {
      throw Error(fmt::format("trajectory: segment {} starts at {} s, the previous ends at {} s", i,
                              s.t0, t));
    }
    segments_[i].t0 = t;  // exactly contiguous
    t += s.duration;
  }
}

double JointTrajectory::duration() const {
  return segments_.empty() ? 0.0 : segments_.back().t0 + segments_.back().duration;
}

int JointTrajectory::SegmentAt(double t) const {
  if (segments_.empty()) return -1;
  // The last segment whose start is <= t.
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                                   [](double x, const TrajectorySegment& s) { return x < s.t0; });
  return std::max(0, static_cast<int>(it - segments_.begin()) - 1);
}

TrajectorySample JointTrajectory::Sample(double t) const {
  TrajectorySample out;
  if (segments_.empty()) return out;
  t = std::clamp(t, 0.0, duration());
  const TrajectorySegment& s = segments_[SegmentAt(t)];
  s.Evaluate(std::min(t - s.t0, s.duration), &out);
  out.t = t;
  return out;
}

JointVector JointTrajectory::Position(double t) const {
  if (segments_.empty()) return JointVector::Zero();
  t = std::clamp(t, 0.0, duration());
  const TrajectorySegment& s = segments_[SegmentAt(t)];
  return s.Position(std::min(t - s.t0, s.duration));
}

JointVector JointTrajectory::Start() const {
  return segments_.empty() ? JointVector::Zero() : segments_.front().Position(0.0);
}

JointVector JointTrajectory::End() const {
  return segments_.empty() ? JointVector::Zero()
                           : segments_.back().Position(segments_.back().duration);
}

void JointTrajectory::Append(const JointTrajectory& next) {
  const double offset = duration();
  for (TrajectorySegment s : next.segments_) {
    s.t0 += offset;
    segments_.push_back(s);
  }
}

void JointTrajectory::AppendHold(double duration_s) {
  if (!(duration_s > 0.0)) throw Error(fmt::format("trajectory: hold of {} s", duration_s));
  TrajectorySegment hold;
  hold.t0 = duration();
  hold.duration = duration_s;
  const JointVector q = End();
  for (int j = 0; j < kNumJoints; ++j) hold.c[j][0] = q[j];
  segments_.push_back(hold);
}

JointTrajectory JointTrajectory::Reversed() const {
  std::vector<TrajectorySegment> reversed;
  double t = 0.0;
  for (auto it = segments_.rbegin(); it != segments_.rend(); ++it) {
    // q'(tau) = q(T - tau): expand sum_k c_k (T - tau)^k in powers of tau.
    TrajectorySegment s;
    s.t0 = t;
    s.duration = it->duration;
    const double T = it->duration;
    for (int j = 0; j < kNumJoints; ++j) {
      for (int k = 0; k <= kMaxPolynomialDegree; ++k) {
        // (T - tau)^k = sum_i binom(k, i) T^(k-i) (-tau)^i
        double binom = 1.0;
        for (int i = 0; i <= k; ++i) {
          s.c[j][i] += it->c[j][k] * binom * std::pow(T, k - i) * ((i % 2) ? -1.0 : 1.0);
          binom = binom * (k - i) / (i + 1);
        }
      }
    }
    reversed.push_back(s);
    t += T;
  }
  return JointTrajectory(std::move(reversed));
}

JointVector JointTrajectory::MaxSpeed(double t0, double t1) const {
  JointVector best = JointVector::Zero();
  if (segments_.empty()) return best;
  const int first = SegmentAt(t0);
  const int last = SegmentAt(t1);
  for (int i = first; i <= last; ++i) {
    const TrajectorySegment& s = segments_[i];
    const double a = std::clamp(t0 - s.t0, 0.0, s.duration);
    const double b = std::clamp(t1 - s.t0, 0.0, s.duration);
    for (int j = 0; j < kNumJoints; ++j) {
      const Poly v = internal::Derivative(JointPoly(s, j), kMaxPolynomialDegree);
      best[j] = std::max(best[j], internal::MaxAbsOn(v, kMaxPolynomialDegree - 1, a, b));
    }
  }
  return best;
}

TrajectoryPeaks JointTrajectory::Peaks() const {
  TrajectoryPeaks peaks;
  for (const TrajectorySegment& s : segments_) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Poly v = internal::Derivative(JointPoly(s, j), kMaxPolynomialDegree);
      const Poly a = internal::Derivative(v, kMaxPolynomialDegree - 1);
      const Poly jerk = internal::Derivative(a, kMaxPolynomialDegree - 2);
      peaks.velocity[j] = std::max(
          peaks.velocity[j], internal::MaxAbsOn(v, kMaxPolynomialDegree - 1, 0.0, s.duration));
      peaks.acceleration[j] = std::max(
          peaks.acceleration[j], internal::MaxAbsOn(a, kMaxPolynomialDegree - 2, 0.0, s.duration));
      peaks.jerk[j] = std::max(peaks.jerk[j],
                               internal::MaxAbsOn(jerk, kMaxPolynomialDegree - 3, 0.0, s.duration));
    }
  }
  return peaks;
}

void JointTrajectory::PositionRange(JointVector* lo, JointVector* hi) const {
  lo->setConstant(INFINITY);
  hi->setConstant(-INFINITY);
  for (const TrajectorySegment& s : segments_) {
    for (int j = 0; j < kNumJoints; ++j) {
      double a = 0.0, b = 0.0;
      internal::RangeOn(JointPoly(s, j), kMaxPolynomialDegree, 0.0, s.duration, &a, &b);
      (*lo)[j] = std::min((*lo)[j], a);
      (*hi)[j] = std::max((*hi)[j], b);
    }
  }
}

TrajectorySampler::TrajectorySampler(const JointTrajectory& trajectory, double rate_hz)
    : trajectory_(&trajectory) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw Error(fmt::format("trajectory sampler: rate must be > 0 Hz, got {}", rate_hz));
  }
  period_s_ = 1.0 / rate_hz;
  if (trajectory.empty()) return;
  // Samples at k / rate while before the end, then one exactly at the end.
  end_s_ = trajectory.duration();
  num_samples_ = static_cast<int>(std::ceil(end_s_ * rate_hz - 1e-9)) + 1;
}

bool TrajectorySampler::Next(TrajectorySample* out) {
  if (next_ >= num_samples_) return false;
  const double t = next_ + 1 == num_samples_ ? end_s_ : std::min(next_ * period_s_, end_s_);
  const auto& segments = trajectory_->segments();
  while (segment_ + 1 < static_cast<int>(segments.size()) && t >= segments[segment_ + 1].t0) {
    ++segment_;
  }
  const TrajectorySegment& s = segments[segment_];
  s.Evaluate(std::min(t - s.t0, s.duration), out);
  out->t = t;
  ++next_;
  return true;
}

}  // namespace pickplace::motion
