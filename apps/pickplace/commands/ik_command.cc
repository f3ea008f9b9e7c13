// `pickplace ik X Y Z`: joint angles (degrees) that put the tool at a position in the base frame
// (mm). Solutions within the joint limits first; `--all` also lists those outside the limits.
// No solution within the limits: the reason, and exit status 3.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../commands.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/robot_model.h"

namespace pickplace::app {
namespace {

using motion::JointVector;
using motion::kNumJoints;

struct IkCommandOptions {
  std::vector<double> target_mm;
  std::vector<double> current_deg = {0.0, 0.0, 0.0};
  std::string robot_file;  // empty: the built-in robot
  bool all = false;
};

Eigen::Vector3d FiniteVector(const std::vector<double>& v, const char* what) {
  for (double x : v) {
    if (!std::isfinite(x)) throw Error(fmt::format("ik: {} must be finite, got {}", what, x));
  }
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

std::vector<std::string> ViolatedJoints(const motion::RobotModel& model, unsigned violations) {
  std::vector<std::string> names;
  for (int i = 0; i < kNumJoints; ++i) {
    if (violations & (1u << i)) names.push_back(model.joint(i).name);
  }
  return names;
}

void RunIk(const IkCommandOptions& options, const CommandContext& ctx) {
  const motion::RobotModel model = motion::RobotModel::Load(options.robot_file);
  const Eigen::Vector3d target = FiniteVector(options.target_mm, "the target X Y Z [mm]");
  const Eigen::Vector3d current_deg = FiniteVector(options.current_deg, "--current [deg]");
  const JointVector q_current = current_deg.unaryExpr([](double d) { return DegToRad(d); });
  const motion::IkSummary ik = motion::SolveIk(model, target, q_current);
  if (ik.termination != motion::IkTermination::kSuccess) *ctx.exit_code = kExitNoResult;

  struct Row {
    Eigen::Vector3d q_deg;
    const motion::IkSolution* solution;
    double fk_error_mm;
  };
  std::vector<Row> rows;
  for (const motion::IkSolution& s : ik.Solutions()) {
    if (!s.within_limits() && !options.all) continue;
    rows.push_back({s.q.unaryExpr([](double r) { return RadToDeg(r); }), &s,
                    (motion::ToolPosition(model, s.q) - target).norm()});
  }

  if (ctx.global->json) {
    nlohmann::json solutions = nlohmann::json::array();
    for (const Row& row : rows) {
      solutions.push_back(
          {{"q_deg", {row.q_deg[0], row.q_deg[1], row.q_deg[2]}},
           {"base", motion::ToString(row.solution->base)},
           {"elbow", motion::ToString(row.solution->elbow)},
           {"within_limits", row.solution->within_limits()},
           {"violated_joints", ViolatedJoints(model, row.solution->limit_violations)},
           {"fk_error_mm", row.fk_error_mm}});
    }
    PrintJson({{"robot", model.name()},
               {"target_mm", options.target_mm},
               {"current_deg", options.current_deg},
               {"status", motion::ToString(ik.termination)},
               {"message", ik.message},
               {"base_angle_free", ik.base_angle_free},
               {"shoulder_angle_free", ik.shoulder_angle_free},
               {"solutions", solutions}});
    return;
  }
  fmt::print("robot        {} ({})\n", model.name(), model.source());
  fmt::print("target [mm]  {:9.3f} {:9.3f} {:9.3f}\n", target.x(), target.y(), target.z());
  if (ik.base_angle_free && ik.num_solutions > 0)
    fmt::print("on the base axis: base angle kept from --current\n");
  if (ik.shoulder_angle_free && ik.num_solutions > 0)
    fmt::print("at the shoulder: shoulder angle kept from --current\n");
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& row = rows[i];
    const std::vector<std::string> violated = ViolatedJoints(model, row.solution->limit_violations);
    fmt::print(
        "solution {}   q [deg] {:9.3f} {:9.3f} {:9.3f}   {:5} {:10}  {}  (fk error {:.1e} "
        "mm)\n",
        i + 1, row.q_deg[0], row.q_deg[1], row.q_deg[2], motion::ToString(row.solution->base),
        motion::ToString(row.solution->elbow),
        violated.empty() ? std::string("within limits")
                         : fmt::format("outside limits: {}", fmt::join(violated, ", ")),
        row.fk_error_mm);
  }
  if (ik.termination != motion::IkTermination::kSuccess) {
    fmt::print("no solution within the joint limits: {}\n", ik.message);
    if (!options.all && ik.num_solutions > 0) {
      fmt::print("(--all lists the {} solutions outside the limits)\n", ik.num_solutions);
    }
  }
}

}  // namespace

void RegisterIkCommand(CLI::App& app, const CommandContext& ctx) {
  auto options = std::make_shared<IkCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ik", "Inverse kinematics: joint angles (deg) that put the tool at X Y Z (mm, base frame)");
  cmd->add_option("target", options->target_mm, "Tool position x y z [mm] (negative values work)")
      ->expected(3)
      ->required();
  cmd->add_flag("--all", options->all, "Also list solutions outside the joint limits");
  cmd->add_option("--current", options->current_deg,
                  "Current joint angles [deg]: kept where an angle is free (on the base axis), "
                  "and the nearest solution is listed first")
      ->expected(kNumJoints)
      ->capture_default_str();
  cmd->add_option("--robot", options->robot_file,
                  "Robot description file (default: the built-in rbe3001.yaml)")
      ->check(CLI::ExistingFile);
  cmd->footer(
      "Exit status 3 when no solution lies within the joint limits (the reason is "
      "printed).\n");
  cmd->callback([options, ctx]() { RunIk(*options, ctx); });
}

}  // namespace pickplace::app
