#include "pickplace/sim/moving_ball.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/inverse_kinematics.h"

namespace pickplace::sim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Steps along a chord when measuring it, and the safety left at its ends [mm].
constexpr double kChordStepMm = 1.0;
constexpr double kChordEndMarginMm = 1.0;
// At rest this close to a chord's end, the ball turns back [mm].
constexpr double kTurnDistanceMm = 1e-6;
// Longest chord looked for [mm] (more than the board's diagonal).
constexpr double kMaxChordMm = 500.0;
// A path is checked against the area at points at most this far apart [mm].
constexpr double kCheckSpacingMm = 2.0;
// Circles are checked at this many points before their path is made.
constexpr int kCircleCheckPoints = 72;
// Walk: the heading is turned back inwards when the point this many turning radii ahead (plus
// the margin) leaves the area.
constexpr double kWalkLookAheadRadii = 2.0;
constexpr double kWalkLookAheadMarginMm = 10.0;
// The walk slows down for tight turns, to no less than this [mm/s].
constexpr double kWalkMinSpeedMmS = 10.0;
// Grid spacing of the area's centroid estimate [mm].
constexpr double kCentroidGridMm = 10.0;

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Vector2d Heading(double theta) { return {std::cos(theta), std::sin(theta)}; }

// To and fro along a chord [lo, hi] through 0 (position s along `dir`), starting at full speed;
// with go/stop times drawn from the ranges when `stop_go`.
std::vector<Vector2d> Shuttle(const Vector2d& start, const Vector2d& dir, double lo, double hi,
                              const BallMotionOptions& o, bool stop_go, std::mt19937_64& rng) {
  const int n = static_cast<int>(std::ceil(o.duration_s / o.sample_period_s)) + 1;
  const double dt = o.sample_period_s;
  const double a = o.acceleration_mm_s2;
  std::vector<Vector2d> out;
  out.reserve(n);
  double s = 0.0;
  // Head for the longer side first.
  double sign = hi >= -lo ? 1.0 : -1.0;
  double speed = o.speed_mm_s;
  bool going = true;
  double phase_end = stop_go ? Uniform(rng, o.go_min_s, o.go_max_s) : o.duration_s + 1.0;
  for (int k = 0; k < n; ++k) {
    out.push_back(start + s * dir);
    const double t = k * dt;
    if (stop_go && t >= phase_end) {
      going = !going;
      phase_end = t + (going ? Uniform(rng, o.go_min_s, o.go_max_s)
                             : Uniform(rng, o.stop_min_s, o.stop_max_s));
    }
    // The step moves at the mean of this speed and the next, which is the one it wants, within
    // the acceleration and no more than it can stop from before the chord's end after the step:
    // next^2 <= 2 a (to_end - (speed + next) dt / 2).
    const double to_end = std::max(0.0, sign > 0 ? hi - s : s - lo);
    const double inner = 2.0 * a * to_end - a * dt * speed;
    const double stoppable =
        inner <= 0.0 ? 0.0 : 0.5 * (-a * dt + std::sqrt(a * a * dt * dt + 4.0 * inner));
    const double wanted = going ? o.speed_mm_s : 0.0;
    const double next =
        std::max(0.0, std::min({std::clamp(wanted, speed - a * dt, speed + a * dt), stoppable}));
    s = std::clamp(s + sign * 0.5 * (speed + next) * dt, lo, hi);
    speed = next;
    if (speed == 0.0 && to_end <= kTurnDistanceMm) sign = -sign;
  }
  return out;
}

}  // namespace

const char* ToString(BallMotionKind kind) {
  switch (kind) {
    case BallMotionKind::kLine:
      return "line";
    case BallMotionKind::kCircle:
      return "circle";
    case BallMotionKind::kWalk:
      return "walk";
    case BallMotionKind::kStopGo:
      return "stop-go";
  }
  return "?";
}

bool ParseBallMotionKind(std::string_view name, BallMotionKind* kind) {
  for (BallMotionKind k : {BallMotionKind::kLine, BallMotionKind::kCircle, BallMotionKind::kWalk,
                           BallMotionKind::kStopGo}) {
    if (name == ToString(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

bool BallMotionOptions::IsValid(std::string* why) const {
  const auto positive = [&](double v, const char* name) {
    if (v > 0.0 && std::isfinite(v)) return true;
    if (why) *why = fmt::format("BallMotionOptions::{} must be > 0, got {}", name, v);
    return false;
  };
  if (!positive(speed_mm_s, "speed_mm_s") || !positive(duration_s, "duration_s") ||
      !positive(radius_mm, "radius_mm") || !positive(acceleration_mm_s2, "acceleration_mm_s2") ||
      !positive(circle_min_radius_mm, "circle_min_radius_mm") ||
      !positive(min_chord_mm, "min_chord_mm") || !positive(walk_turn_time_s, "walk_turn_time_s") ||
      !positive(go_min_s, "go_min_s") || !positive(stop_min_s, "stop_min_s") ||
      !positive(sample_period_s, "sample_period_s") ||
      !positive(start_max_joint_travel_rad, "start_max_joint_travel_rad")) {
    return false;
  }
  const auto ordered = [&](double lo, double hi, const char* name) {
    if (hi >= lo && std::isfinite(hi)) return true;
    if (why) *why = fmt::format("BallMotionOptions::{}: max {} is below min {}", name, hi, lo);
    return false;
  };
  if (!ordered(circle_min_radius_mm, circle_max_radius_mm, "circle radius") ||
      !ordered(go_min_s, go_max_s, "go time") || !ordered(stop_min_s, stop_max_s, "stop time")) {
    return false;
  }
  if (!(hover_height_mm >= 0.0 && std::isfinite(hover_height_mm)) ||
      !(board_margin_mm >= 0.0 && std::isfinite(board_margin_mm)) ||
      !(area_clearance_mm >= 0.0 && std::isfinite(area_clearance_mm))) {
    if (why) {
      *why = fmt::format(
          "BallMotionOptions: hover_height_mm, board_margin_mm and area_clearance_mm must be "
          ">= 0, got {}, {} and {}",
          hover_height_mm, board_margin_mm, area_clearance_mm);
    }
    return false;
  }
  if (max_attempts < 1) {
    if (why)
      *why = fmt::format("BallMotionOptions::max_attempts must be >= 1, got {}", max_attempts);
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------

BallPath::BallPath(std::vector<Vector3d> samples_base, double sample_period_s,
                   BallMotionOptions options)
    : samples_(std::move(samples_base)), period_s_(sample_period_s), options_(std::move(options)) {
  if (samples_.empty()) throw Error("BallPath: no samples");
}

double BallPath::duration_s() const {
  return samples_.empty() ? 0.0 : (samples_.size() - 1) * period_s_;
}

Vector3d BallPath::Position(double t_s) const {
  if (samples_.empty()) return Vector3d::Zero();
  const double u = std::clamp(t_s / period_s_, 0.0, static_cast<double>(samples_.size() - 1));
  const size_t i = std::min(static_cast<size_t>(u), samples_.size() - 1);
  if (i + 1 >= samples_.size()) return samples_.back();
  const double f = u - static_cast<double>(i);
  return samples_[i] + f * (samples_[i + 1] - samples_[i]);
}

Vector3d BallPath::Velocity(double t_s) const {
  if (samples_.size() < 2 || t_s < 0.0 || t_s >= duration_s()) return Vector3d::Zero();
  const size_t i = std::min(static_cast<size_t>(t_s / period_s_), samples_.size() - 2);
  return (samples_[i + 1] - samples_[i]) / period_s_;
}

double BallPath::MaxSpeed() const {
  double v = 0.0;
  for (size_t i = 1; i < samples_.size(); ++i) {
    v = std::max(v, (samples_[i] - samples_[i - 1]).norm() / period_s_);
  }
  return v;
}

double BallPath::MaxAcceleration() const {
  double a = 0.0;
  for (size_t i = 2; i < samples_.size(); ++i) {
    const Vector3d dd = samples_[i] - 2.0 * samples_[i - 1] + samples_[i - 2];
    a = std::max(a, dd.norm() / (period_s_ * period_s_));
  }
  return a;
}

// ---------------------------------------------------------------------------------------------

TrackingArea::TrackingArea(const cell::WorkCell& cell, const motion::RobotModel& model,
                           const BallMotionOptions& options, const motion::JointVector& ready_q)
    : cell_(&cell),
      model_(&model),
      options_(options),
      ready_q_(ready_q),
      checker_(model, motion::MakeCollisionWorld(cell)) {
  const double square = cell.board.square_mm;
  min_ = Vector2d(-square, -square) + Vector2d::Constant(options.board_margin_mm);
  max_ = Vector2d((cell.board.squares_cols - 1) * square, (cell.board.squares_rows - 1) * square) -
         Vector2d::Constant(options.board_margin_mm);
}

Vector3d TrackingArea::BallCentre(const Vector2d& p_board) const {
  return cell_->BallOnBoard(p_board.x(), p_board.y(), options_.radius_mm);
}

bool TrackingArea::Hover(const Vector2d& p_board, motion::JointVector* q) const {
  if ((p_board.array() < min_.array()).any() || (p_board.array() > max_.array()).any()) {
    return false;
  }
  const Vector3d tool = BallCentre(p_board) + Vector3d(0.0, 0.0, options_.hover_height_mm);
  const motion::IkSummary ik = motion::SolveIk(*model_, tool, ready_q_);
  const motion::IkSolution* best = ik.Best();
  if (best == nullptr || checker_.Clearance(best->q).clearance < options_.area_clearance_mm) {
    return false;
  }
  *q = best->q;
  return true;
}

bool TrackingArea::Contains(const Vector2d& p_board) const {
  motion::JointVector q;
  return Hover(p_board, &q);
}

bool TrackingArea::CanStart(const Vector2d& p_board) const {
  motion::JointVector q;
  return Hover(p_board, &q) &&
         (q - ready_q_).cwiseAbs().maxCoeff() <= options_.start_max_joint_travel_rad;
}

// ---------------------------------------------------------------------------------------------

BallPath MakeBallPath(const cell::WorkCell& cell, const motion::RobotModel& model,
                      const BallMotionOptions& o, const motion::JointVector& ready_q) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  const TrackingArea area(cell, model, o, ready_q);
  std::mt19937_64 rng(o.seed);
  const Vector2d lo = area.min_board(), hi = area.max_board();

  // The area's centroid, for the walk's turns inwards.
  Vector2d centroid = Vector2d::Zero();
  int inside = 0;
  for (double x = lo.x(); x <= hi.x(); x += kCentroidGridMm) {
    for (double y = lo.y(); y <= hi.y(); y += kCentroidGridMm) {
      if (area.Contains({x, y})) {
        centroid += Vector2d(x, y);
        ++inside;
      }
    }
  }
  if (inside == 0) {
    throw Error("moving ball: no point of the board has the arm hovering above it within reach");
  }
  centroid /= inside;

  const auto draw_start = [&](Vector2d* p) {
    for (int i = 0; i < o.max_attempts; ++i) {
      *p = Vector2d(Uniform(rng, lo.x(), hi.x()), Uniform(rng, lo.y(), hi.y()));
      if (area.CanStart(*p)) return true;
    }
    return false;
  };
  // The interval of the chord through p along dir that stays in the area.
  const auto chord = [&](const Vector2d& p, const Vector2d& dir, double* c_lo, double* c_hi) {
    double s = 0.0;
    while (s < kMaxChordMm && area.Contains(p + (s + kChordStepMm) * dir)) s += kChordStepMm;
    *c_hi = std::max(0.0, s - kChordEndMarginMm);
    s = 0.0;
    while (s < kMaxChordMm && area.Contains(p - (s + kChordStepMm) * dir)) s += kChordStepMm;
    *c_lo = -std::max(0.0, s - kChordEndMarginMm);
  };
  const int n = static_cast<int>(std::ceil(o.duration_s / o.sample_period_s)) + 1;
  const double dt = o.sample_period_s;
  const double v = o.speed_mm_s;
  std::string last_reason = "no start within reach of the ready pose";
  for (int attempt = 0; attempt < o.max_attempts; ++attempt) {
    Vector2d start;
    if (!draw_start(&start)) break;
    std::vector<Vector2d> path;
    switch (o.kind) {
      case BallMotionKind::kLine:
      case BallMotionKind::kStopGo: {
        const Vector2d dir = Heading(Uniform(rng, -std::numbers::pi, std::numbers::pi));
        double c_lo = 0.0, c_hi = 0.0;
        chord(start, dir, &c_lo, &c_hi);
        if (c_hi - c_lo < o.min_chord_mm) {
          last_reason = fmt::format("chords through the starts drawn are shorter than {:.0f} mm",
                                    o.min_chord_mm);
          continue;
        }
        path = Shuttle(start, dir, c_lo, c_hi, o, o.kind == BallMotionKind::kStopGo, rng);
        break;
      }
      case BallMotionKind::kCircle: {
        const double r_min =
            std::max(o.circle_min_radius_mm, v * v / o.circle_max_acceleration_mm_s2);
        if (r_min > o.circle_max_radius_mm) {
          throw Error(fmt::format(
              "moving ball: a circle at {:.0f} mm/s needs a radius of at least {:.0f} mm (at "
              "{:.0f} mm/s^2), above the largest, {:.0f} mm",
              v, r_min, o.circle_max_acceleration_mm_s2, o.circle_max_radius_mm));
        }
        const double r = Uniform(rng, r_min, o.circle_max_radius_mm);
        const double phase = Uniform(rng, -std::numbers::pi, std::numbers::pi);
        const double turn = Uniform(rng, 0.0, 1.0) < 0.5 ? 1.0 : -1.0;
        const Vector2d centre = start - r * Heading(phase);
        bool fits = true;
        for (int k = 0; k < kCircleCheckPoints && fits; ++k) {
          fits =
              area.Contains(centre + r * Heading(2.0 * std::numbers::pi * k / kCircleCheckPoints));
        }
        if (!fits) {
          last_reason = fmt::format(
              "circles of {:.0f}-{:.0f} mm through the starts drawn leave "
              "the area",
              r_min, o.circle_max_radius_mm);
          continue;
        }
        path.reserve(n);
        for (int k = 0; k < n; ++k)
          path.push_back(centre + r * Heading(phase + turn * v * k * dt / r));
        break;
      }
      case BallMotionKind::kWalk: {
        // Ornstein-Uhlenbeck turn rate, stationary deviation half the largest at full speed.
        const double tau = o.walk_turn_time_s;
        const double a = o.acceleration_mm_s2;
        const double sigma = 0.5 * (a / v) * std::sqrt(2.0 / tau);
        std::normal_distribution<double> normal(0.0, 1.0);
        double theta = std::atan2(centroid.y() - start.y(), centroid.x() - start.x()) +
                       Uniform(rng, -0.5 * std::numbers::pi, 0.5 * std::numbers::pi);
        double omega = 0.0;
        double speed = v;
        Vector2d p = start;
        path.reserve(n);
        for (int k = 0; k < n; ++k) {
          path.push_back(p);
          omega += -omega / tau * dt + sigma * std::sqrt(dt) * normal(rng);
          // Near the edge: turn inwards as hard as the speed allows, and slow down (the two
          // share the acceleration) so the turn gets tighter.
          const double radius = speed * speed / a;
          const double look = kWalkLookAheadRadii * radius + kWalkLookAheadMarginMm;
          const bool edge = !area.Contains(p + look * Heading(theta));
          const bool shared = edge || speed < v;  // turning and changing speed
          const double lateral = shared ? a * std::numbers::sqrt2 / 2.0 : a;
          const double omega_max = lateral / std::max(speed, kWalkMinSpeedMmS);
          if (edge) {
            const Vector2d h = Heading(theta), c = centroid - p;
            omega = (h.x() * c.y() - h.y() * c.x()) >= 0.0 ? omega_max : -omega_max;
          }
          omega = std::clamp(omega, -omega_max, omega_max);
          const double next = edge ? std::max(kWalkMinSpeedMmS, speed - lateral * dt)
                                   : std::min(v, speed + lateral * dt);
          theta += omega * dt;
          p += 0.5 * (speed + next) * dt * Heading(theta);
          speed = next;
        }
        break;
      }
    }
    // The whole path in the area.
    bool fits = true;
    Vector2d checked = path.front();
    for (size_t k = 1; k < path.size() && fits; ++k) {
      if ((path[k] - checked).norm() >= kCheckSpacingMm || k + 1 == path.size()) {
        fits = area.Contains(path[k]);
        checked = path[k];
      }
    }
    if (!fits) {
      last_reason = "the paths drawn leave the area";
      continue;
    }
    std::vector<Vector3d> samples;
    samples.reserve(path.size());
    for (const Vector2d& p : path) samples.push_back(area.BallCentre(p));
    return BallPath(std::move(samples), dt, o);
  }
  throw Error(
      fmt::format("moving ball: no {} path at {:.0f} mm/s for seed {} fits the area in {} "
                  "draws: {}",
                  ToString(o.kind), v, o.seed, o.max_attempts, last_reason));
}

// ---------------------------------------------------------------------------------------------

MovingBall::MovingBall(BallPath path, std::string color, double radius_mm)
    : path_(std::move(path)), color_(std::move(color)), radius_mm_(radius_mm) {}

Ball MovingBall::BallAt(double clock_s) const {
  Ball b;
  b.color = color_;
  b.radius_mm = radius_mm_;
  b.p_base = PositionAt(clock_s);
  return b;
}

TwinCamera::Poser MovingBall::Poser(TwinCamera::Poser inner, std::function<double()> clock) const {
  return [this, inner = std::move(inner), clock = std::move(clock)](Scene* scene, double* time_s,
                                                                    std::string* why) {
    scene->balls.clear();
    double inner_time = 0.0;
    if (!inner(scene, &inner_time, why)) return false;
    const double t = clock();
    scene->balls.assign(1, BallAt(t));
    *time_s = t;
    return true;
  };
}

}  // namespace pickplace::sim
