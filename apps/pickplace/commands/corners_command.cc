// `pickplace corners DATASET|IMAGE... [--board 7x10@25mm] [--draw DIR]`: checkerboard corner
// detection alone, for checking images before a calibration.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "../cli_checks.h"
#include "../commands.h"
#include "corner_detector_args.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/image_file.h"
#include "pickplace/datasets/dataset.h"

namespace pickplace::app {
namespace {

// Overlay drawing: marker radius and label size [px], colours (BGR).
constexpr int kMarkerRadiusPx = 4;
constexpr double kLabelScale = 0.8;
const cv::Scalar kAbsoluteColour(0, 200, 0);
const cv::Scalar kRelativeColour(0, 160, 255);

struct CornersArgs {
  std::vector<std::string> inputs;
  std::string board;
  std::string draw;
  CornerDetectorArgs detector;
  int threads = 1;
};

// The overlay of one image's detection, as PNG bytes.
std::vector<unsigned char> Draw(const cv::Mat& image, const calib::CornerDetection& d,
                                const std::filesystem::path& out) {
  cv::Mat canvas = image.clone();
  const cv::Scalar colour = d.labels_absolute ? kAbsoluteColour : kRelativeColour;
  for (const calib::CornerObservation& c : d.corners) {
    const cv::Point p(static_cast<int>(std::lround(c.pixel.x())),
                      static_cast<int>(std::lround(c.pixel.y())));
    cv::circle(canvas, p, kMarkerRadiusPx, colour, 1, cv::LINE_AA);
    cv::putText(canvas, std::to_string(c.id), p + cv::Point(kMarkerRadiusPx, -kMarkerRadiusPx),
                cv::FONT_HERSHEY_PLAIN, kLabelScale, colour, 1, cv::LINE_AA);
  }
  if (!d.ok()) {
    cv::putText(canvas, d.reason, cv::Point(10, 20), cv::FONT_HERSHEY_PLAIN, 1.0,
                cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  }
  return EncodePng(canvas, out);
}

void Run(const CornersArgs& a, const CommandContext& ctx) {
  namespace fs = std::filesystem;
  std::optional<cell::Board> board;
  if (!a.board.empty()) board = cell::Board::Parse(a.board);
  // One folder (a dataset), or image files.
  std::vector<std::string> files;
  std::optional<datasets::Dataset> dataset;
  std::error_code ec;
  if (a.inputs.size() == 1 && fs::is_directory(a.inputs[0], ec)) {
    dataset = datasets::OpenDataset(a.inputs[0], board);
    board = dataset->board;
    for (const datasets::DatasetImage& im : dataset->images) files.push_back(im.file);
  } else {
    if (!board) throw Error("corners: image files need --board (e.g. --board 7x10@25mm)");
    files = a.inputs;
    // Named files must exist: a missing one is bad input, not a board that was not found.
    for (const std::string& f : files) {
      if (!fs::is_regular_file(f, ec)) {
        throw Error(
            fmt::format("{}: {}", f, fs::exists(f, ec) ? "not a regular file" : "file not found"));
      }
    }
  }
  if (!a.draw.empty() && !fs::is_directory(a.draw, ec)) {
    throw Error(fmt::format("--draw: '{}' is not a folder", a.draw));
  }
  const calib::CheckerboardDetectorOptions options = ToDetectorOptions(a.detector);
  const calib::CheckerboardDetector detector(*board, options);
  const int n = static_cast<int>(files.size());
  auto load = [&](int i, std::string* why) -> std::optional<cv::Mat> {
    if (dataset) return datasets::LoadImage(*dataset, i, why);
    return TryReadImage(files[i], ImageUse::kGeometry, why);
  };
  // The overlays are written together at the end, or not at all (DetectImages calls the
  // progress function one call at a time).
  OutputTransaction overlays;
  const calib::BatchDetection batch = calib::DetectImages(
      detector, n, load, a.threads, [&](int i, const calib::CornerDetection& d) {
        if (a.draw.empty()) return;
        std::string why;
        if (std::optional<cv::Mat> image = load(i, &why)) {
          const fs::path path =
              fs::path(a.draw) / (fs::path(files[i]).stem().string() + "_corners.png");
          overlays.Stage(path, Draw(*image, d, path));
        }
      });
  // Unreadable images: each named file must read; in a dataset folder at least one must.
  int unreadable = 0;
  for (int i = 0; i < n; ++i) {
    if (batch.load_errors[i].empty()) continue;
    if (!dataset) throw Error(fmt::format("{}: {}", files[i], batch.load_errors[i]));
    spdlog::warn("corners: {}: {}", files[i], batch.load_errors[i]);
    ++unreadable;
  }
  if (unreadable == n) {
    throw Error(
        fmt::format("{}: no readable image ({}: {})", a.inputs[0], files[0], batch.load_errors[0]));
  }
  nlohmann::json out = nlohmann::json::array();
  int found = 0;
  for (int i = 0; i < n; ++i) {
    const calib::CornerDetection& d = batch.detections[i];
    found += d.ok() ? 1 : 0;
    if (ctx.global->json) {
      nlohmann::json corners = nlohmann::json::array();
      for (const calib::CornerObservation& c : d.corners) {
        corners.push_back({{"id", c.id}, {"pixel", {c.pixel.x(), c.pixel.y()}}});
      }
      out.push_back({{"file", files[i]},
                     {"status", std::string(calib::DetectionStatusName(d.status))},
                     {"reason", d.reason},
                     {"labels_absolute", d.labels_absolute},
                     {"placements", d.num_placements},
                     {"grid", {d.grid_cols, d.grid_rows}},
                     {"candidates", d.num_candidates},
                     {"refinement_rejected", d.num_refinement_rejected},
                     {"detect_time_s", d.detect_time_s},
                     {"corners", corners}});
    } else if (d.ok()) {
      fmt::print("{}: {} corners, {} labels, grid {}x{}, {:.1f} ms\n", files[i], d.corners.size(),
                 d.labels_absolute ? "absolute"
                                   : fmt::format("relative ({} placements)", d.num_placements),
                 d.grid_cols, d.grid_rows, 1e3 * d.detect_time_s);
    } else {
      fmt::print("{}: no board ({}): {}\n", files[i], calib::DetectionStatusName(d.status),
                 d.reason);
    }
  }
  if (ctx.global->json) {
    PrintJson({{"board", board->ToString()}, {"images", out}});
  } else {
    fmt::print("board found in {} of {} images ({:.2f} s)\n", found, n, batch.wall_time_s);
  }
  overlays.Commit();
  if (found == 0) {
    NoResult(ctx, fmt::format("no {} board found in {} image{}", board->ToString(), n,
                              n == 1 ? "" : "s"));
  }
}

}  // namespace

void RegisterCornersCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<CornersArgs>();
  CLI::App* cmd = app.add_subcommand("corners", "Detect checkerboard corners (a debugging aid)");
  cmd->add_option("inputs", args->inputs, "A dataset folder, or image files (with --board)")
      ->required();
  cmd->add_option("--board", args->board, "Board as ROWSxCOLS@SIZEmm in squares, e.g. 7x10@25mm");
  cmd->add_option("--draw", args->draw, "Folder for overlay images (<name>_corners.png)");
  AddCornerDetectorOptions(cmd, &args->detector);
  cmd->add_option("--threads", args->threads, "Detection threads")
      ->check(InRange(1, kMaxThreads))
      ->capture_default_str();
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
