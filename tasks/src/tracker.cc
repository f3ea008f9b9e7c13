#include "pickplace/tasks/tracker.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>
#include <thread>

#include "pickplace/calib/localization.h"
#include "pickplace/core/error.h"
#include "pickplace/core/statistics.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/motion/arm_collision_model.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/shape_distance.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"

namespace pickplace::tasks {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using motion::JointTrajectory;
using motion::JointVector;

// The session's log holds the run, the stop at its end and this much more [s].
constexpr double kLogMarginS = 3.0;
// After the run's stop, the arm is streamed at rest this long before the hold [s].
constexpr double kSettleS = 0.1;
// Progress lines at most this often [s].
constexpr double kProgressPeriodS = 1.0;
// A joint slower than this is at rest [rad/s].
constexpr double kAtRestRadS = 1e-9;
// The ready pose counts as reached within this of it, each joint [rad]; farther, the arm moves
// there first.
constexpr double kReadyToleranceRad = 0.0087266462599716478;  // 0.5 deg
// The shortest share of a ball's outline the tracker's detector accepts.
constexpr double kTrackingMinOutlineFraction = 0.2;
// The tracking filter's detection noise [mm] and acceleration density [mm^2/s^3]
// (TrackOptions::filter says why).
constexpr double kTrackingMeasurementSigmaMm = 0.5;
constexpr double kTrackingAccelerationPsd = 5000.0;
// The arm's bodies the ball is checked against.
constexpr motion::ArmBody kMovingBodies[] = {motion::ArmBody::kUpperArm, motion::ArmBody::kForearm,
                                             motion::ArmBody::kGripper};

double Ms(double s) { return s * 1e3; }

// A frame exposed at t_e (session time) with its image.
struct Exposed {
  double t_e = 0.0;
  vision::Frame frame;
  double grab_ms = 0.0;
};

// Grabs frames in its own thread as the camera gives them; the newest waits to be taken.
class Grabber {
 public:
  Grabber(vision::FrameSource& camera, driver::Clock& clock, double t0, double latency_s)
      : camera_(&camera), clock_(&clock), t0_(t0), latency_s_(latency_s) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~Grabber() {
    stop_.store(true);
    thread_.join();
  }
  bool Take(Exposed* out) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!has_) return false;
    *out = std::move(newest_);
    has_ = false;
    return true;
  }
  // Why the camera stopped giving frames; empty while it gives them.
  std::string failure() {
    std::lock_guard<std::mutex> lock(mutex_);
    return failure_;
  }

 private:
  void Loop() {
    while (!stop_.load()) {
      Exposed e;
      std::string why;
      const double t_call = clock_->NowS();
      const Stopwatch grab;
      const vision::FrameStatus status = camera_->Grab(&e.frame, &why);
      const double t_return = clock_->NowS();
      std::lock_guard<std::mutex> lock(mutex_);
      if (status != vision::FrameStatus::kOk) {
        failure_ = fmt::format("{}: {}", vision::ToString(status), why);
        return;
      }
      e.grab_ms = Ms(grab.ElapsedSeconds());
      e.t_e = std::min(t_call, t_return - latency_s_) - t0_;
      newest_ = std::move(e);
      has_ = true;
    }
  }

  vision::FrameSource* camera_;
  driver::Clock* clock_;
  double t0_;
  double latency_s_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  Exposed newest_;
  bool has_ = false;
  std::string failure_;
  std::thread thread_;
};

// The joint angles the arm reported nearest time t, interpolated between the two samples around
// it (the session's log).
JointVector MeasuredAt(const driver::ExecutionLog& log, double t, const JointVector& fallback) {
  const std::vector<driver::TrackingSample>& s = log.samples;
  if (s.empty()) return fallback;
  const auto it = std::lower_bound(
      s.begin(), s.end(), t, [](const driver::TrackingSample& a, double v) { return a.t_s < v; });
  if (it == s.begin()) return it->measured;
  if (it == s.end()) return s.back().measured;
  const driver::TrackingSample& b = *it;
  const driver::TrackingSample& a = *(it - 1);
  const double span = b.t_s - a.t_s;
  const double f = span > 0.0 ? (t - a.t_s) / span : 1.0;
  return a.measured + f * (b.measured - a.measured);
}

double Horizontal(const Vector3d& a, const Vector3d& b) { return (a - b).head<2>().norm(); }

}  // namespace

vision::BallDetectorOptions TrackingDetectorOptions() {
  vision::BallDetectorOptions o;
  o.min_outline_fraction = kTrackingMinOutlineFraction;
  return o;
}

BallFilterOptions TrackingFilterOptions() {
  BallFilterOptions o;
  o.measurement_sigma_mm = kTrackingMeasurementSigmaMm;
  o.acceleration_psd = kTrackingAccelerationPsd;
  return o;
}

InterceptOptions TrackingInterceptOptions() {
  InterceptOptions o;
  o.hover_height_mm = kTrackingHoverHeightMm;
  return o;
}

const char* ToString(TrackStrategy strategy) {
  switch (strategy) {
    case TrackStrategy::kIntercept:
      return "intercept";
    case TrackStrategy::kSeedCubic:
      return "seed-cubic";
  }
  return "?";
}

bool ParseTrackStrategy(std::string_view name, TrackStrategy* strategy) {
  for (TrackStrategy s : {TrackStrategy::kIntercept, TrackStrategy::kSeedCubic}) {
    if (name == ToString(s)) {
      *strategy = s;
      return true;
    }
  }
  return false;
}

const char* ToString(TrackTermination termination) {
  switch (termination) {
    case TrackTermination::kCompleted:
      return "completed";
    case TrackTermination::kDriverFault:
      return "driver fault";
    case TrackTermination::kCameraFault:
      return "camera fault";
  }
  return "?";
}

bool TrackOptions::IsValid(std::string* why) const {
  const auto fail = [&](std::string m) {
    if (why) *why = "TrackOptions::" + m;
    return false;
  };
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(duration_s)) return fail(fmt::format("duration_s must be > 0, got {}", duration_s));
  if (!positive(rate_hz)) return fail(fmt::format("rate_hz must be > 0, got {}", rate_hz));
  if (!(latency_s >= 0.0 && std::isfinite(latency_s))) {
    return fail(fmt::format("latency_s must be >= 0, got {}", latency_s));
  }
  if (!(retarget_lead_s >= 0.0 && std::isfinite(retarget_lead_s))) {
    return fail(fmt::format("retarget_lead_s must be >= 0, got {}", retarget_lead_s));
  }
  if (!positive(reach_threshold_mm)) {
    return fail(fmt::format("reach_threshold_mm must be > 0, got {}", reach_threshold_mm));
  }
  if (!ready_ball_base_mm.allFinite()) return fail("ready_ball_base_mm must be finite");
  std::string inner;
  if (!detector.IsValid(&inner)) return fail("detector: " + inner);
  if (!filter.IsValid(&inner)) return fail("filter: " + inner);
  if (!intercept.IsValid(&inner)) return fail("intercept: " + inner);
  if (!stream.IsValid(&inner)) return fail("stream: " + inner);
  return true;
}

std::string TrackSummary::BriefReport() const {
  std::string out = fmt::format("{} ({}): ", ToString(termination), ToString(strategy));
  if (!first_detection_s) {
    out += "the ball was never detected";
  } else if (!time_to_reach_s) {
    out += fmt::format("first seen at {:.2f} s, never reached", *first_detection_s);
  } else {
    out += fmt::format(
        "reached {:.2f} s after its first detection, then RMS {:.2f} mm, max "
        "{:.2f} mm",
        *time_to_reach_s, rms_error_mm, max_error_mm);
  }
  out += fmt::format(
      "; {} frames, {} detections, {} retargets ({} refused); compute median "
      "{:.2f} ms (max {:.2f}), camera {:.1f} ms",
      frames.size(), detections, replacements, refusals, compute_median_ms, compute_max_ms,
      grab_median_ms);
  if (min_ball_clearance_mm)
    out += fmt::format("; ball clearance >= {:.1f} mm", *min_ball_clearance_mm);
  if (!message.empty()) out += ": " + message;
  return out;
}

motion::JointVector TrackReadyPose(const motion::RobotModel& model, const cell::WorkCell& cell,
                                   const TrackOptions& options, double radius_mm) {
  const Vector3d p_board =
      cell.base_T_board.inverse() *
      Vector3d(options.ready_ball_base_mm.x(), options.ready_ball_base_mm.y(), 0.0);
  const Vector3d tool = cell.BallOnBoard(p_board.x(), p_board.y(), radius_mm) +
                        Vector3d(0.0, 0.0, options.intercept.hover_height_mm);
  const motion::IkSummary ik = motion::SolveIk(model, tool);
  if (ik.Best() == nullptr) {
    throw Error(fmt::format("the tracking ready pose above ({:.0f}, {:.0f}) mm is out of reach: {}",
                            options.ready_ball_base_mm.x(), options.ready_ball_base_mm.y(),
                            ik.message));
  }
  return ik.Best()->q;
}

JointTrajectory WithStop(const JointTrajectory& trajectory, const motion::RobotModel& model,
                         double acceleration_scale) {
  if (trajectory.empty()) return trajectory;
  const motion::TrajectorySample end = trajectory.Sample(trajectory.duration());
  double duration = 0.0;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    duration = std::max(
        duration, std::abs(end.qd[j]) / (acceleration_scale * model.joint(j).max_acceleration));
  }
  if (end.qd.cwiseAbs().maxCoeff() <= kAtRestRadS) return trajectory;
  std::vector<motion::TrajectorySegment> segments = trajectory.segments();
  motion::TrajectorySegment stop;
  stop.t0 = trajectory.duration();
  stop.duration = duration;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    stop.c[j][0] = end.q[j];
    stop.c[j][1] = end.qd[j];
    stop.c[j][2] = -end.qd[j] / (2.0 * duration);
  }
  segments.push_back(stop);
  return JointTrajectory(std::move(segments));
}

Tracker::Tracker(cell::WorkCell cell, motion::RobotModel model, vision::ColorClasses colors,
                 TrackOptions options)
    : cell_(std::move(cell)),
      model_(std::move(model)),
      colors_(std::move(colors)),
      options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
  radius_mm_ =
      options_.color.empty() ? cell_.default_ball_radius_mm : cell_.BallRadius(options_.color);
  if (!options_.color.empty()) {
    const vision::ColorClass* tracked = nullptr;
    for (const vision::ColorClass& c : colors_.classes()) {
      if (c.name == options_.color) tracked = &c;
    }
    if (tracked == nullptr) {
      throw Error(fmt::format("track colour '{}' is not a colour class", options_.color));
    }
    if (tracked->radius_mm) radius_mm_ = *tracked->radius_mm;
  }
  // The gripper above the ball hides most of it, so its size cannot be measured from the arc
  // that shows: the detector fits the known radius.
  if (!options_.detector.fixed_radius_mm) options_.detector.fixed_radius_mm = radius_mm_;
  ready_q_ = TrackReadyPose(model_, cell_, options_, radius_mm_);
}

Tracker::~Tracker() = default;

TrackSummary Tracker::Run(vision::FrameSource& camera, driver::ArmDriver& arm,
                          const TrackHooks& hooks) {
  const Stopwatch wall;
  const TrackOptions& o = options_;
  TrackSummary summary;
  summary.strategy = o.strategy;
  const auto say = [&](const std::string& line) {
    if (hooks.progress) hooks.progress(line);
  };

  const motion::CollisionChecker checker(model_, motion::MakeCollisionWorld(cell_));
  const motion::ArmCollisionModel bodies(model_);
  vision::BallDetector detector(colors_, o.detector);
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(cell_);
  const calib::BallLocalizer localizer(cell_);
  BallFilter filter(o.filter);
  JointVector vmax, amax;
  for (int j = 0; j < motion::kNumJoints; ++j) {
    vmax[j] = o.intercept.limit_scale * model_.joint(j).max_velocity;
    amax[j] = o.intercept.limit_scale * model_.joint(j).max_acceleration;
  }

  // To the ready pose first.
  driver::ArmState at;
  if (const driver::LinkOutcome read = arm.ReadState(&at); !read.ok()) {
    summary.termination = TrackTermination::kDriverFault;
    summary.message = "reading the arm: " + read.message;
    return summary;
  }
  if ((at.position - ready_q_).cwiseAbs().maxCoeff() > kReadyToleranceRad) {
    say("moving to the ready pose");
    const driver::ExecutionSummary move = arm.MoveTo(ready_q_, checker);
    if (!move.ok()) {
      summary.termination = TrackTermination::kDriverFault;
      summary.message = "moving to the ready pose: " + move.BriefReport();
      summary.stream = move;
      return summary;
    }
  }

  // The session's log holds the run and its stop: the arm's reported angles at each exposure.
  driver::StreamOptions stream_options = o.stream;
  stream_options.log_capacity =
      static_cast<int>(std::ceil((o.duration_s + kLogMarginS) * arm.options().control_rate_hz));
  driver::ExecutionLog log;
  driver::StreamSession tracked(arm, checker, stream_options);
  if (!tracked.Start(&log)) {
    summary.termination = TrackTermination::kDriverFault;
    summary.stream = tracked.summary();
    summary.message = "starting the stream: " + summary.stream.message;
    return summary;
  }
  driver::Clock& clock = arm.transport().clock();
  const double t0 = clock.NowS() - tracked.now_s();
  if (hooks.started) hooks.started(t0);
  say(fmt::format("tracking for {:.1f} s ({}, {} frames, camera {}, arm {})", o.duration_s,
                  ToString(o.strategy),
                  o.timing == FrameTiming::kTriggered
                      ? fmt::format("{:.0f} Hz triggered", o.rate_hz)
                      : std::string("free-running"),
                  camera.Describe(), arm.transport().Describe()));

  double ball_z = cell_.BallOnBoard(0.0, 0.0, radius_mm_).z();
  double next_progress = kProgressPeriodS;
  bool reached = false;

  // One frame: detect, locate, filter, plan, replace; its row of the log.
  const auto process = [&](const Exposed& e) {
    const Stopwatch compute;
    const double start_s = tracked.reference_time_s() + o.retarget_lead_s;
    // The frame's time on the reference clock (they differ only after late cycles).
    const double clock_offset = tracked.reference_time_s() - tracked.now_s();
    TrackFrame row;
    row.t_s = e.t_e;
    row.grab_ms = e.grab_ms;

    const vision::BallDetectionResult found = detector.Detect(e.frame.image_bgr, &region);
    bool have = false;
    double best_score = -std::numeric_limits<double>::infinity();
    for (const vision::DetectedBall& b : found.balls) {
      if (b.region != vision::BallRegion::kOnBoard) continue;
      // An unknown colour is clutter as often as a ball: only classified balls are tracked.
      if (b.color == vision::kUnknownColor) continue;
      if (!o.color.empty() && colors_.Name(b.color) != o.color) continue;
      const calib::BallLocation loc = localizer.Locate(b.center_px, b.radius_mm);
      if (!loc.ok()) continue;
      // The one nearest the prediction once the filter has the ball; the most confident before.
      const double score = filter.initialised()
                               ? -(loc.p_base.head<2>() - filter.PredictPosition(e.t_e)).norm()
                               : b.confidence;
      if (score > best_score) {
        best_score = score;
        row.detected_base = loc.p_base;
        have = true;
      }
    }
    row.detected = have;
    if (have) {
      ball_z = row.detected_base.z();
      const FilterUpdate update = filter.Update(e.t_e, row.detected_base.head<2>());
      if (update != FilterUpdate::kAccepted && update != FilterUpdate::kInitialised) {
        row.note = fmt::format("detection {}", ToString(update));
      }
      ++summary.detections;
      if (!summary.first_detection_s) {
        summary.first_detection_s = e.t_e;
        say(fmt::format("ball seen at ({:.1f}, {:.1f}) mm in the frame of t = {:.3f} s",
                        row.detected_base.x(), row.detected_base.y(), e.t_e));
      }
    } else {
      filter.Predict(e.t_e);
      row.note = "no detection";
    }
    row.filtered = filter.initialised();
    if (row.filtered) {
      row.filtered_base = Vector3d(filter.position().x(), filter.position().y(), ball_z);
    }

    // The new trajectory, from where the reference will be when it takes over.
    const driver::ReferenceState from = tracked.ReferenceAt(start_s);
    std::optional<JointTrajectory> plan;
    // The filtered ball on the reference clock.
    BallState ball;
    ball.t_s = filter.time_s() + clock_offset;
    ball.p_base = row.filtered_base;
    ball.velocity_base = Vector3d(filter.velocity().x(), filter.velocity().y(), 0.0);
    if (o.strategy == TrackStrategy::kIntercept && filter.initialised()) {
      const InterceptPlan p =
          PlanIntercept(model_, ArmMotionState{start_s, from.q, from.qd}, ball, o.intercept);
      if (p.ok()) {
        plan = WithStop(p.trajectory, model_, o.intercept.limit_scale);
        row.predicted = true;
        row.predicted_base = p.tool_target_base - Vector3d(0, 0, o.intercept.hover_height_mm);
      } else {
        row.note = fmt::format("no intercept: {}", p.message);
      }
    } else if (o.strategy == TrackStrategy::kSeedCubic && have && tracked.RestTimeS() <= start_s) {
      const Vector3d target = row.detected_base + Vector3d(0, 0, o.intercept.hover_height_mm);
      const motion::IkSummary ik = motion::SolveIk(model_, target, from.q);
      double duration = 0.0;
      if (ik.Best() != nullptr &&
          FastestHermiteDuration(from.q, JointVector::Zero(), ik.Best()->q, JointVector::Zero(),
                                 vmax, amax, o.intercept.min_duration_s, o.intercept.max_duration_s,
                                 &duration)) {
        plan = JointTrajectory({HermiteSegment(from.q, JointVector::Zero(), ik.Best()->q,
                                               JointVector::Zero(), duration)});
        row.predicted = true;
        row.predicted_base = row.detected_base;
      } else {
        row.note = ik.Best() == nullptr ? "out of reach: " + ik.message : "no cubic fits";
      }
    }
    if (plan) {
      driver::ReplaceOutcome r = tracked.Replace(*plan, start_s);
      if (!r.ok() && r.refusal == driver::Refusal::kNotCertified &&
          o.strategy == TrackStrategy::kIntercept && o.intercept.follow_s > 0.0) {
        // Following the ball on past its predicted place may leave the certified region (the
        // arm near its own links or the cell): stop where it meets the ball instead.
        InterceptOptions no_follow = o.intercept;
        no_follow.follow_s = 0.0;
        const InterceptPlan p =
            PlanIntercept(model_, ArmMotionState{start_s, from.q, from.qd}, ball, no_follow);
        if (p.ok())
          r = tracked.Replace(WithStop(p.trajectory, model_, o.intercept.limit_scale), start_s);
      }
      row.replaced = r.ok();
      if (!r.ok())
        row.note = fmt::format("refused ({}): {}", driver::ToString(r.refusal), r.message);
    }
    row.compute_ms = Ms(compute.ElapsedSeconds());
    if (hooks.photo) hooks.photo(e.frame, found);

    // The figures at the exposure.
    const JointVector q = MeasuredAt(log, e.t_e, tracked.arm_state().position);
    row.ee_base = motion::ToolPosition(model_, q);
    if (hooks.ball_truth) row.true_base = hooks.ball_truth(e.t_e);
    if (row.true_base) {
      row.error_mm = Horizontal(row.ee_base, *row.true_base);
      const motion::PosedArm posed = bodies.Pose(q);
      const double radius = radius_mm_;
      double clearance = std::numeric_limits<double>::infinity();
      for (motion::ArmBody body : kMovingBodies) {
        clearance = std::min(
            clearance, motion::ShapeGap(posed.Body(body), motion::Sphere{*row.true_base, radius}));
      }
      row.ball_clearance_mm = clearance;
    } else if (row.filtered) {
      row.error_mm = Horizontal(row.ee_base, row.filtered_base);
    } else {
      row.error_mm = std::numeric_limits<double>::quiet_NaN();
    }
    if (!reached && summary.first_detection_s && std::isfinite(row.error_mm) &&
        row.error_mm <= o.reach_threshold_mm) {
      reached = true;
      summary.reached_s = e.t_e;
      summary.time_to_reach_s = e.t_e - *summary.first_detection_s;
      say(fmt::format("within {:.1f} mm at t = {:.3f} s, {:.3f} s after the first detection",
                      o.reach_threshold_mm, e.t_e, *summary.time_to_reach_s));
    }
    if (e.t_e >= next_progress) {
      next_progress += kProgressPeriodS;
      say(fmt::format("t = {:.1f} s: error {:.1f} mm, compute {:.2f} ms, camera {:.1f} ms{}", e.t_e,
                      row.error_mm, row.compute_ms, row.grab_ms,
                      row.note.empty() ? "" : "; " + row.note));
    }
    summary.frames.push_back(std::move(row));
  };

  const auto camera_fault = [&](const std::string& why) {
    summary.termination = TrackTermination::kCameraFault;
    summary.message = "the camera: " + why;
  };
  if (o.timing == FrameTiming::kTriggered) {
    const double period = 1.0 / o.rate_hz;
    std::deque<Exposed> in_flight;
    long next_frame = 0;
    while (tracked.running()) {
      const double exposure = next_frame * period;
      const double available = in_flight.empty() ? std::numeric_limits<double>::infinity()
                                                 : in_flight.front().t_e + o.latency_s;
      if (exposure <= available && exposure <= o.duration_s) {
        if (!tracked.RunUntil(exposure)) break;
        Exposed e;
        e.t_e = exposure;
        std::string why;
        const Stopwatch grab;
        if (camera.Grab(&e.frame, &why) != vision::FrameStatus::kOk) {
          camera_fault(why);
          break;
        }
        e.grab_ms = Ms(grab.ElapsedSeconds());
        in_flight.push_back(std::move(e));
        ++next_frame;
      } else if (available <= o.duration_s) {
        if (!tracked.RunUntil(available)) break;
        process(in_flight.front());
        in_flight.pop_front();
      } else {
        tracked.RunUntil(o.duration_s);
        break;
      }
    }
  } else {
    Grabber grabber(camera, clock, t0, o.latency_s);
    Exposed e;
    while (tracked.running() && tracked.now_s() < o.duration_s) {
      if (!tracked.Step()) break;
      if (grabber.Take(&e)) process(e);
      if (const std::string why = grabber.failure(); !why.empty()) {
        camera_fault(why);
        break;
      }
    }
  }

  // Brake to rest, settle, hold.
  if (tracked.running()) {
    const driver::ReplaceOutcome brake =
        tracked.BrakeToRest(tracked.reference_time_s() + o.retarget_lead_s);
    if (!brake.ok()) say("the stop at the end was refused: " + brake.message);
    tracked.RunUntil(tracked.RestTimeS() + kSettleS);
  }
  summary.stream = tracked.Stop();
  summary.replacements = tracked.replacements();
  summary.refusals = tracked.refusals();
  if (summary.stream.status != driver::ExecutionStatus::kSucceeded) {
    summary.termination = TrackTermination::kDriverFault;
    summary.message = summary.stream.message;
  }

  // Figures.
  std::vector<double> compute, grab;
  double sum_sq = 0.0;
  int n = 0;
  summary.max_error_moving_mm = hooks.ball_moving ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  for (const TrackFrame& f : summary.frames) {
    compute.push_back(f.compute_ms);
    grab.push_back(f.grab_ms);
    if (f.ball_clearance_mm) {
      summary.min_ball_clearance_mm = std::min(
          summary.min_ball_clearance_mm.value_or(*f.ball_clearance_mm), *f.ball_clearance_mm);
    }
    if (!summary.reached_s || f.t_s < *summary.reached_s || !std::isfinite(f.error_mm)) continue;
    sum_sq += f.error_mm * f.error_mm;
    ++n;
    summary.max_error_mm = std::max(summary.max_error_mm, f.error_mm);
    if (hooks.ball_moving && hooks.ball_moving(f.t_s)) {
      summary.max_error_moving_mm = std::max(summary.max_error_moving_mm, f.error_mm);
    }
  }
  summary.rms_error_mm = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  if (!compute.empty()) {
    summary.compute_median_ms = Median(compute);
    summary.compute_p90_ms = Percentile(compute, 0.9);
    summary.compute_max_ms = *std::max_element(compute.begin(), compute.end());
    summary.grab_median_ms = Median(grab);
  }
  summary.wall_time_s = wall.ElapsedSeconds();
  say(summary.BriefReport());
  return summary;
}

}  // namespace pickplace::tasks
