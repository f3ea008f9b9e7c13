// `pickplace report RUN_DIR_OR_FILE... --out report.html`: one self-contained HTML page with a
// section per input: calibrate's and register's reports, plan's trajectory CSV (with the robot's
// limits), sort and track summaries (formats in docs/REPORT.md). A folder contributes every report
// input directly in it.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../commands.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/report/html_report.h"
#include "pickplace/report/report_inputs.h"

namespace pickplace::app {
namespace {

struct ReportArgs {
  std::vector<std::string> inputs;
  std::string out;
  std::string robot;  // empty: the built-in robot
  report::ReportOptions options;
  bool no_images = false;
};

// A trajectory CSV carries no limits: they come from the robot the plan was made for.
void AddJointLimits(const motion::RobotModel& model, nlohmann::json* trajectory) {
  if (trajectory->contains("joints")) return;
  nlohmann::json joints = nlohmann::json::array();
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const motion::JointSpec& spec = model.joint(j);
    joints.push_back({{"name", spec.name},
                      {"min_deg", RadToDeg(spec.min)},
                      {"max_deg", RadToDeg(spec.max)},
                      {"max_velocity_deg_s", RadToDeg(spec.max_velocity)},
                      {"max_acceleration_deg_s2", RadToDeg(spec.max_acceleration)}});
  }
  (*trajectory)["joints"] = joints;
  (*trajectory)["robot"] = model.name();
}

void Run(ReportArgs a, const CommandContext& ctx) {
  a.options.embed_images = !a.no_images;
  std::string why;
  if (!a.options.IsValid(&why)) throw Error("report: " + why);
  std::vector<std::filesystem::path> paths(a.inputs.begin(), a.inputs.end());
  std::vector<std::string> skipped;
  std::vector<report::ReportDocument> documents = report::LoadReportInputs(paths, &skipped);
  for (const std::string& s : skipped) spdlog::info("report: skipped {}", s);
  std::optional<motion::RobotModel> model;
  for (report::ReportDocument& d : documents) {
    if (d.json.value("format", "") != report::kTrajectoryFormat) continue;
    if (!model) model = motion::RobotModel::Load(a.robot);
    AddJointLimits(*model, &d.json);
  }
  report::ReportSummary summary;
  const std::string html = report::BuildHtmlReport(documents, a.options, &summary);
  WriteFileAtomically(a.out, html);
  if (ctx.global->json) {
    PrintJson({{"out", a.out},
               {"bytes", summary.bytes},
               {"sections", summary.sections},
               {"notes", summary.notes},
               {"skipped", skipped}});
  } else {
    fmt::print("{}\nwrote {}\n", summary.BriefReport(), a.out);
  }
}

}  // namespace

void RegisterReportCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "One self-contained HTML page of a run's reports (calibration, registration, ...)");
  cmd->add_option("inputs", args->inputs,
                  "Run folders or files: calibrate/register --report JSON, plan --out CSV, sort "
                  "and track summaries")
      ->required();
  cmd->add_option("--out", args->out, "HTML file to write")->required();
  cmd->add_option("--title", args->options.title, "The page's heading")->capture_default_str();
  cmd->add_option("--robot", args->robot,
                  "Robot file for a trajectory's joint limits (default: the built-in rbe3001.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--image-width", args->options.image_max_width_px,
                  "Embedded photos are scaled down to this width [px]")
      ->capture_default_str();
  cmd->add_option("--max-photos", args->options.max_photos, "Photos per section at most")
      ->capture_default_str();
  cmd->add_flag("--no-images", args->no_images, "Embed no photos (the smallest page)");
  cmd->callback([args, ctx]() { Run(*args, ctx); });
}

}  // namespace pickplace::app
