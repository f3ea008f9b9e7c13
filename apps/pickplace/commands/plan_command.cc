// `pickplace plan --from Q1,Q2,Q3 --to X,Y,Z | q:Q1,Q2,Q3`: a collision-free, time-scaled joint
// trajectory in the work cell (the built-in lab cell unless --cell), sampled at the driver's rate
// into a CSV of t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3 [s, deg, deg/s, deg/s^2]. No path (start or
// goal in collision, outside the limits, unreachable, nothing within the budget): the reason, and
// exit status 3. With --execute the trajectory is run on the arm --arm names (arm_connection.h)
// and how it was followed is printed; a refusal or a fault exits 3.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/collision_world.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/motion_plan.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/motion/trajectory.h"
#include "pickplace/motion/trajectory_generation.h"

namespace pickplace::app {
namespace {

using motion::JointVector;
using motion::kNumJoints;

// The protocol notes stream short setpoints, a round trip (<= 2 ms) plus the documented 3 ms
// wait apart: 5 ms, 200 Hz.
constexpr double kDefaultRateHz = 200.0;
constexpr double kDefaultBudgetMs = 50.0;
// Sampling rates accepted [Hz]: at least a row a second (the CSV starts at t = 0 and ends at the
// goal), at most one every 0.1 ms.
constexpr double kMinRateHz = 1.0;
constexpr double kMaxRateHz = 10000.0;
// Longest budget accepted [ms]: a plan that needs more than a minute is not what this is for.
constexpr double kMaxBudgetMs = 60000.0;

struct PlanCommandOptions {
  std::string from;  // "q1,q2,q3" [deg]
  std::string to;
  std::string planner = "both";
  std::string interpolation = "cubic";
  std::string cell_file;   // empty: the built-in lab cell
  std::string robot_file;  // empty: the built-in robot
  std::string out;         // CSV path; empty: none
  double budget_ms = kDefaultBudgetMs;
  double rate_hz = kDefaultRateHz;
  bool execute = false;     // run the trajectory on the arm
  std::string arm = "sim";  // which arm (--arm)
};

JointVector DegVector(const std::vector<double>& v, const std::string& what) {
  if (v.size() != static_cast<size_t>(kNumJoints)) {
    throw Error(fmt::format("plan: {} needs {} values, got {}", what, kNumJoints, v.size()));
  }
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i) {
    if (!std::isfinite(v[i]))
      throw Error(fmt::format("plan: {} must be finite, got {}", what, v[i]));
    q[i] = DegToRad(v[i]);
  }
  return q;
}

// "1.5,-2,3" as three finite numbers; throws naming `what` and the text otherwise.
std::vector<double> ParseTriple(const std::string& text, const std::string& what) {
  std::vector<double> values;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t comma = text.find(',', pos);
    const std::string item =
        text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(value)) {
      throw Error(fmt::format("plan: {} '{}': '{}' is not a number", what, text, item));
    }
    values.push_back(value);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (values.size() != static_cast<size_t>(kNumJoints)) {
    throw Error(fmt::format("plan: {} '{}' needs 3 comma-separated values, got {}", what, text,
                            values.size()));
  }
  return values;
}

nlohmann::json DegJson(const JointVector& q) {
  return {RadToDeg(q[0]), RadToDeg(q[1]), RadToDeg(q[2])};
}

motion::TrajectoryProfile ParseInterpolation(const std::string& name) {
  for (motion::TrajectoryProfile i :
       {motion::TrajectoryProfile::kCubic, motion::TrajectoryProfile::kCubicSpline,
        motion::TrajectoryProfile::kQuintic}) {
    if (name == motion::ToString(i)) return i;
  }
  throw Error(fmt::format("plan: --interpolation '{}' is not one of cubic, spline, quintic", name));
}

// The samples as CSV rows; no motion (start = goal) is the one row of the resting arm at q_end.
std::string TrajectoryCsv(const motion::JointTrajectory& trajectory, const JointVector& q_end,
                          double rate_hz, int* rows) {
  std::string csv = "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3\n";
  motion::TrajectorySampler sampler(trajectory, rate_hz);
  motion::TrajectorySample s;
  s.q = q_end;
  const bool resting = trajectory.empty();
  *rows = 0;
  while (resting ? *rows == 0 : sampler.Next(&s)) {
    fmt::format_to(std::back_inserter(csv), "{:.6f}", s.t);
    for (const JointVector* v : {&s.q, &s.qd, &s.qdd}) {
      for (int j = 0; j < kNumJoints; ++j) {
        fmt::format_to(std::back_inserter(csv), ",{:.6f}", RadToDeg((*v)[j]));
      }
    }
    csv += '\n';
    ++*rows;
  }
  return csv;
}

void RunPlan(const PlanCommandOptions& o, const CommandContext& ctx) {
  const std::optional<motion::PlannerKind> kind = motion::PlannerKindFromString(o.planner);
  if (!kind)
    throw Error(fmt::format("plan: --planner '{}' is not one of ompl, nlopt, both", o.planner));
  if (!(o.budget_ms > 0.0 && o.budget_ms <= kMaxBudgetMs)) {
    throw Error(
        fmt::format("plan: --budget-ms must be in (0, {}], got {}", kMaxBudgetMs, o.budget_ms));
  }
  if (!(o.rate_hz >= kMinRateHz && o.rate_hz <= kMaxRateHz)) {
    throw Error(fmt::format("plan: --rate must be in [{}, {}] Hz, got {}", kMinRateHz, kMaxRateHz,
                            o.rate_hz));
  }
  motion::TrajectoryOptions trajectory_options;
  trajectory_options.profile = ParseInterpolation(o.interpolation);

  const motion::RobotModel model = motion::RobotModel::Load(o.robot_file);
  const cell::WorkCell cell = cell::LoadWorkCell(o.cell_file);
  const auto checker =
      std::make_shared<motion::CollisionChecker>(model, motion::MakeCollisionWorld(cell));
  const std::vector<double> from_deg = ParseTriple(o.from, "--from");
  const JointVector q_from = DegVector(from_deg, "--from [deg]");

  // The goal: joint angles, or every IK solution within the limits for a tool position.
  motion::PlanningRequest request;
  request.start = q_from;
  std::string goal_text;
  nlohmann::json to_json;
  motion::PositionGoals goals;
  if (o.to.rfind("q:", 0) == 0) {
    const JointVector q_to = DegVector(ParseTriple(o.to.substr(2), "--to q:"), "--to q:");
    request.goals = {q_to};
    goal_text = fmt::format("q ({:.2f}, {:.2f}, {:.2f}) deg", RadToDeg(q_to[0]), RadToDeg(q_to[1]),
                            RadToDeg(q_to[2]));
    to_json = {{"q_deg", DegJson(q_to)}};
  } else {
    const std::vector<double> p = ParseTriple(o.to, "--to");
    const Eigen::Vector3d p_base(p[0], p[1], p[2]);
    goals = motion::GoalsForPosition(model, p_base, q_from);
    request.goals = goals.goals;
    goal_text = fmt::format("tool at ({:.1f}, {:.1f}, {:.1f}) mm", p[0], p[1], p[2]);
    to_json = {{"position_mm", p}};
  }

  motion::MotionSummary motion;
  if (goals.termination != motion::PlanTermination::kSuccess) {
    motion.termination = motion::MotionTermination::kPlanningFailed;
    motion.plan.termination = goals.termination;
    motion.plan.message = goals.message;
    motion.message = goals.message;
  } else {
    std::unique_ptr<motion::Planner> planner = motion::MakePlanner(*kind);
    planner->Setup(checker);
    motion = motion::PlanMotion(*planner, *checker, request, trajectory_options,
                                motion::Deadline(o.budget_ms * 1e-3));
  }
  const motion::PlanSummary& plan = motion.plan;

  if (!motion.ok()) {
    *ctx.exit_code = kExitNoResult;
    const std::string reason = motion.termination == motion::MotionTermination::kPlanningFailed
                                   ? motion::ToString(plan.termination)
                                   : motion::ToString(motion.termination);
    if (ctx.global->json) {
      PrintJson({{"status", reason},
                 {"message", motion.message},
                 {"from_deg", from_deg},
                 {"to", to_json},
                 {"planner", plan.planner}});
    } else {
      fmt::print("no path from ({:.2f}, {:.2f}, {:.2f}) deg to {}: {}: {}\n", from_deg[0],
                 from_deg[1], from_deg[2], goal_text, reason, motion.message);
    }
    return;
  }

  const motion::JointTrajectory& trajectory = motion.trajectory;
  const JointVector q_end = trajectory.empty() ? plan.path.back() : trajectory.End();
  int rows = 0;
  const std::string csv = TrajectoryCsv(trajectory, q_end, o.rate_hz, &rows);
  if (!o.out.empty()) WriteFileAtomically(o.out, csv);
  const motion::TrajectoryPeaks peaks = trajectory.Peaks();
  const Eigen::Vector3d p_end = motion::ToolPosition(model, q_end);
  std::optional<driver::ExecutionSummary> execution;
  if (o.execute && !trajectory.empty()) {
    ArmLink arm = ConnectArm(o.arm, model, cell, q_from);
    execution = arm.driver->Execute(trajectory, *checker);
    CheckExecution(*execution, "plan --execute", ctx);
  }

  if (ctx.global->json) {
    nlohmann::json waypoints = nlohmann::json::array();
    for (const JointVector& q : plan.path) waypoints.push_back(DegJson(q));
    PrintJson({{"status", "success"},
               {"planner", plan.planner},
               {"stage", plan.StageName()},
               {"message", plan.message},
               {"from_deg", from_deg},
               {"to", to_json},
               {"goal_deg", DegJson(q_end)},
               {"tool_end_mm", {p_end.x(), p_end.y(), p_end.z()}},
               {"path_interpolation", motion::ToString(plan.curve)},
               {"waypoints_deg", waypoints},
               {"path_length_rad", plan.length},
               {"interpolation", o.interpolation},
               {"duration_s", trajectory.duration()},
               {"stops_added", motion.stops_added},
               {"peak_velocity_deg_s", DegJson(peaks.velocity)},
               {"peak_acceleration_deg_s2", DegJson(peaks.acceleration)},
               {"plan_time_ms", plan.total_time_s * 1e3},
               {"timing_time_ms", motion.timing_time_s * 1e3},
               {"rate_hz", o.rate_hz},
               {"samples", rows},
               {"out", o.out},
               {"execution", execution ? ExecutionJson(*execution, model) : nlohmann::json()}});
    return;
  }
  fmt::print("robot        {} in cell {}\n", model.name(),
             o.cell_file.empty() ? "lab_cell.yaml (built in)" : o.cell_file);
  fmt::print("plan         {}\n", plan.BriefReport());
  for (size_t i = 0; i < plan.path.size(); ++i) {
    fmt::print("  waypoint {}  q [deg] {:9.3f} {:9.3f} {:9.3f}\n", i, RadToDeg(plan.path[i][0]),
               RadToDeg(plan.path[i][1]), RadToDeg(plan.path[i][2]));
  }
  fmt::print("trajectory   {} ({}), {:.3f} s, {} samples at {:g} Hz{}\n", o.interpolation,
             motion::ToString(plan.curve), trajectory.duration(), rows, o.rate_hz,
             motion.stops_added > 0 ? fmt::format(", {} stops added", motion.stops_added) : "");
  fmt::print(
      "peaks        velocity {:.1f} {:.1f} {:.1f} deg/s, acceleration {:.1f} {:.1f} {:.1f} "
      "deg/s^2\n",
      RadToDeg(peaks.velocity[0]), RadToDeg(peaks.velocity[1]), RadToDeg(peaks.velocity[2]),
      RadToDeg(peaks.acceleration[0]), RadToDeg(peaks.acceleration[1]),
      RadToDeg(peaks.acceleration[2]));
  fmt::print("tool at end  {:.2f} {:.2f} {:.2f} mm\n", p_end.x(), p_end.y(), p_end.z());
  if (!o.out.empty()) fmt::print("wrote        {} ({} rows)\n", o.out, rows);
  if (execution) PrintExecution(*execution, model);
  if (o.execute && trajectory.empty()) fmt::print("execution    nothing to run: at the goal\n");
}

}  // namespace

void RegisterPlanCommand(CLI::App& app, const CommandContext& ctx) {
  auto o = std::make_shared<PlanCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plan", "Collision-free joint trajectory in the work cell, sampled to a CSV");
  cmd->add_option("--from", o->from, "Start joint angles q1,q2,q3 [deg]")->required();
  cmd->add_option("--to", o->to,
                  "Goal: tool position x,y,z [mm, base frame], or joint angles q:q1,q2,q3 [deg]")
      ->required();
  cmd->add_option("--planner", o->planner,
                  "ompl (RRTConnect + simplification), nlopt (trajectory optimisation) or both "
                  "(OMPL, then NLopt smoothing)")
      ->capture_default_str();
  cmd->add_option("--interpolation", o->interpolation,
                  "Timing through linear paths: cubic, spline (C2) or quintic")
      ->capture_default_str();
  cmd->add_option("--budget-ms", o->budget_ms, "Planning time budget [ms]")->capture_default_str();
  cmd->add_option("--rate", o->rate_hz, "Sampling rate of the CSV [Hz]")->capture_default_str();
  cmd->add_option("--out", o->out,
                  "CSV file: t,q1..q3,qd1..qd3,qdd1..qdd3 [s, deg, deg/s, deg/s^2]");
  cmd->add_option("--cell", o->cell_file, "Work-cell file (default: the built-in lab_cell.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--robot", o->robot_file, "Robot file (default: the built-in rbe3001.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--execute", o->execute,
                "Run the trajectory on the arm and print how it was followed");
  cmd->add_option("--arm", o->arm, kArmFlagHelp)->capture_default_str();
  cmd->footer(
      "Exit status 3 when there is no path, or the execution is refused or faults (the reason is "
      "printed).\n");
  cmd->callback([o, ctx]() { RunPlan(*o, ctx); });
}

}  // namespace pickplace::app
