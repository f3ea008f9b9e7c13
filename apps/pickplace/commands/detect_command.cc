// `pickplace detect IMAGE [--colors colors.yaml] [--cell cell.yaml | --board 7x10@25mm]
//  [--overlay out.png] [--mask out.png] [--json]`: coloured balls in one camera image, each with
// its colour (`unknown` when no class is close), pixel centre, radius (in mm too when the board
// or the cell gives the scale), confidence and whether it lies on the board (`unknown` when the
// board is not found: the reason goes to stderr).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "../commands.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/image_file.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::app {
namespace {

struct DetectArgs {
  std::string image;
  std::string colors;
  std::string cell;
  std::string board = "7x10@25mm";
  std::string overlay;
  std::string mask;
  bool no_white_balance = false;
};

std::optional<vision::BoardRegion> FindRegion(const DetectArgs& a, const cv::Mat& image) {
  if (!a.cell.empty()) {
    const cell::WorkCell cell = cell::ReadWorkCellFile(a.cell);
    if (cell.camera.width() != image.cols || cell.camera.height() != image.rows) {
      throw Error(fmt::format("{}: field 'camera': the camera is {}x{} px but {} is {}x{}", a.cell,
                              cell.camera.width(), cell.camera.height(), a.image, image.cols,
                              image.rows));
    }
    return vision::BoardRegion::FromWorkCell(cell);
  }
  const cell::Board board = cell::Board::Parse(a.board);
  const calib::CornerDetection corners = calib::CheckerboardDetector(board).Detect(image);
  std::string why = corners.reason;
  if (corners.ok()) {
    if (std::optional<vision::BoardRegion> region =
            vision::BoardRegion::FromCorners(board, corners, &why)) {
      spdlog::debug("detect: board region from {} corners", corners.corners.size());
      return region;
    }
  }
  spdlog::warn(
      "detect: board {} not found ({}): region unknown for every ball, no size in mm; white "
      "balance from the brightest neutral pixels (--board names another board, --cell a work "
      "cell)",
      a.board, why);
  return std::nullopt;
}

void Run(const DetectArgs& a, const CommandContext& ctx) {
  // The outputs first: a name that cannot be written is refused before any work.
  if (!a.overlay.empty()) OutputTransaction::CheckTarget(a.overlay, "--overlay");
  if (!a.mask.empty()) OutputTransaction::CheckTarget(a.mask, "--mask");
  if (!a.overlay.empty() && a.overlay == a.mask) {
    throw Error(fmt::format("--overlay and --mask name the same file '{}'", a.overlay));
  }
  const vision::ColorClasses classes = vision::LoadColorClasses(a.colors);
  const cv::Mat image = ReadImage(a.image, ImageUse::kColour);
  const std::optional<vision::BoardRegion> region = FindRegion(a, image);
  vision::BallDetectorOptions options;
  options.white_balance = !a.no_white_balance;
  vision::BallDetector detector(classes, options);
  const vision::BallDetectionResult result = detector.Detect(image, region ? &*region : nullptr);
  spdlog::info("detect: {}", result.summary.BriefReport());

  OutputTransaction out;
  if (!a.overlay.empty()) {
    out.Stage(a.overlay, EncodePng(vision::DrawBallOverlay(image, result, classes), a.overlay));
  }
  if (!a.mask.empty()) {
    cv::Mat mask;
    cv::compare(detector.ClassifyPixels(image), cv::Scalar(0), mask, cv::CMP_GT);
    out.Stage(a.mask, EncodePng(mask, a.mask));
  }
  out.Commit();
  if (ctx.global->json) {
    nlohmann::json out = nlohmann::json::array();
    for (const vision::DetectedBall& b : result.balls) {
      nlohmann::json j = {{"color", classes.Name(b.color)},
                          {"center_px", {b.center_px.x(), b.center_px.y()}},
                          {"radius_px", b.radius_px},
                          {"confidence", b.confidence},
                          {"region", std::string(vision::BallRegionName(b.region))},
                          {"lch", {b.lch.lightness, b.lch.chroma, b.lch.hue_deg}},
                          {"color_distance", b.color_distance},
                          {"outline_fraction", b.outline_fraction},
                          {"edge_fraction", b.edge_fraction},
                          {"split", b.split}};
      if (b.radius_mm > 0.0) {
        j["radius_mm"] = b.radius_mm;
        j["radius_fixed"] = b.radius_fixed;
      }
      if (b.color >= 0 && b.shade >= 0 && !classes[b.color].shades[b.shade].name.empty()) {
        j["shade"] = classes[b.color].shades[b.shade].name;
      }
      out.push_back(j);
    }
    PrintJson(out);
  } else {
    for (const vision::DetectedBall& b : result.balls) {
      const std::string mm = b.radius_mm > 0.0 ? fmt::format(" ({:4.1f} mm)", b.radius_mm) : "";
      fmt::print("{:<8} ({:8.2f}, {:8.2f})  r {:5.1f} px{}  confidence {:.2f}  {}\n",
                 classes.Name(b.color), b.center_px.x(), b.center_px.y(), b.radius_px, mm,
                 b.confidence, vision::BallRegionName(b.region));
    }
  }
  if (result.balls.empty()) {
    NoResult(ctx, fmt::format("{}: no ball found ({})", a.image, result.summary.BriefReport()));
  }
}

}  // namespace

void RegisterDetectCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<DetectArgs>();
  CLI::App* cmd = app.add_subcommand("detect", "Detect coloured balls in a camera image");
  cmd->add_option("image", args->image, "Colour image (8-bit BGR/BGRA)")->required();
  cmd->add_option("--colors", args->colors, "Colour classes file (default: built-in colors.yaml)");
  cmd->add_option("--cell", args->cell,
                  "Work-cell file: the board region from its camera and poses (else the board is "
                  "detected in the image)");
  cmd->add_option("--board", args->board, "Board to detect when no --cell is given")
      ->capture_default_str();
  cmd->add_option("--overlay", args->overlay, "Write an overlay image (PNG)");
  cmd->add_option("--mask", args->mask, "Write the binary colour mask (PNG)");
  cmd->add_flag("--no-white-balance", args->no_white_balance,
                "Judge colours on the raw pixel values");
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
