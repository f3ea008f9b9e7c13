#include "pickplace/sim/synthetic_dataset.h"

#include <opencv2/imgcodecs.hpp>

#include <fmt/format.h>

#include "internal/hash_random.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::sim {
namespace {

constexpr const char* kCellFile = "cell.yaml";
// Streams of per-image seeds: scenes and sensor noise never share random numbers.
constexpr uint64_t kSceneStream = 0x5ce7e;
constexpr uint64_t kNoiseStream = 0x9015e;
constexpr int kMaxImages = 100000;

}  // namespace

const char* ToString(SyntheticKind kind) {
  switch (kind) {
    case SyntheticKind::kCalibration:
      return "calibration";
    case SyntheticKind::kBallScene:
      return "scene";
    case SyntheticKind::kGripperSequence:
      return "gripper";
  }
  return "unknown";
}

bool SyntheticDatasetOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (images < 1 || images > kMaxImages) {
    return fail(fmt::format("images must be in [1, {}], got {}", kMaxImages, images));
  }
  if (png_compression < 0 || png_compression > 9) {
    return fail(fmt::format("png_compression must be in [0, 9], got {}", png_compression));
  }
  std::string inner;
  if (!render.IsValid(&inner)) return fail("render: " + inner);
  switch (kind) {
    case SyntheticKind::kCalibration:
      if (!calibration.IsValid(&inner)) return fail("calibration: " + inner);
      break;
    case SyntheticKind::kBallScene:
      if (!balls.IsValid(&inner)) return fail("scene: " + inner);
      break;
    case SyntheticKind::kGripperSequence:
      if (!gripper.IsValid(&inner)) return fail("gripper: " + inner);
      break;
  }
  return true;
}

std::string SyntheticDatasetSummary::BriefReport() const {
  std::string s = fmt::format(
      "{} images in {:.2f} s (rendering {:.2f} s, {:.1f} ms per image), {:.2f} M rays, {} "
      "supersampled pixels per image",
      images, total_time_s, render_time_s, images > 0 ? 1e3 * render_time_s / images : 0.0,
      1e-6 * rays, images > 0 ? supersampled_pixels / images : 0);
  if (gripper_poses_missing > 0) {
    s += fmt::format(", {} gripper poses without a usable view", gripper_poses_missing);
  }
  return s;
}

SyntheticDatasetSummary WriteSyntheticDataset(const Twin& twin,
                                              const SyntheticDatasetOptions& options,
                                              const std::filesystem::path& dir) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("synthetic dataset options: " + why);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("{}: cannot create folder: {}", dir.string(), ec.message()));
  const Stopwatch total;
  SyntheticDatasetSummary summary;

  datasets::Dataset dataset;
  dataset.dir = dir;
  dataset.board = twin.cell().board;
  dataset.generator = options.generator;
  dataset.description =
      fmt::format("pickplace twin: {} dataset, seed {}", ToString(options.kind), options.seed);
  dataset.image_size = Eigen::Vector2i(twin.lens().width(), twin.lens().height());
  dataset.truth.emplace(twin.lens());
  dataset.truth->base_T_camera = twin.cell().base_T_camera;
  dataset.truth->base_T_board = twin.cell().base_T_board;
  dataset.truth->cell_file = kCellFile;
  const int digits = static_cast<int>(std::to_string(options.images - 1).size());

  for (int i = 0; i < options.images; ++i) {
    const uint64_t scene_seed = internal::Hash2(options.seed ^ kSceneStream, i);
    const uint64_t noise_seed = internal::Hash2(options.seed ^ kNoiseStream, i);
    std::optional<Scene> scene;
    switch (options.kind) {
      case SyntheticKind::kCalibration:
        scene = SampleCalibrationView(twin, options.calibration, scene_seed, i);
        break;
      case SyntheticKind::kBallScene:
        scene = SampleBallScene(twin, options.balls, scene_seed);
        break;
      case SyntheticKind::kGripperSequence:
        scene = SampleGripperScene(twin, options.gripper, scene_seed);
        break;
    }
    if (!scene) {
      ++summary.gripper_poses_missing;
      continue;
    }
    const SyntheticImage shot = twin.Render(*scene, options.render, noise_seed, options.truth);
    summary.render_time_s += shot.stats.time_s;
    summary.rays += shot.stats.rays;
    summary.supersampled_pixels += shot.stats.supersampled_pixels;
    const std::string file = fmt::format("{}_{:0{}}.png", ToString(options.kind), i, digits);
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", shot.image, png,
                      {cv::IMWRITE_PNG_COMPRESSION, options.png_compression})) {
      throw Error(fmt::format("{}: PNG encoding failed", (dir / file).string()));
    }
    WriteFileAtomically(dir / file, std::span<const unsigned char>(png));
    dataset.images.push_back({file, shot.truth});
    ++summary.images;
  }
  if (dataset.images.empty()) {
    throw Error(
        fmt::format("{}: no image could be made (every gripper pose hid the ball)", dir.string()));
  }
  cell::WriteWorkCellFile(dir / kCellFile, twin.cell());
  datasets::WriteManifest(dataset);
  summary.total_time_s = total.ElapsedSeconds();
  return summary;
}

}  // namespace pickplace::sim
