// `pickplace track`: the arm follows a ball rolling on the board, hovering above it. Each camera
// frame is detected, located, filtered and predicted, and the arm retargeted from its moving
// state (tasks/tracker.h); progress on stderr, the per-frame log (--log, CSV) and the summary
// (--summary, JSON), both in the formats docs/REPORT.md describes, written together at the end.
// Defaults: the twin (its camera and the simulated arm in-process on the simulated clock) with a
// seeded moving ball (--motion, --speed-mm-s, --seed); --camera and --arm name real devices or a
// simulated arm over UDP (real time), as for `pickplace sort`.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"
#include "pickplace/sim/moving_ball.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/sim/twin_link.h"
#include "pickplace/tasks/tracker.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::app {
namespace {

namespace fs = std::filesystem;

// The fastest ball the twin rolls [mm/s].
constexpr double kMaxSpeedMmS = 100.0;
// The longest run [s].
constexpr double kMaxDurationS = 600.0;
// The twin's ball rolls on this much longer than the run (it then rests) [s].
constexpr double kPathMarginS = 1.0;
// The track log's header (docs/REPORT.md).
constexpr const char* kLogHeader =
    "t_s,detected,detected_x_mm,detected_y_mm,detected_z_mm,filtered_x_mm,filtered_y_mm,"
    "filtered_z_mm,predicted_x_mm,predicted_y_mm,predicted_z_mm,ee_x_mm,ee_y_mm,ee_z_mm,error_mm,"
    "compute_ms";

struct TrackArgs {
  std::string camera = "sim";
  std::string arm = "sim";
  std::string cell_file;
  std::string camera_model;
  std::string colors_file;
  std::string robot_file;
  std::string motion = "line";
  double speed_mm_s = 50.0;
  uint64_t seed = 1;
  double rate_hz = 30.0;
  double latency_ms = 50.0;
  double duration_s = 4.0;
  double hover_mm = tasks::kTrackingHoverHeightMm;
  std::string color = "red";
  std::string strategy = "intercept";
  std::string log;
  std::string summary;
};

nlohmann::json Optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// "x,y,z" or ",," for a point that is not known.
std::string Cells(bool known, const Eigen::Vector3d& p) {
  return known ? fmt::format("{:.3f},{:.3f},{:.3f}", p.x(), p.y(), p.z()) : std::string(",,");
}

std::string LogCsv(const tasks::TrackSummary& s) {
  std::string out = std::string(kLogHeader) + "\n";
  for (const tasks::TrackFrame& f : s.frames) {
    out += fmt::format("{:.4f},{},{},{},{},{},{},{:.3f}\n", f.t_s, f.detected ? 1 : 0,
                       Cells(f.detected, f.detected_base), Cells(f.filtered, f.filtered_base),
                       Cells(f.predicted, f.predicted_base), Cells(true, f.ee_base),
                       std::isfinite(f.error_mm) ? fmt::format("{:.4f}", f.error_mm) : "",
                       f.compute_ms);
  }
  return out;
}

nlohmann::json SummaryJson(const tasks::TrackSummary& s, const TrackArgs& a,
                           const tasks::TrackOptions& options, bool twin_ball,
                           const std::optional<std::string>& log_ref) {
  nlohmann::json j = {
      {"format", "pickplace-track-summary"},
      {"version", 1},
      {"pickplace_version", std::string(kVersion)},
      {"backend", a.camera == "sim" && a.arm == "sim" ? "twin" : a.camera + " / " + a.arm},
      {"camera", a.camera_model.empty() ? "the cell's" : a.camera_model},
      {"cell", a.cell_file.empty() ? "<builtin>/lab_cell.yaml" : a.cell_file},
      {"frames", s.frames.size()},
      {"duration_s", a.duration_s},
      {"reach_threshold_mm", options.reach_threshold_mm},
      {"time_to_reach_s", Optional(s.time_to_reach_s)},
      {"rms_error_mm", s.rms_error_mm},
      {"max_error_mm", s.max_error_mm},
      {"first_detection_s", Optional(s.first_detection_s)},
      {"reached_s", Optional(s.reached_s)},
      {"termination", tasks::ToString(s.termination)},
      {"message", s.message},
      {"strategy", tasks::ToString(s.strategy)},
      {"motion", twin_ball ? nlohmann::json(a.motion) : nlohmann::json(nullptr)},
      {"speed_mm_s", twin_ball ? nlohmann::json(a.speed_mm_s) : nlohmann::json(nullptr)},
      {"seed", twin_ball ? nlohmann::json(a.seed) : nlohmann::json(nullptr)},
      {"rate_hz", a.rate_hz},
      {"latency_ms", a.latency_ms},
      {"hover_mm", a.hover_mm},
      {"error_truth", twin_ball ? "twin" : "filtered"},
      {"max_error_moving_mm",
       std::isfinite(s.max_error_moving_mm) ? nlohmann::json(s.max_error_moving_mm) : nullptr},
      {"detections", s.detections},
      {"retargets", s.replacements},
      {"retargets_refused", s.refusals},
      {"compute_ms",
       {{"median", s.compute_median_ms}, {"p90", s.compute_p90_ms}, {"max", s.compute_max_ms}}},
      {"camera_ms", {{"median", s.grab_median_ms}}},
      {"min_ball_clearance_mm", Optional(s.min_ball_clearance_mm)},
      {"stream",
       {{"status", driver::ToString(s.stream.termination)},
        {"cycles", s.stream.cycles},
        {"replies_missed", s.stream.replies_missed},
        {"max_cycle_late_ms", s.stream.max_cycle_late_s * 1e3},
        {"held", s.stream.held}}},
      {"wall_s", s.wall_time_s}};
  if (log_ref) j["log"] = *log_ref;
  return j;
}

void Run(const TrackArgs& a, const CommandContext& ctx) {
  const motion::RobotModel model = motion::RobotModel::Load(a.robot_file);
  cell::WorkCell cell = cell::LoadWorkCell(a.cell_file);
  if (!a.camera_model.empty()) cell.camera = camera::ReadCameraFile(a.camera_model);
  const vision::ColorClasses colors = vision::LoadColorClasses(a.colors_file);
  sim::BallMotionKind motion_kind;
  if (!sim::ParseBallMotionKind(a.motion, &motion_kind)) {
    throw Error(fmt::format("--motion '{}': must be line, circle, walk or stop-go", a.motion));
  }
  tasks::TrackOptions options;
  if (!tasks::ParseTrackStrategy(a.strategy, &options.strategy)) {
    throw Error(fmt::format("--strategy '{}': must be intercept or seed-cubic", a.strategy));
  }
  if (!(a.speed_mm_s > 0.0 && a.speed_mm_s <= kMaxSpeedMmS)) {
    throw Error(fmt::format("--speed-mm-s {}: must be in (0, {:.0f}]", a.speed_mm_s, kMaxSpeedMmS));
  }
  if (!(a.rate_hz > 0.0 && std::isfinite(a.rate_hz))) {
    throw Error(fmt::format("--rate-hz {}: must be > 0", a.rate_hz));
  }
  if (!(a.latency_ms >= 0.0 && std::isfinite(a.latency_ms))) {
    throw Error(fmt::format("--latency-ms {}: must be >= 0", a.latency_ms));
  }
  if (!(a.duration_s > 0.0 && a.duration_s <= kMaxDurationS)) {
    throw Error(
        fmt::format("--duration-s {}: must be in (0, {:.0f}]", a.duration_s, kMaxDurationS));
  }
  if (!(a.hover_mm >= 0.0 && std::isfinite(a.hover_mm))) {
    throw Error(fmt::format("--hover-mm {}: must be >= 0", a.hover_mm));
  }
  options.duration_s = a.duration_s;
  options.rate_hz = a.rate_hz;
  options.latency_s = a.latency_ms * 1e-3;
  options.color = a.color;
  options.intercept.hover_height_mm = a.hover_mm;
  options.timing =
      a.arm == "sim" ? tasks::FrameTiming::kTriggered : tasks::FrameTiming::kFreeRunning;
  tasks::Tracker tracker(cell, model, colors, options);

  // The twin renders the lab cell as it truly is, with the ball rolling where the scenario says.
  const bool twin_camera = a.camera == "sim";
  std::optional<sim::Twin> twin;
  std::optional<sim::MovingBall> ball;
  if (twin_camera) {
    twin.emplace(cell::LoadWorkCell(""), model);
    sim::BallMotionOptions motion;
    motion.kind = motion_kind;
    motion.speed_mm_s = a.speed_mm_s;
    motion.seed = a.seed;
    motion.duration_s = a.duration_s + kPathMarginS;
    motion.radius_mm = twin->cell().BallRadius(a.color);
    motion.hover_height_mm = a.hover_mm;
    ball.emplace(sim::MakeBallPath(twin->cell(), model, motion, tracker.ready_q()), a.color,
                 motion.radius_mm);
  }
  ArmLink arm = ConnectArm(a.arm, model, twin ? twin->cell() : cell, tracker.ready_q());
  std::unique_ptr<vision::FrameSource> camera;
  std::unique_ptr<sim::RemoteTwin> remote;
  if (twin_camera) {
    sim::TwinCamera::Poser poser = TwinCameraPoser(a.arm, arm, model, &remote);
    driver::Clock* clock = &arm.transport->clock();
    camera = std::make_unique<sim::TwinCamera>(
        *twin, twin->EmptyScene(),
        ball->Poser(std::move(poser), [clock] { return clock->NowS(); }));
  } else {
    camera = vision::OpenFrameSource(a.camera);
  }

  tasks::TrackHooks hooks;
  hooks.progress = [](const std::string& line) { fmt::print(stderr, "track: {}\n", line); };
  if (ball) {
    hooks.started = [&](double t0) { ball->set_origin_s(t0); };
    hooks.ball_truth = [&](double t) -> std::optional<Eigen::Vector3d> {
      return ball->path().Position(t);
    };
    hooks.ball_moving = [&](double t) { return ball->path().Velocity(t).norm() > 0.0; };
  }
  const tasks::TrackSummary summary = tracker.Run(*camera, *arm.driver, hooks);

  OutputTransaction out;
  std::optional<std::string> log_ref;
  if (!a.log.empty()) {
    out.Stage(a.log, LogCsv(summary));
    const fs::path summary_dir =
        a.summary.empty() ? fs::current_path() : fs::absolute(a.summary).parent_path();
    log_ref = fs::absolute(a.log).lexically_relative(summary_dir).string();
  }
  const nlohmann::json json = SummaryJson(summary, a, tracker.options(), ball.has_value(), log_ref);
  if (!a.summary.empty()) out.Stage(a.summary, json.dump(2) + "\n");
  out.Commit();
  if (ctx.global->json) {
    PrintJson(json);
  } else {
    fmt::print("{}\n", summary.BriefReport());
  }
  if (!summary.ok() || !summary.time_to_reach_s) *ctx.exit_code = kExitNoResult;
}

}  // namespace

void RegisterTrackCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Follow a ball rolling on the board with the arm, hovering above it (the twin by "
      "default)");
  cmd->add_option("--camera", args->camera, "Frames: sim (the twin), v4l2:/dev/videoN, dir:PATH")
      ->capture_default_str();
  cmd->add_option("--arm", args->arm, kArmFlagHelp)->capture_default_str();
  cmd->add_option("--cell", args->cell_file, "Work cell file (default: the built-in lab cell)");
  cmd->add_option("--camera-model", args->camera_model,
                  "Camera file replacing the cell's camera (e.g. from pickplace calibrate)");
  cmd->add_option("--colors", args->colors_file, "Colour classes (default: built in)");
  cmd->add_option("--robot", args->robot_file, "Robot file (default: built in)");
  cmd->add_option("--motion", args->motion, "The twin's ball: line, circle, walk or stop-go")
      ->capture_default_str();
  cmd->add_option("--speed-mm-s", args->speed_mm_s, "The twin's ball's speed [mm/s], up to 100")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "The twin's ball's path")->capture_default_str();
  cmd->add_option("--rate-hz", args->rate_hz, "Camera frames per second (the twin's)")
      ->capture_default_str();
  cmd->add_option("--latency-ms", args->latency_ms, "From exposure to image [ms]")
      ->capture_default_str();
  cmd->add_option("--duration-s", args->duration_s, "How long to track [s]")->capture_default_str();
  cmd->add_option("--hover-mm", args->hover_mm, "Tool point above the ball's centre [mm]")
      ->capture_default_str();
  cmd->add_option("--color", args->color, "The ball's colour class")->capture_default_str();
  cmd->add_option("--strategy", args->strategy,
                  "intercept (filter, predict, retarget from the moving arm) or seed-cubic (a "
                  "cubic from rest to each detection, the seed's)")
      ->capture_default_str();
  cmd->add_option("--log", args->log, "Write the per-frame log here (CSV)");
  cmd->add_option("--summary", args->summary, "Write the run's summary here (JSON)");
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
