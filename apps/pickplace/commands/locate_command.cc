// `pickplace locate IMAGE --cell cell.yaml [--colors colors.yaml] [--json]`: each ball's colour
// and base-frame position, from the ball detector's silhouette centroids through the cell's
// camera, registration and radial correction (calib/localization.h). The ball's height is its
// radius: fixed by the colours file or the cell's ball_radius_mm for its colour, else measured.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "../commands.h"
#include "pickplace/calib/localization.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/core/image_file.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_classes.h"

namespace pickplace::app {
namespace {

struct LocateArgs {
  std::string image;
  std::string cell;
  std::string colors;
  bool no_silhouette = false;
  bool all = false;
};

void Run(const LocateArgs& a, const CommandContext& ctx) {
  const cell::WorkCell cell = cell::LoadWorkCell(a.cell);
  const cv::Mat image = ReadImage(a.image, ImageUse::kColour);
  if (image.cols != cell.camera.width() || image.rows != cell.camera.height()) {
    throw Error(fmt::format("{}: image is {}x{} but the cell's camera ({}) is for {}x{} images",
                            a.image, image.cols, image.rows,
                            a.cell.empty() ? "built-in lab cell" : a.cell, cell.camera.width(),
                            cell.camera.height()));
  }
  vision::BallDetector detector(vision::LoadColorClasses(a.colors));
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(cell);
  const vision::BallDetectionResult detected = detector.Detect(image, &region);
  calib::LocalizationOptions options;
  options.silhouette_correction = !a.no_silhouette;
  const calib::BallLocalizer localizer(cell, options);

  nlohmann::json balls = nlohmann::json::array();
  int located = 0;
  for (const vision::DetectedBall& b : detected.balls) {
    if (!a.all && b.region == vision::BallRegion::kOffBoard) continue;
    const std::string color = detector.classes().Name(b.color);
    // The radius for the height compensation: the colours file's fixed one (the detector
    // reports it), else the cell's for this colour, else the measured one, else the cell's
    // default.
    double radius_mm = cell.default_ball_radius_mm;
    if (b.radius_fixed) {
      radius_mm = b.radius_mm;
    } else if (cell.ball_radius_mm.count(color) != 0) {
      radius_mm = cell.ball_radius_mm.at(color);
    } else if (b.radius_mm > 0.0) {
      radius_mm = b.radius_mm;
    }
    const calib::BallLocation at = localizer.Locate(b.center_px, radius_mm);
    nlohmann::json j = {{"color", color},
                        {"pixel", {b.center_px.x(), b.center_px.y()}},
                        {"confidence", b.confidence},
                        {"region", std::string(vision::BallRegionName(b.region))},
                        {"radius_mm", radius_mm},
                        {"located", at.ok()}};
    if (at.ok()) {
      ++located;
      j["p_base_mm"] = {at.p_base.x(), at.p_base.y(), at.p_base.z()};
    } else {
      j["reason"] = at.reason;
    }
    balls.push_back(j);
    if (!ctx.global->json) {
      if (at.ok()) {
        fmt::print(
            "{:<8} base [{:8.2f}, {:8.2f}, {:7.2f}] mm  pixel [{:7.2f}, {:7.2f}]  conf "
            "{:.2f}\n",
            color, at.p_base.x(), at.p_base.y(), at.p_base.z(), b.center_px.x(), b.center_px.y(),
            b.confidence);
      } else {
        fmt::print("{:<8} not located: {}\n", color, at.reason);
      }
    }
  }
  spdlog::info("locate: {}; {} of {} balls located", detected.summary.BriefReport(), located,
               balls.size());
  if (ctx.global->json) PrintJson({{"image", a.image}, {"balls", balls}});
  if (located == 0) {
    NoResult(ctx,
             detected.balls.empty()
                 ? fmt::format("{}: no ball found ({})", a.image, detected.summary.BriefReport())
                 : fmt::format("{}: none of the {} balls found could be located{}", a.image,
                               detected.balls.size(),
                               a.all ? "" : " on the board (--all includes the others)"));
  }
}

}  // namespace

void RegisterLocateCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<LocateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "locate", "Detect the balls in an image and print their colour and base-frame position");
  cmd->add_option("image", args->image, "Image from the fixed camera")->required();
  cmd->add_option("--cell", args->cell,
                  "Work cell (from pickplace register; default: the built-in lab cell)");
  cmd->add_option("--colors", args->colors, "Colour classes (default: built in)");
  cmd->add_flag("--no-silhouette-correction", args->no_silhouette,
                "Use the silhouette centroid as the centre's projection");
  cmd->add_flag("--all", args->all, "Also balls off the board (sorted ones, in bins)");
  cmd->callback([args, ctx] { Run(*args, ctx); });
}

}  // namespace pickplace::app
