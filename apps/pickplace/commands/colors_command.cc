// `pickplace colors learn IMAGE... --labels LABELS.yaml --out colors.yaml [--board 7x10@25mm]`:
// colour classes learned from labelled example balls (vision/color_learning.h), written as a
// colours file that detect, locate and sort read. Each image is white-balanced as detect does it
// (the board's white squares when the board is found, else the brightest near-neutral pixels).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../commands.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/image_file.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/board_region.h"
#include "pickplace/vision/color_learning.h"

namespace pickplace::app {
namespace {

struct LearnArgs {
  std::vector<std::string> images;
  std::string labels;
  std::string out;
  std::string board = "7x10@25mm";
};

void RunLearn(const LearnArgs& a, const CommandContext& ctx) {
  Stopwatch watch;
  if (a.images.empty()) throw Error("colors learn: no images given (IMAGE... is empty)");
  const vision::BallLabels labels = vision::ReadBallLabelsFile(a.labels);
  const cell::Board board = cell::Board::Parse(a.board);
  const calib::CheckerboardDetector corners(board);
  vision::BallDetector balancer(vision::LoadColorClasses(""));
  std::vector<vision::ColorExample> examples;
  for (const std::string& path : a.images) {
    const vision::FrameLabels* frame = labels.FindFrame(path);
    if (frame == nullptr) {
      throw Error(fmt::format("{}: no frame in {} names this image", path, a.labels));
    }
    cv::Mat image = ReadImage(path, ImageUse::kColour);
    for (const vision::BallLabel& b : frame->balls) {
      if (b.center_px.x() > image.cols - 1 || b.center_px.y() > image.rows - 1) {
        throw Error(fmt::format(
            "{}: field '{}.center_px': ({}, {}) lies outside the {}x{} image {}", a.labels, b.entry,
            b.center_px.x(), b.center_px.y(), image.cols, image.rows, path));
      }
    }
    std::optional<vision::BoardRegion> region;
    std::string why;
    if (const calib::CornerDetection c = corners.Detect(image); c.ok()) {
      region = vision::BoardRegion::FromCorners(board, c, &why);
    } else {
      why = c.reason;
    }
    const vision::BallDetectionSummary wb =
        balancer.BalanceWhite(image, region ? &*region : nullptr);
    spdlog::info("colors learn: {}: {} balls, white from {} ({} samples){}", path,
                 frame->balls.size(), vision::WhiteSourceName(wb.white_source), wb.white_samples,
                 region ? "" : fmt::format("; board {} not found: {}", a.board, why));
    examples.push_back({std::move(image), wb.white_gains_bgr, frame->balls, path});
  }
  vision::ColorLearningSummary summary;
  const vision::ColorClasses classes =
      vision::LearnColorClasses(examples, vision::ColorLearningOptions{}, labels.colors, &summary);
  std::string header = fmt::format("# Learned by `pickplace colors learn` from {} image{} ({})\n",
                                   a.images.size(), a.images.size() == 1 ? "" : "s", a.labels);
  WriteFileAtomically(a.out, vision::ColorClassesYaml(classes, header));
  const double seconds = watch.ElapsedSeconds();
  if (ctx.global->json) {
    nlohmann::json shades = nlohmann::json::array();
    for (const vision::ColorClass& c : classes.classes()) {
      for (const vision::ColorShade& s : c.shades) {
        shades.push_back({{"color", c.name},
                          {"shade", s.name},
                          {"lch", {s.center.lightness, s.center.chroma, s.center.hue_deg}},
                          {"sigma", {s.sigma.lightness, s.sigma.chroma, s.sigma.hue_deg}},
                          {"samples", s.samples}});
      }
    }
    PrintJson({{"out", a.out}, {"shades", shades}, {"time_s", seconds}});
  } else {
    for (const vision::ColorClass& c : classes.classes()) {
      for (const vision::ColorShade& s : c.shades) {
        fmt::print(
            "{:<8} {:<10} L {:5.1f}  C {:5.1f}  h {:5.1f} deg  (sigma {:.1f}, {:.1f}, {:.1f})"
            "  {} px\n",
            c.name, s.name.empty() ? "-" : s.name, s.center.lightness, s.center.chroma,
            s.center.hue_deg, s.sigma.lightness, s.sigma.chroma, s.sigma.hue_deg, s.samples);
      }
    }
    fmt::print("wrote {} ({}, {:.3f} s)\n", a.out, summary.BriefReport(), seconds);
  }
}

}  // namespace

void RegisterColorsCommand(CLI::App& app, const CommandContext& ctx) {
  CLI::App* cmd = app.add_subcommand("colors", "Colour classes: learn them from example balls");
  cmd->require_subcommand(1);
  auto args = std::make_shared<LearnArgs>();
  CLI::App* learn = cmd->add_subcommand(
      "learn", "Learn colour classes from labelled balls and write a colours file");
  learn->add_option("images", args->images, "Images whose balls the labels file names");
  learn
      ->add_option("--labels", args->labels,
                   "Labels: each ball's colour and centre pixel (the real-balls truth.yaml "
                   "format)")
      ->required();
  learn->add_option("--out", args->out, "Colours file to write")->required();
  learn->add_option("--board", args->board, "Board whose white squares give the white balance")
      ->capture_default_str();
  learn->callback([args, ctx]() { RunLearn(*args, ctx); });
}

}  // namespace pickplace::app
