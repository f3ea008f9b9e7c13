// `pickplace sort`: the main job. Photos, detection and localization with the work cell, pick and
// place into each colour's bin, until the board is empty; progress on stderr, a summary JSON
// (--summary, the format docs/REPORT.md describes), the photos with their overlays (--frames).
// Defaults: the twin (its camera and the simulated arm in-process) on a random scene
// (--seed, --balls); --camera and --arm name real devices or a simulated arm over UDP.
#include <fmt/format.h>

#include <unistd.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "../cli_checks.h"
#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"
#include "pickplace/report/html_report.h"
#include "pickplace/sim/sort_scene.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/sim/twin_link.h"
#include "pickplace/tasks/sorter.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::app {
namespace {

namespace fs = std::filesystem;

struct SortArgs {
  std::string camera = "sim";
  std::string arm = "sim";
  std::string cell_file;
  std::string camera_model;
  std::string colors_file;
  std::string robot_file;
  std::string scene_file;
  uint64_t seed = 1;
  int balls = 12;
  std::string summary;
  std::string frames;
  std::string html;
  int max_attempts = 3;
};

nlohmann::json Point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

nlohmann::json Optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json SummaryJson(const tasks::SortSummary& s, const SortArgs& a,
                           const std::vector<nlohmann::json>& frames) {
  nlohmann::json balls = nlohmann::json::array();
  int retries = 0;
  for (const tasks::SortedBall& b : s.balls) {
    const int r = std::max(0, b.attempts - 1);
    retries += r;
    balls.push_back({{"id", b.id},
                     {"color", b.color},
                     {"radius_mm", b.radius_mm},
                     {"detected_mm", Point(b.detected_base)},
                     {"true_mm", b.true_base ? Point(*b.true_base) : nlohmann::json(nullptr)},
                     {"pick_start_s", Optional(b.pick_start_s)},
                     {"pick_end_s", Optional(b.pick_end_s)},
                     {"place_end_s", Optional(b.place_end_s)},
                     {"attempts", b.attempts},
                     {"retries", r},
                     {"outcome", tasks::ToString(b.outcome)},
                     {"reason", b.outcome == tasks::BallOutcome::kSorted ? "" : b.reason},
                     {"bin", b.color},
                     {"first_photo", b.first_photo}});
  }
  return {{"format", "pickplace-sort-summary"},
          {"version", 1},
          {"pickplace_version", std::string(kVersion)},
          {"backend", a.camera == "sim" && a.arm == "sim" ? "twin" : a.camera + " / " + a.arm},
          {"camera", a.camera_model.empty() ? "the cell's" : a.camera_model},
          {"cell", a.cell_file.empty() ? "<builtin>/lab_cell.yaml" : a.cell_file},
          {"dataset",
           a.scene_file.empty() ? fmt::format("seed {}, {} balls", a.seed, a.balls) : a.scene_file},
          {"termination", tasks::ToString(s.termination)},
          {"message", s.message},
          {"balls", balls},
          {"totals",
           {{"balls", s.balls.size()},
            {"sorted", s.sorted},
            {"skipped", s.skipped},
            {"failed", s.failed},
            {"retries", retries},
            {"photos", s.photos},
            {"duration_s", s.arm_time_s},
            {"motion_s", s.motion_time_s},
            {"bound_s", s.bound_time_s},
            {"balls_per_minute", s.BallsPerMinute()},
            {"planning_s", s.planning_time_s},
            {"wall_s", s.wall_time_s}}},
          {"frames", frames}};
}

void Run(const SortArgs& a, const CommandContext& ctx) {
  const motion::RobotModel model = motion::RobotModel::Load(a.robot_file);
  cell::WorkCell cell = cell::LoadWorkCell(a.cell_file);
  if (!a.camera_model.empty()) cell.camera = camera::ReadCameraFile(a.camera_model);
  const vision::ColorClasses colors = vision::LoadColorClasses(a.colors_file);
  if (a.max_attempts < 1 || a.max_attempts > 20) {
    throw Error(fmt::format("--max-attempts {}: must be 1 to 20", a.max_attempts));
  }
  if (!a.frames.empty() && !fs::is_directory(a.frames)) {
    throw Error(fmt::format("--frames {}: not a folder", a.frames));
  }
  tasks::SortOptions options;
  options.max_attempts = a.max_attempts;
  tasks::Sorter sorter(cell, model, colors, options);
  sorter.CheckSetup();

  // The twin renders the lab cell as it truly is; the models the run uses are the user's.
  const bool twin_camera = a.camera == "sim";
  std::optional<sim::Twin> twin;
  std::optional<sim::Scene> scene;
  if (twin_camera || a.arm == "sim") {
    twin.emplace(cell::LoadWorkCell(""), model);
    scene = a.scene_file.empty() ? sim::SampleSortScene(*twin, a.balls, a.seed)
                                 : sim::ReadSortScene(*twin, a.scene_file);
  }
  ArmLink arm =
      ConnectArm(a.arm, model, twin ? twin->cell() : cell, options.pick_place.camera_clear_q,
                 driver::DriverOptions(), scene ? scene->balls : std::vector<sim::Ball>{});
  std::unique_ptr<vision::FrameSource> camera;
  std::unique_ptr<sim::RemoteTwin> remote;
  sim::TwinCamera* twin_cam = nullptr;
  if (twin_camera) {
    sim::TwinCamera::Poser poser = TwinCameraPoser(a.arm, arm, model, &remote);
    auto cam = std::make_unique<sim::TwinCamera>(*twin, *scene, std::move(poser));
    twin_cam = cam.get();
    camera = std::move(cam);
  } else {
    camera = vision::OpenFrameSource(a.camera);
  }

  OutputTransaction out;
  std::vector<nlohmann::json> frames;
  // The photos as the report will find them (it reads files): name -> PNG bytes.
  std::vector<std::pair<std::string, std::vector<unsigned char>>> photos;
  tasks::SortHooks hooks;
  hooks.progress = [](const std::string& line) { fmt::print(stderr, "sort: {}\n", line); };
  if (!a.frames.empty()) {
    hooks.photo = [&](const vision::Frame& frame, const vision::BallDetectionResult& detected) {
      const cv::Mat overlay = vision::DrawBallOverlay(frame.image_bgr, detected, colors);
      std::vector<unsigned char> png;
      cv::imencode(".png", overlay, png);
      const fs::path file = fs::path(a.frames) / fmt::format("photo_{:03d}.png", frame.index);
      out.Stage(file, png);
      // Named relative to the summary's folder, as the report looks them up.
      const fs::path summary_dir =
          fs::absolute(a.summary.empty() ? fs::path(".") : fs::path(a.summary).parent_path());
      const std::string relative = fs::absolute(file).lexically_relative(summary_dir).string();
      if (!a.html.empty()) photos.push_back({relative, png});
      frames.push_back({{"file", relative},
                        {"t_s", frame.capture_time_s},
                        {"caption", fmt::format("photo {}", frame.index)}});
    };
  }
  if (twin_cam != nullptr) {
    hooks.truth = [twin_cam, &arm]() {
      std::vector<std::pair<std::string, Eigen::Vector3d>> t;
      const std::vector<sim::Ball>& balls =
          arm.sim ? arm.sim->balls() : twin_cam->last_scene().balls;
      for (const sim::Ball& b : balls) t.push_back({b.color, b.p_base});
      return t;
    };
  }
  fmt::print(stderr, "sort: camera {}, arm {}\n", camera->Describe(), arm.transport->Describe());
  const tasks::SortSummary summary = sorter.Run(*camera, *arm.driver, hooks);

  const nlohmann::json json = SummaryJson(summary, a, frames);
  if (!a.summary.empty()) out.Stage(a.summary, json.dump(2) + "\n");
  if (!a.html.empty()) {
    // The page reads the photos from files: a scratch copy where the summary says they are, so
    // every output is still committed together.
    const fs::path scratch = fs::temp_directory_path() / fmt::format("pickplace_sort_{}", getpid());
    for (const auto& [name, png] : photos) {
      if (name.rfind("..", 0) == 0) continue;  // outside the summary's folder: not embedded
      const fs::path file = (scratch / name).lexically_normal();
      fs::create_directories(file.parent_path());
      WriteFileAtomically(file, png);
    }
    std::string html;
    try {
      html = report::BuildHtmlReport(
          {{a.summary.empty() ? "pickplace sort" : a.summary, scratch, json}});
    } catch (...) {
      fs::remove_all(scratch);
      throw;
    }
    fs::remove_all(scratch);
    out.Stage(a.html, html);
  }
  out.Commit();
  if (ctx.global->json) {
    PrintJson(json);
  } else {
    fmt::print("{}\n", summary.BriefReport());
    for (const tasks::SortedBall& b : summary.balls) {
      if (b.outcome != tasks::BallOutcome::kSorted) {
        fmt::print("  ball {} ({}): {}: {}\n", b.id, b.color, tasks::ToString(b.outcome), b.reason);
      }
    }
  }
  if (!summary.ok() || summary.failed > 0) NoResult(ctx, summary.BriefReport());
}

}  // namespace

void RegisterSortCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<SortArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sort", "Sort the balls on the board into their colours' bins (the twin by default)");
  cmd->add_option("--camera", args->camera, "Photos: sim (the twin), v4l2:/dev/videoN, dir:PATH")
      ->capture_default_str();
  cmd->add_option("--arm", args->arm, kArmFlagHelp)->capture_default_str();
  cmd->add_option("--cell", args->cell_file, "Work cell file (default: the built-in lab cell)");
  cmd->add_option("--camera-model", args->camera_model,
                  "Camera file replacing the cell's camera (e.g. from pickplace calibrate)");
  cmd->add_option("--colors", args->colors_file, "Colour classes (default: built in)");
  cmd->add_option("--robot", args->robot_file, "Robot file (default: built in)");
  cmd->add_option("--scene", args->scene_file, "The twin's balls from a scene file");
  cmd->add_option("--seed", args->seed, "The twin's random scene")->capture_default_str();
  cmd->add_option("--balls", args->balls, "Balls in the twin's random scene")
      ->check(InRange(0, kMaxSceneBalls))
      ->capture_default_str();
  cmd->add_option("--summary", args->summary, "Write the run's summary (JSON) here");
  cmd->add_option("--frames", args->frames, "Save every photo with its overlay in this folder");
  cmd->add_option("--html", args->html, "Write the run's report (one HTML page) here");
  cmd->add_option("--max-attempts", args->max_attempts, "Picks of one ball before it is skipped")
      ->capture_default_str();
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
