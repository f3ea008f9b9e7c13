#include "pickplace/sim/simulated_arm.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"

namespace pickplace::sim {
namespace {

using driver::Packet;
using driver::SetpointMode;

// The moving bodies a ball on the board can touch (the column stands on the table; the held
// ball is not checked against the others).
constexpr motion::ArmBody kBallBodies[] = {motion::ArmBody::kUpperArm, motion::ArmBody::kForearm,
                                           motion::ArmBody::kGripper};
constexpr int kNumBallBodies = 3;
// Arm-arm pairs move both bodies: their distance changes at most twice as fast as one body moves.
constexpr double kSelfPairSweepFactor = 2.0;
// A stroke shorter than this counts as instantaneous [s].
constexpr double kMinStrokeS = 1e-9;
// Bodies closer than this count as touching only when they overlap by more [mm]: a ball resting on
// the board (distance 0 up to rounding) does not touch it.
constexpr double kTouchToleranceMm = 1e-3;
// A blocking contact that pauses for no longer than this is one contact [s].
constexpr double kContactPauseS = 0.02;
// Times this close count as reached [s] (sums of ticks round).
constexpr double kTimeEpsilonS = 1e-9;

driver::MotorFloats ToDeg(const JointVector& q) {
  driver::MotorFloats v{};
  for (int j = 0; j < motion::kNumJoints; ++j) v[j] = static_cast<float>(RadToDeg(q[j]));
  return v;
}

}  // namespace

const char* ToString(BallEventKind kind) {
  switch (kind) {
    case BallEventKind::kGrasped:
      return "grasped";
    case BallEventKind::kReleased:
      return "released";
    case BallEventKind::kMovedByHand:
      return "moved by hand";
  }
  return "?";
}

int ArmRecord::LimitViolations() const {
  return static_cast<int>(std::count_if(setpoints.begin(), setpoints.end(),
                                        [](const SetpointEvent& e) { return e.limit_violations; }));
}

int ArmRecord::Collisions() const {
  return static_cast<int>(std::count_if(contacts.begin(), contacts.end(),
                                        [](const ContactEvent& c) { return c.blocking; }));
}

bool SimulatedArmOptions::IsValid(std::string* why) const {
  const auto positive = [&](double v, const char* name) {
    if (v > 0.0 && std::isfinite(v)) return true;
    *why = fmt::format("simulated arm: {} must be > 0, got {}", name, v);
    return false;
  };
  const auto non_negative = [&](double v, const char* name) {
    if (v >= 0.0 && std::isfinite(v)) return true;
    *why = fmt::format("simulated arm: {} must be >= 0, got {}", name, v);
    return false;
  };
  if (!positive(tick_s, "tick_s") || !positive(natural_frequency_hz, "natural_frequency_hz") ||
      !positive(damping_ratio, "damping_ratio") ||
      !positive(velocity_limit_scale, "velocity_limit_scale") ||
      !positive(acceleration_limit_scale, "acceleration_limit_scale") ||
      !non_negative(encoder_noise_deg, "encoder_noise_deg") ||
      !non_negative(velocity_noise_deg_s, "velocity_noise_deg_s") ||
      !non_negative(gripper_stroke_s, "gripper_stroke_s") ||
      !positive(jaw_open_width_mm, "jaw_open_width_mm") ||
      !non_negative(grasp_capture_mm, "grasp_capture_mm") ||
      !non_negative(stall_after_s, "stall_after_s")) {
    return false;
  }
  // Semi-implicit Euler on the servo is stable for w dt < 2; keep well inside.
  if (2.0 * std::numbers::pi * natural_frequency_hz * tick_s > 0.5) {
    *why = fmt::format("simulated arm: natural_frequency_hz {} is too high for tick_s {}",
                       natural_frequency_hz, tick_s);
    return false;
  }
  if (!(velocity_feedforward >= 0.0 && velocity_feedforward <= 1.0)) {
    *why = fmt::format("simulated arm: velocity_feedforward must be in [0, 1], got {}",
                       velocity_feedforward);
    return false;
  }
  if (stall_joint < -1 || stall_joint >= motion::kNumJoints) {
    *why = fmt::format("simulated arm: stall_joint must be -1 or 0..{}, got {}",
                       motion::kNumJoints - 1, stall_joint);
    return false;
  }
  if (!initial_q.allFinite()) {
    *why = "simulated arm: initial_q must be finite";
    return false;
  }
  for (const motion::Sphere& s : obstacles) {
    if (!s.center.allFinite() || !(s.radius > 0.0 && std::isfinite(s.radius))) {
      *why = "simulated arm: an obstacle needs a finite centre and a radius > 0";
      return false;
    }
  }
  return true;
}

motion::RobotModel ContactModel(const motion::RobotModel& model) {
  motion::RobotDescription d = model.description();
  d.collision.clearance = 0.0;
  d.collision.self_clearance = 0.0;
  return motion::RobotModel(std::move(d));
}

namespace {

motion::CollisionWorld ContactWorld(const cell::WorkCell& cell,
                                    const std::vector<motion::Sphere>& obstacles) {
  motion::CollisionWorld world = motion::MakeCollisionWorld(cell);
  for (size_t i = 0; i < obstacles.size(); ++i) {
    world.Add(fmt::format("injected obstacle {}", i), motion::ObjectKind::kObstacle, obstacles[i]);
  }
  return world;
}

SimulatedArmOptions Checked(SimulatedArmOptions options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(why);
  return options;
}

}  // namespace

SimulatedArm::SimulatedArm(motion::RobotModel model, cell::WorkCell cell, std::vector<Ball> balls,
                           SimulatedArmOptions options)
    : model_(std::move(model)),
      cell_(std::move(cell)),
      balls_(std::move(balls)),
      options_(Checked(std::move(options))),
      arm_(ContactModel(model_)),
      contact_(ContactModel(model_), ContactWorld(cell_, options_.obstacles)),
      rng_(options_.seed) {
  q_ = options_.initial_q;
  interpolation_.from = interpolation_.to = q_;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    velocity_limit_[j] = model_.joint(j).max_velocity * options_.velocity_limit_scale;
    acceleration_limit_[j] = model_.joint(j).max_acceleration * options_.acceleration_limit_scale;
  }
  const motion::GripperSpec& g = model_.gripper();
  const auto opening = [&](int command) {
    const double span = g.open_command - g.closed_command;
    return span == 0.0 ? 1.0 : std::clamp((command - g.closed_command) / span, 0.0, 1.0);
  };
  opening_ = opening_target_ = opening(options_.initial_gripper_command);
  double max_radius = std::max(cell_.default_ball_radius_mm, kLargestBallRadiusMm);
  for (const Ball& b : balls_) max_radius = std::max(max_radius, b.radius_mm);
  for (motion::ArmBody body :
       {motion::ArmBody::kUpperArm, motion::ArmBody::kForearm, motion::ArmBody::kGripper}) {
    sweep_rate_ = sweep_rate_.cwiseMax(arm_.SweepRate(body));
  }
  // A held ball's centre may be off the tool point by up to the capture distance.
  sweep_rate_ = sweep_rate_.cwiseMax(
      arm_.SweepRate(motion::ArmBody::kHeld, max_radius + options_.grasp_capture_mm));
  sweep_rate_ *= kSelfPairSweepFactor;
  for (size_t b = 0; b < balls_.size(); ++b) {
    if (balls_[b].in_gripper && held_ < 0) {
      held_ = static_cast<int>(b);
      balls_[b].p_base = ToolPoint(q_);
    }
  }
  active_world_.assign(motion::kNumArmBodies, -1);
  active_ball_.assign(balls_.size() * kNumBallBodies, -1);
  record_.setpoints.reserve(4096);
  UpdateContacts(q_);
}

JointVector SimulatedArm::setpoint() const {
  JointVector r, rd;
  SetpointAt(time_s_, &r, &rd);
  return r;
}

void SimulatedArm::SetpointAt(double t, JointVector* r, JointVector* rd) const {
  const Interpolation& s = interpolation_;
  const JointVector delta = s.to - s.from;
  if (s.duration <= 0.0 || t >= s.t0 + s.duration - kTimeEpsilonS) {
    *r = s.to;
    rd->setZero();
    return;
  }
  const double u = std::max(0.0, (t - s.t0) / s.duration);
  if (s.mode == SetpointMode::kLinear) {
    *r = s.from + delta * u;
    *rd = delta / s.duration;
  } else {
    *r = s.from + delta * (0.5 * (1.0 - std::cos(std::numbers::pi * u)));
    *rd = delta * (0.5 * std::numbers::pi / s.duration * std::sin(std::numbers::pi * u));
  }
}

Eigen::Vector3d SimulatedArm::ToolPoint(const JointVector& q) const {
  return motion::ToolPosition(model_, q);
}

double SimulatedArm::ReportedNoise(double sigma) { return sigma * normal_(rng_); }

bool SimulatedArm::Handle(std::span<const uint8_t> request, Packet* reply) {
  if (request.size() != driver::kPacketSize) return false;
  ++record_.packets;
  driver::Request decoded;
  const driver::DecodeStatus status = driver::DecodeRequest(request, &decoded);
  if (status == driver::DecodeStatus::kUnknownId) {
    ++record_.unknown;
    *reply = driver::UnknownCommandReply(driver::PacketId(request));
    return true;
  }
  if (status != driver::DecodeStatus::kOk) {
    // Only a setpoint's payload can fail to decode; the firmware echoes it and does nothing.
    ++record_.malformed;
    *reply = driver::Encode(driver::Reply{driver::SetpointAck{}});
    return true;
  }
  JointVector r, rd;
  SetpointAt(time_s_, &r, &rd);
  if (const auto* s = std::get_if<driver::SetpointCommand>(&decoded)) {
    JointVector q;
    for (int j = 0; j < motion::kNumJoints; ++j) q[j] = DegToRad(static_cast<double>(s->q_deg[j]));
    const double duration = s->duration_ms * 1e-3;
    record_.setpoints.push_back({time_s_, q, duration, s->mode, model_.LimitViolations(q)});
    interpolation_ = {r, q, time_s_, duration, s->mode};
    if (first_setpoint_s_ < 0.0) first_setpoint_s_ = time_s_;
    *reply = driver::Encode(driver::Reply{driver::SetpointAck{}});
  } else if (std::holds_alternative<driver::PositionsQuery>(decoded)) {
    driver::PositionsReport p;
    p.setpoint_deg = ToDeg(r);
    const double sigma = DegToRad(options_.encoder_noise_deg);
    JointVector measured = q_;
    for (int j = 0; j < motion::kNumJoints; ++j) measured[j] += ReportedNoise(sigma);
    p.position_deg = ToDeg(measured);
    *reply = driver::Encode(driver::Reply{p});
  } else if (std::holds_alternative<driver::VelocitiesQuery>(decoded)) {
    driver::VelocitiesReport v;
    v.velocity_setpoint_deg_s = ToDeg(rd);
    const double sigma = DegToRad(options_.velocity_noise_deg_s);
    JointVector measured = qd_;
    for (int j = 0; j < motion::kNumJoints; ++j) measured[j] += ReportedNoise(sigma);
    v.velocity_deg_s = ToDeg(measured);
    v.effort = ToDeg(effort_);  // the servo's commanded acceleration [deg/s^2]
    *reply = driver::Encode(driver::Reply{v});
  } else if (const auto* g = std::get_if<driver::GripperCommand>(&decoded)) {
    record_.gripper.push_back({time_s_, g->command});
    const motion::GripperSpec& spec = model_.gripper();
    const double span = spec.open_command - spec.closed_command;
    opening_target_ =
        span == 0.0 ? 1.0 : std::clamp((g->command - spec.closed_command) / span, 0.0, 1.0);
    *reply = driver::Encode(driver::Reply{driver::GripperAck{}});
  }
  return true;
}

void SimulatedArm::AdvanceTo(double t_s) {
  // Whole ticks only: the state is always that of a tick, and a packet acts at the last one.
  // Rounding up keeps the promise of a sleep (the clock has reached t_s on return).
  while (time_s_ < t_s - kTimeEpsilonS) Tick();
}

Eigen::Vector3d SimulatedArm::HeldCenter(const JointVector& q) const {
  return motion::ForwardKinematics(model_, q)[motion::kToolFrame] * held_offset_;
}

motion::ClearanceReport SimulatedArm::WorldContact(const JointVector& q) const {
  motion::ClearanceReport report = contact_.Clearance(q);
  if (held_ < 0) return report;
  // The held ball where it sits in the jaws, against every object of the cell.
  const motion::Sphere ball{HeldCenter(q), balls_[held_].radius_mm};
  const motion::CollisionWorld& world = contact_.world();
  for (int o = 0; o < world.size(); ++o) {
    const double d = motion::ShapeGap(ball, world.objects[o].shape);
    if (d < report.distance) {
      report.distance = report.clearance = d;
      report.body = motion::ArmBody::kHeld;
      report.object = o;
    }
  }
  return report;
}

bool SimulatedArm::Blocked(const JointVector& q) const {
  return WorldContact(q).clearance < -kTouchToleranceMm;
}

void SimulatedArm::Tick() {
  const double dt = options_.tick_s;
  const double t = time_s_ + dt;
  if (options_.stall_joint >= 0 && !stalled_ && first_setpoint_s_ >= 0.0 &&
      t >= first_setpoint_s_ + options_.stall_after_s) {
    stalled_ = true;
    record_.stall_start_s = t;
  }
  // The servo reads the setpoint at the tick's start and feeds forward its mean velocity over
  // the tick (exact for the interpolation, also across the end of a setpoint's duration).
  JointVector r, rd, r_now, unused;
  SetpointAt(t, &r, &unused);
  SetpointAt(time_s_, &r_now, &unused);
  rd = (r - r_now) / dt;
  const double w = 2.0 * std::numbers::pi * options_.natural_frequency_hz;
  const double zeta = options_.damping_ratio;
  JointVector q = q_, qd = qd_;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    if (stalled_ && j == options_.stall_joint) {
      qd[j] = 0.0;
      effort_[j] = 0.0;
      continue;
    }
    double a = w * w * (r_now[j] - q_[j]) +
               2.0 * zeta * w * (options_.velocity_feedforward * rd[j] - qd_[j]);
    a = std::clamp(a, -acceleration_limit_[j], acceleration_limit_[j]);
    effort_[j] = a;
    qd[j] = std::clamp(qd_[j] + a * dt, -velocity_limit_[j], velocity_limit_[j]);
    q[j] = q_[j] + qd[j] * dt;
  }

  // Blocking contacts with the cell: only when the step may reach something.
  std::optional<motion::ClearanceReport> hit;
  const double bound = sweep_rate_.dot((q - checked_q_).cwiseAbs());
  if (!(safe_mm_ > bound)) {
    const motion::ClearanceReport report = WorldContact(q);
    checked_q_ = q;
    safe_mm_ = report.clearance;
    if (report.clearance < -kTouchToleranceMm) {
      hit = report;
      // The joints whose own step is free still move, in order.
      JointVector q_try = q_;
      for (int j = 0; j < motion::kNumJoints; ++j) {
        q_try[j] = q[j];
        if (Blocked(q_try)) {
          q_try[j] = q_[j];
          qd[j] = 0.0;
        }
      }
      q = q_try;
      checked_q_ = q;
      safe_mm_ = WorldContact(q).clearance;
    }
  }

  // The world contact: a blocked step is one (the pair that decided it).
  const int body_count = motion::kNumArmBodies;
  for (int b = 0; b < body_count; ++b) {
    const int open = active_world_[b];
    const bool same = hit && static_cast<int>(hit->body) == b && open >= 0;
    if (open >= 0 && !same) {
      record_.contacts[open].end_s = t;
      active_world_[b] = -1;
    }
  }
  if (hit) {
    const int b = static_cast<int>(hit->body);
    const std::string object = hit->object >= 0
                                   ? contact_.world().objects[hit->object].name
                                   : fmt::format("arm {}", motion::ToString(hit->other_body));
    const int open = active_world_[b];
    if (open >= 0 && record_.contacts[open].object != object) {
      record_.contacts[open].end_s = t;
      active_world_[b] = -1;
    }
    if (active_world_[b] < 0) {
      // Pressing on something is blocked every few ticks, as the free joints slide along it: a
      // contact that pauses briefly goes on.
      int resumed = -1;
      for (int i = static_cast<int>(record_.contacts.size()) - 1; i >= 0; --i) {
        const ContactEvent& c = record_.contacts[i];
        if (c.blocking && c.body == hit->body && c.object == object && c.end_s >= 0.0 &&
            t - c.end_s <= kContactPauseS) {
          resumed = i;
          break;
        }
      }
      if (resumed >= 0) {
        record_.contacts[resumed].end_s = -1.0;
        record_.contacts[resumed].min_distance_mm =
            std::min(record_.contacts[resumed].min_distance_mm, hit->distance);
      } else {
        record_.contacts.push_back({t, -1.0, hit->body, object, true, hit->distance, q});
        resumed = static_cast<int>(record_.contacts.size()) - 1;
      }
      active_world_[b] = resumed;
    } else {
      ContactEvent& c = record_.contacts[active_world_[b]];
      c.min_distance_mm = std::min(c.min_distance_mm, hit->distance);
    }
  }

  q_ = q;
  qd_ = qd;
  time_s_ = t;
  UpdateGripper();
  if (held_ >= 0) balls_[held_].p_base = HeldCenter(q_);
  UpdateContacts(q_);
}

void SimulatedArm::UpdateContacts(const JointVector& q) {
  if (balls_.empty()) return;
  // Ball contacts are not blocking and are recorded as the arm passes through.
  const motion::PosedArm posed = arm_.Pose(q);
  for (size_t ball = 0; ball < balls_.size(); ++ball) {
    if (static_cast<int>(ball) == held_) continue;
    const motion::Sphere sphere{balls_[ball].p_base, balls_[ball].radius_mm};
    for (int k = 0; k < kNumBallBodies; ++k) {
      const motion::ArmBody body = kBallBodies[k];
      const motion::Sphere bound = posed.Bound(body);
      int& open = active_ball_[ball * kNumBallBodies + k];
      const bool far = (bound.center - sphere.center).norm() > bound.radius + sphere.radius;
      const double d = far ? 1.0 : motion::ShapeGap(posed.Body(body), sphere);
      if (d < -kTouchToleranceMm) {
        if (open < 0) {
          record_.contacts.push_back({time_s_, -1.0, body,
                                      fmt::format("ball {} ({})", ball, balls_[ball].color), false,
                                      d, q});
          open = static_cast<int>(record_.contacts.size()) - 1;
        } else {
          record_.contacts[open].min_distance_mm =
              std::min(record_.contacts[open].min_distance_mm, d);
        }
      } else if (open >= 0) {
        record_.contacts[open].end_s = time_s_;
        open = -1;
      }
    }
  }
}

void SimulatedArm::UpdateGripper() {
  const double rate =
      options_.gripper_stroke_s > kMinStrokeS ? options_.tick_s / options_.gripper_stroke_s : 1.0;
  const double before = opening_;
  if (opening_ < opening_target_) {
    opening_ = std::min(opening_target_, opening_ + rate);
  } else {
    opening_ = std::max(opening_target_, opening_ - rate);
  }
  const double width_before = before * options_.jaw_open_width_mm;
  const double width = opening_ * options_.jaw_open_width_mm;
  if (held_ >= 0) {
    const double diameter = 2.0 * balls_[held_].radius_mm;
    if (width > diameter) {
      // Opened past the ball: it drops.
      const BallRest rest = DropBall(cell_, balls_[held_].p_base, balls_[held_].radius_mm);
      balls_[held_].p_base = rest.p_base;
      balls_[held_].in_gripper = false;
      record_.balls.push_back(
          {time_s_, held_, BallEventKind::kReleased, rest.p_base, rest.Describe(cell_)});
      held_ = -1;
      safe_mm_ = -1.0;
    } else {
      // The jaws rest on the ball.
      opening_ = std::max(opening_, diameter / options_.jaw_open_width_mm);
    }
    return;
  }
  if (!(width < width_before)) return;
  const Eigen::Vector3d tool = ToolPoint(q_);
  int caught = -1;
  double nearest = options_.grasp_capture_mm;
  for (size_t b = 0; b < balls_.size(); ++b) {
    const double diameter = 2.0 * balls_[b].radius_mm;
    const double off = (balls_[b].p_base - tool).norm();
    if (diameter <= width_before && diameter >= width && off <= nearest) {
      caught = static_cast<int>(b);
      nearest = off;
    }
  }
  if (caught < 0) return;
  held_ = caught;
  Ball& ball = balls_[caught];
  ball.in_gripper = true;
  // Held where the jaws closed on it (within the capture distance of the tool point).
  held_offset_ = motion::ForwardKinematics(model_, q_)[motion::kToolFrame].inverse() * ball.p_base;
  opening_ = std::max(opening_, 2.0 * ball.radius_mm / options_.jaw_open_width_mm);
  record_.balls.push_back({time_s_, caught, BallEventKind::kGrasped, ball.p_base, ""});
  safe_mm_ = -1.0;
  // The caught ball no longer touches the arm (it is in the jaws).
  for (int k = 0; k < kNumBallBodies; ++k) {
    int& open = active_ball_[caught * kNumBallBodies + k];
    if (open >= 0) {
      record_.contacts[open].end_s = time_s_;
      open = -1;
    }
  }
}

void SimulatedArm::MoveBall(int ball, const Eigen::Vector3d& p_base) {
  if (ball < 0 || ball >= static_cast<int>(balls_.size())) {
    throw Error(fmt::format("SimulatedArm::MoveBall: no ball {} (of {})", ball, balls_.size()));
  }
  if (ball == held_) throw Error(fmt::format("SimulatedArm::MoveBall: ball {} is held", ball));
  const BallRest rest = DropBall(cell_, p_base, balls_[ball].radius_mm);
  balls_[ball].p_base = rest.p_base;
  record_.balls.push_back(
      {time_s_, ball, BallEventKind::kMovedByHand, rest.p_base, rest.Describe(cell_)});
  UpdateContacts(q_);
}

int SimulatedArm::AddBall(Ball ball) {
  if (!(ball.radius_mm > 0.0 && ball.radius_mm <= kLargestBallRadiusMm)) {
    throw Error(fmt::format("SimulatedArm::AddBall: radius {} mm outside (0, {}]", ball.radius_mm,
                            kLargestBallRadiusMm));
  }
  ball.in_gripper = false;
  balls_.push_back(ball);
  active_ball_.resize(balls_.size() * kNumBallBodies, -1);
  const int index = static_cast<int>(balls_.size()) - 1;
  MoveBall(index, ball.p_base);
  return index;
}

void SimulatedArm::PoseScene(Scene* scene) const {
  scene->joint_angles = q_;
  scene->arm = arm_.Pose(q_);
  scene->balls = balls_;
}

}  // namespace pickplace::sim
