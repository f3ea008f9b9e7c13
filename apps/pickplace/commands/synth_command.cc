// `pickplace synth calibration|scene|gripper`: synthetic datasets from the digital twin.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "../cli_checks.h"
#include "../commands.h"
#include "pickplace/calib/camera_fit.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/camera/camera_model_type.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"
#include "pickplace/core/random.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/synthetic_dataset.h"
#include "pickplace/sim/twin.h"

namespace pickplace::app {
namespace {

namespace fs = std::filesystem;

// Bounds on what one synth run makes: images (each a few hundred ms and about a megabyte), blur
// (a sigma of 20 px already erases a 25 mm square at the lab distance; the kernel grows with it),
// rays per pixel (the renderer's own limit), and the lens residual.
constexpr int kMaxImages = 1000;
constexpr double kMaxBlurPx = 20.0;
constexpr int kMaxSupersampling = 16;
constexpr double kMaxResidualPx = 20.0;
constexpr double kMinResidualPeriodPx = 10.0;
constexpr double kMaxResidualPeriodPx = 100000.0;
// The cell's own file in a synthetic dataset (sim/synthetic_dataset.cc writes it).
constexpr const char* kCellFileName = "cell.yaml";

// The built-in camera file of the lab lens for each model.
std::string BuiltinCameraFor(camera::CameraModelType type) {
  switch (type) {
    case camera::CameraModelType::kScaramuzza:
      return "lab_camera.yaml";
    case camera::CameraModelType::kKannalaBrandt4:
      return "lab_camera_kb4.yaml";
    case camera::CameraModelType::kPinholeRadtan:
      return "lab_camera_pinhole.yaml";
  }
  return "lab_camera.yaml";
}

struct SynthArgs {
  std::string out;
  bool overwrite = false;
  int images = 30;
  uint64_t seed = 1;
  std::string model;        // empty: the cell's camera
  std::string camera_file;  // overrides --model
  std::string cell_file;
  std::string robot_file;
  double residual_px = 0.0;
  double residual_period_px = 300.0;
  double blur_px = 0.0;
  int supersampling = 4;
  bool sharp = false;
  // scene
  int balls = 12;
  bool grid = false;
  // gripper
  std::string color = "orange";
  // Poses hiding more of the held ball are resampled. The ball detector needs about 90% of the
  // silhouette (the jaws' shadow on the rest biases its circle fit), so that is the default here;
  // the library's looser default suits simulated centroids.
  double min_visible = 0.9;
};

void AddCommon(CLI::App* cmd, SynthArgs* a) {
  cmd->add_option("--out", a->out,
                  "Output folder: new or empty (created if needed; written all or nothing)")
      ->required();
  cmd->add_flag("--overwrite", a->overwrite,
                "Replace a dataset written there before (its images, manifest and cell file; "
                "other files stay)");
  cmd->add_option("--seed", a->seed, "Seed: same seed, same bytes")->capture_default_str();
  cmd->add_option("--cell", a->cell_file, "Work-cell file (default: built-in lab_cell.yaml)");
  cmd->add_option("--robot", a->robot_file, "Robot file (default: built-in rbe3001.yaml)");
  cmd->add_option("--model", a->model,
                  "Lens model of the twin: kb4, scaramuzza or pinhole (the lab lens: its built-in "
                  "camera file for that model, else that model fitted to the cell's camera)");
  cmd->add_option("--camera", a->camera_file,
                  "Camera file for the twin's lens (overrides --model)");
  cmd->add_option("--residual-px", a->residual_px,
                  "Amplitude of the lens's radial residual no model expresses [px] (0 = off)")
      ->check(InRange(-kMaxResidualPx, kMaxResidualPx, "px"))
      ->capture_default_str();
  cmd->add_option("--residual-period-px", a->residual_period_px,
                  "Radial period of the residual [px]")
      ->check(InRange(kMinResidualPeriodPx, kMaxResidualPeriodPx, "px"))
      ->capture_default_str();
  cmd->add_option("--blur-px", a->blur_px, "Gaussian defocus blur sigma [px] (0: the default)")
      ->check(InRange(0.0, kMaxBlurPx, "px"))
      ->capture_default_str();
  cmd->add_option("--supersampling", a->supersampling, "N: N x N rays at edges and corners")
      ->check(InRange(1, kMaxSupersampling))
      ->capture_default_str();
  cmd->add_flag("--sharp", a->sharp, "No noise, blur or vignetting (for accuracy tests)");
}

std::string CommandLine(const char* kind, const SynthArgs& a) {
  std::string s = fmt::format("pickplace synth {} --images {} --seed {}", kind, a.images, a.seed);
  if (!a.model.empty()) s += " --model " + a.model;
  if (!a.camera_file.empty()) s += " --camera " + a.camera_file;
  if (!a.cell_file.empty()) s += " --cell " + a.cell_file;
  if (a.residual_px != 0.0)
    s += fmt::format(" --residual-px {} --residual-period-px {}", a.residual_px,
                     a.residual_period_px);
  if (a.blur_px != 0.0) s += fmt::format(" --blur-px {}", a.blur_px);
  if (a.supersampling != 4) s += fmt::format(" --supersampling {}", a.supersampling);
  if (a.sharp) s += " --sharp";
  if (std::string(kind) == "scene") s += a.grid ? " --grid" : fmt::format(" --balls {}", a.balls);
  if (std::string(kind) == "gripper")
    s += fmt::format(" --color {} --min-visible {}", a.color, a.min_visible);
  return s;
}

// The files a dataset written before in `dir` owns (its manifest, the images it lists, its cell
// file), for --overwrite. Throws pickplace::Error when `dir` holds no readable manifest:
// --overwrite never removes files pickplace did not write.
std::vector<fs::path> OwnedFiles(const fs::path& dir) {
  const fs::path manifest = dir / datasets::kManifestName;
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) {
    throw Error(
        fmt::format("--overwrite '{}': the folder holds no {}, so it is not a dataset "
                    "pickplace wrote; choose another --out",
                    dir.string(), datasets::kManifestName));
  }
  datasets::Dataset old;
  try {
    old = datasets::ReadManifest(manifest);
  } catch (const Error& e) {
    throw Error(
        fmt::format("--overwrite '{}': the old manifest does not read ({}); remove the "
                    "folder by hand",
                    dir.string(), e.what()));
  }
  std::vector<fs::path> owned = {datasets::kManifestName, kCellFileName};
  for (const datasets::DatasetImage& image : old.images) owned.push_back(image.file);
  if (old.truth && !old.truth->cell_file.empty()) owned.push_back(old.truth->cell_file);
  return owned;
}

void Run(sim::SyntheticKind kind, const SynthArgs& a, const CommandContext& ctx) {
  // The folder first: a refusal costs nothing.
  std::error_code ec;
  const bool non_empty = fs::is_directory(a.out, ec) && !fs::is_empty(a.out, ec);
  if (non_empty && !a.overwrite) {
    throw Error(
        fmt::format("--out '{}': the folder is not empty (choose a new folder, or "
                    "--overwrite to replace a dataset written there before)",
                    a.out));
  }
  const std::vector<fs::path> stale = non_empty ? OwnedFiles(a.out) : std::vector<fs::path>{};
  if (a.images < 1 || a.images > kMaxImages) {
    throw Error(fmt::format("--images {}: must be 1 to {}", a.images, kMaxImages));
  }
  cell::WorkCell cell = cell::LoadWorkCell(a.cell_file);
  const int max_balls = cell.board.NumInnerCorners();
  if (kind == sim::SyntheticKind::kBallScene && !a.grid && (a.balls < 0 || a.balls > max_balls)) {
    throw Error(
        fmt::format("--balls {}: a scene holds 0 to {} balls (one per inner corner of "
                    "the {} board)",
                    a.balls, max_balls, cell.board.ToString()));
  }
  std::optional<camera::Camera> camera;
  if (!a.camera_file.empty()) {
    camera = camera::ReadCameraFile(a.camera_file);
  } else if (!a.model.empty()) {
    const camera::CameraModelType type = camera::ParseCameraModelType(a.model);
    if (type == cell.camera.type()) {
      camera = cell.camera;
    } else if (FindBuiltinConfig(BuiltinCameraFor(type))) {
      camera = camera::LoadCamera("", BuiltinCameraFor(type));
    } else {
      // No stored calibration of the lab lens in this model: fit it to the cell's camera.
      calib::CameraFitSummary fit;
      camera = calib::FitCameraModel(cell.camera, type, calib::CameraFitOptions(), &fit);
      if (!fit.IsUsable()) throw Error("--model " + a.model + ": " + fit.BriefReport());
      spdlog::info("twin lens: {}", fit.BriefReport());
    }
  }
  const camera::Camera& lens_camera = camera ? *camera : cell.camera;
  if (lens_camera.width() != cell.camera.width() || lens_camera.height() != cell.camera.height()) {
    spdlog::warn("twin lens is {}x{}, the cell's camera {}x{}", lens_camera.width(),
                 lens_camera.height(), cell.camera.width(), cell.camera.height());
  }
  const datasets::LensResidual residual = datasets::LensResidual::Centered(
      lens_camera.width(), lens_camera.height(), a.residual_px, a.residual_period_px);
  const sim::Twin twin(cell, motion::RobotModel::Load(a.robot_file),
                       datasets::TrueLens(lens_camera, residual));

  sim::SyntheticDatasetOptions options;
  options.kind = kind;
  options.images = a.images;
  options.seed = a.seed;
  options.generator = CommandLine(sim::ToString(kind), a);
  options.render = a.sharp ? sim::RenderOptions::Sharp() : sim::RenderOptions();
  options.render.supersampling = a.supersampling;
  if (a.blur_px > 0.0) options.render.blur_sigma_px = a.blur_px;
  options.balls.balls = a.balls;
  options.balls.grid = a.grid;
  options.gripper.color = a.color;
  options.gripper.min_visible_fraction = a.min_visible;
  std::string why;
  if (!options.IsValid(&why)) throw Error("synth: " + why);
  spdlog::info("synth {}: {} images into {}", sim::ToString(kind), a.images, a.out);
  OutputFolder folder(a.out, "--out", a.overwrite);
  const sim::SyntheticDatasetSummary summary =
      sim::WriteSyntheticDataset(twin, options, folder.staging());
  folder.Commit(stale);
  if (ctx.global->json) {
    PrintJson({{"out", a.out},
               {"kind", sim::ToString(kind)},
               {"images", summary.images},
               {"gripper_poses_missing", summary.gripper_poses_missing},
               {"render_time_s", summary.render_time_s},
               {"total_time_s", summary.total_time_s},
               {"rays", summary.rays},
               {"camera", std::string(twin.lens().camera().model_name())}});
    return;
  }
  fmt::print("{}: {}\n", a.out, summary.BriefReport());
}

}  // namespace

void RegisterSynthCommand(CLI::App& app, const CommandContext& ctx) {
  CLI::App* synth =
      app.add_subcommand("synth", "Synthetic datasets with exact truth from the digital twin");
  synth->require_subcommand(1);
  auto args = std::make_shared<SynthArgs>();

  CLI::App* calibration = synth->add_subcommand(
      "calibration",
      "A hand-held board in front of the fixed camera: near and far, tilted, "
      "in the image corners, sometimes hidden by the arm or cut by the border");
  AddCommon(calibration, args.get());
  calibration->add_option("--images", args->images, "Number of images")
      ->check(InRange(1, kMaxImages))
      ->capture_default_str();
  calibration->callback([args, ctx]() { Run(sim::SyntheticKind::kCalibration, *args, ctx); });

  CLI::App* scene = synth->add_subcommand(
      "scene", "Balls on and off the board seen by the fixed overhead camera, varied light");
  AddCommon(scene, args.get());
  scene->add_option("--images", args->images, "Number of images")
      ->check(InRange(1, kMaxImages))
      ->capture_default_str();
  scene
      ->add_option("--balls", args->balls,
                   "Balls per scene (at most one per inner corner of the board)")
      ->capture_default_str();
  scene->add_flag("--grid", args->grid, "A ball on every inner corner of the board");
  scene->callback([args, ctx]() { Run(sim::SyntheticKind::kBallScene, *args, ctx); });

  CLI::App* gripper = synth->add_subcommand(
      "gripper", "A ball held by the gripper at random arm poses (position from the kinematics)");
  AddCommon(gripper, args.get());
  gripper->add_option("--images", args->images, "Number of poses")
      ->check(InRange(1, kMaxImages))
      ->capture_default_str();
  gripper->add_option("--color", args->color, "Colour of the held ball")->capture_default_str();
  gripper
      ->add_option("--min-visible", args->min_visible,
                   "Least visible share of the held ball's silhouette; poses hiding more are "
                   "resampled")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  gripper->callback([args, ctx]() { Run(sim::SyntheticKind::kGripperSequence, *args, ctx); });
}

}  // namespace pickplace::app
