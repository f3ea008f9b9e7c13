// `pickplace tictactoe`: a game of tic-tac-toe against a person on the work cell's grid (the cell
// file's tictactoe section). The robot reads the board from photos, says what the person did
// wrong and waits for a legal position, and answers each move perfectly with a piece from its
// supply. On the twin (the default) a scripted opponent plays the person's side (--opponent
// random|perfect|moves:FILE), its hand putting pieces on the board through the simulated arm;
// with --camera and --arm naming real devices the person plays for real and the robot waits for
// their moves photo by photo. Progress on stderr, a summary JSON (--summary), the photos with
// their overlays (--frames), written together at the end.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "../commands.h"
#include "arm_connection.h"
#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/version.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/tasks/tictactoe_opponent.h"
#include "pickplace/tasks/tictactoe_player.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::app {
namespace {

namespace fs = std::filesystem;

// The twin's hand takes the piece nearest where it reaches, within this distance [mm].
constexpr double kHandReachMm = 15.0;
// A twin ball this close to resting on the board's face is on the board [mm].
constexpr double kRestingToleranceMm = 1.0;

struct TicTacToeArgs {
  std::string camera = "sim";
  std::string arm = "sim";
  std::string cell_file;
  std::string camera_model;
  std::string colors_file;
  std::string robot_file;
  std::string first = "person";
  std::string opponent = "random";
  uint64_t seed = 1;
  std::string summary;
  std::string frames;
};

const char* Who(tasks::Mark m) { return m == tasks::Mark::kRobot ? "robot" : "person"; }

// The position the twin's balls hold on the grid, as tasks::ToString writes one ('?' for a cell
// with several pieces or another colour).
std::string TwinPosition(const std::vector<sim::Ball>& balls, const cell::WorkCell& cell) {
  const cell::TicTacToeLayout& t = *cell.tictactoe;
  std::array<std::vector<std::string>, tasks::kCells> on;
  for (const sim::Ball& b : balls) {
    const Eigen::Vector3d p_board = cell.base_T_board.inverse() * b.p_base;
    const int c = t.CellAt(cell.board, p_board.head<2>());
    if (c >= 0 && std::abs(-p_board.z() - b.radius_mm) < kRestingToleranceMm) {
      on[c].push_back(b.color);
    }
  }
  std::string out;
  for (int c = 0; c < tasks::kCells; ++c) {
    if (c > 0 && c % 3 == 0) out += '/';
    out += on[c].empty()                ? '.'
           : on[c].size() > 1           ? '?'
           : on[c][0] == t.person_color ? 'P'
           : on[c][0] == t.robot_color  ? 'R'
                                        : '?';
  }
  return out;
}

// What the person's hand does, done to the simulated arm's balls; false when it finds no piece.
bool CarryOut(sim::SimulatedArm& arm, const tasks::HandAction& a) {
  if (a.kind == tasks::HandActionKind::kPut) {
    arm.AddBall({a.color, a.radius_mm, a.to_base});
    return true;
  }
  int best = -1;
  double best_d = kHandReachMm;
  for (int i = 0; i < static_cast<int>(arm.balls().size()); ++i) {
    const double d = (arm.balls()[i].p_base - a.from_base).norm();
    if (i != arm.held_ball() && d < best_d) {
      best_d = d;
      best = i;
    }
  }
  if (best < 0) return false;
  arm.MoveBall(best, a.to_base);
  return true;
}

nlohmann::json SummaryJson(const tasks::TicTacToeSummary& s, const TicTacToeArgs& a,
                           const std::string& opponent, const std::vector<nlohmann::json>& hand,
                           const std::optional<std::string>& twin_position,
                           const std::vector<nlohmann::json>& frames) {
  nlohmann::json moves = nlohmann::json::array();
  for (size_t i = 0; i < s.moves.size(); ++i) {
    const tasks::GameMove& m = s.moves[i];
    moves.push_back({{"number", i + 1},
                     {"who", Who(m.who)},
                     {"cell", m.cell},
                     {"photo", m.photo},
                     {"t_s", m.t_s},
                     {"attempts", m.attempts}});
  }
  nlohmann::json noticed = nlohmann::json::array();
  for (const tasks::GameNotice& n : s.notices) {
    noticed.push_back({{"problem", tasks::ToString(n.verdict)},
                       {"cell", n.cell >= 0 ? nlohmann::json(n.cell) : nlohmann::json(nullptr)},
                       {"message", n.message},
                       {"photo", n.photo},
                       {"t_s", n.t_s},
                       {"resolved_photo", n.resolved_photo >= 0 ? nlohmann::json(n.resolved_photo)
                                                                : nlohmann::json(nullptr)}});
  }
  nlohmann::json out = {
      {"format", "pickplace-tictactoe-summary"},
      {"version", 1},
      {"pickplace_version", std::string(kVersion)},
      {"backend", a.camera == "sim" && a.arm == "sim" ? "twin" : a.camera + " / " + a.arm},
      {"camera", a.camera_model.empty() ? "the cell's" : a.camera_model},
      {"cell", a.cell_file.empty() ? "<builtin>/lab_cell.yaml" : a.cell_file},
      {"first", a.first},
      {"opponent", opponent},
      {"seed", a.seed},
      {"termination", tasks::ToString(s.termination)},
      {"message", s.message},
      {"result", s.Result()},
      {"final_position", tasks::ToString(s.position)},
      {"moves", moves},
      {"noticed", noticed},
      {"hand", hand},
      {"totals",
       {{"moves", s.moves.size()},
        {"noticed", s.notices.size()},
        {"photos", s.photos},
        {"duration_s", s.arm_time_s},
        {"motion_s", s.motion_time_s},
        {"planning_s", s.planning_time_s},
        {"wall_s", s.wall_time_s}}},
      {"frames", frames}};
  if (twin_position) out["twin_final_position"] = *twin_position;
  return out;
}

void Run(const TicTacToeArgs& a, const CommandContext& ctx, bool opponent_given) {
  const motion::RobotModel model = motion::RobotModel::Load(a.robot_file);
  cell::WorkCell cell = cell::LoadWorkCell(a.cell_file);
  if (!a.camera_model.empty()) cell.camera = camera::ReadCameraFile(a.camera_model);
  if (!cell.tictactoe) {
    throw Error(fmt::format("{}: no tictactoe section (the grid and the robot's supply squares)",
                            a.cell_file.empty() ? "<builtin>/lab_cell.yaml" : a.cell_file));
  }
  const vision::ColorClasses colors = vision::LoadColorClasses(a.colors_file);
  if (a.first != "person" && a.first != "robot") {
    throw Error(fmt::format("--first {}: expected person or robot", a.first));
  }
  if (!a.frames.empty() && !fs::is_directory(a.frames)) {
    throw Error(fmt::format("--frames {}: not a folder", a.frames));
  }
  const bool twin_camera = a.camera == "sim";
  if (twin_camera && a.arm != "sim") {
    throw Error(fmt::format(
        "--camera sim --arm {}: the twin's opponent puts its pieces down through the simulated arm "
        "in this process (--arm sim); with another arm the person plays for real (a real camera)",
        a.arm));
  }
  if (!twin_camera && opponent_given) {
    throw Error(
        fmt::format("--opponent {}: the scripted opponent plays on the twin only "
                    "(--camera sim); with a real camera the person plays",
                    a.opponent));
  }
  tasks::TicTacToeOptions options;
  options.first = a.first == "robot" ? tasks::Mark::kRobot : tasks::Mark::kPerson;
  tasks::TicTacToePlayer player(cell, model, colors, options);
  player.CheckSetup();
  std::unique_ptr<tasks::Opponent> opponent;
  if (twin_camera) {
    opponent = tasks::MakeOpponent(a.opponent, cell, a.seed);
  }

  // The twin renders the lab cell as it truly is, with the robot's pieces in the supply squares
  // the user's cell names; the models the game uses are the user's.
  std::optional<sim::Twin> twin;
  std::optional<sim::Scene> scene;
  std::vector<sim::Ball> balls;
  if (twin_camera || a.arm == "sim") {
    twin.emplace(cell::LoadWorkCell(""), model);
    scene = twin->EmptyScene();
    scene->arm.reset();
    const std::string& robot = cell.tictactoe->robot_color;
    const double r = cell.BallRadius(robot);
    for (int s = 0; s < static_cast<int>(cell.tictactoe->supply_squares.size()); ++s) {
      scene->balls.push_back({robot, r, player.SupplyPoint(s, r)});
    }
  }
  ArmLink arm =
      ConnectArm(a.arm, model, twin ? twin->cell() : cell, options.pick_place.camera_clear_q,
                 driver::DriverOptions(), scene ? scene->balls : std::vector<sim::Ball>{});
  std::unique_ptr<vision::FrameSource> camera;
  if (twin_camera) {
    camera =
        std::make_unique<sim::TwinCamera>(*twin, *scene, sim::TwinCamera::Watching(arm.sim.get()));
  } else {
    camera = vision::OpenFrameSource(a.camera);
  }

  OutputTransaction out;
  std::vector<nlohmann::json> frames;
  std::vector<nlohmann::json> hand;
  int photos = 0;
  tasks::TicTacToeHooks hooks;
  hooks.progress = [](const std::string& line) { fmt::print(stderr, "tictactoe: {}\n", line); };
  hooks.photo = [&](const vision::Frame& frame, const vision::BallDetectionResult& detected) {
    ++photos;
    if (a.frames.empty()) return;
    const cv::Mat overlay = vision::DrawBallOverlay(frame.image_bgr, detected, colors);
    std::vector<unsigned char> png;
    cv::imencode(".png", overlay, png);
    const fs::path file = fs::path(a.frames) / fmt::format("photo_{:03d}.png", frame.index);
    out.Stage(file, png);
    frames.push_back({{"file", file.string()},
                      {"t_s", frame.capture_time_s},
                      {"caption", fmt::format("photo {}", frame.index)}});
  };
  if (opponent) {
    hooks.person = [&](const tasks::Position& legal, const tasks::GameJudgement& last) {
      for (const tasks::HandAction& act : opponent->Act(legal, last)) {
        const bool done = CarryOut(*arm.sim, act);
        fmt::print(stderr, "tictactoe: the person {}{}\n", act.description,
                   done ? "" : " (the hand finds no piece there)");
        hand.push_back({{"before_photo", photos}, {"action", act.description}, {"done", done}});
      }
    };
  }
  fmt::print(stderr, "tictactoe: camera {}, arm {}, opponent {}\n", camera->Describe(),
             arm.transport->Describe(), opponent ? opponent->Describe() : "the person");
  const tasks::TicTacToeSummary summary = player.Run(*camera, *arm.driver, hooks);

  std::optional<std::string> twin_position;
  if (arm.sim) {
    cell::WorkCell truth = arm.sim->cell();  // the twin's board, the user's grid on it
    truth.tictactoe = cell.tictactoe;
    twin_position = TwinPosition(arm.sim->balls(), truth);
  }
  const std::string opponent_name =
      opponent ? fmt::format("{} (seed {})", opponent->Describe(), a.seed) : "the person";
  const nlohmann::json json = SummaryJson(summary, a, opponent_name, hand, twin_position, frames);
  if (!a.summary.empty()) out.Stage(a.summary, json.dump(2) + "\n");
  out.Commit();
  if (ctx.global->json) {
    PrintJson(json);
  } else {
    fmt::print("{}\n", summary.BriefReport());
    fmt::print("  final position {}\n", tasks::ToString(summary.position));
    for (const tasks::GameNotice& n : summary.notices) {
      fmt::print("  noticed at photo {}: {}\n", n.photo, n.message);
    }
  }
  if (!summary.ok()) NoResult(ctx, summary.BriefReport());
}

}  // namespace

void RegisterTicTacToeCommand(CLI::App& app, const CommandContext& ctx) {
  auto args = std::make_shared<TicTacToeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tictactoe", "Play tic-tac-toe against a person on the cell's grid (the twin by default)");
  cmd->add_option("--camera", args->camera, "Photos: sim (the twin), v4l2:/dev/videoN, dir:PATH")
      ->capture_default_str();
  cmd->add_option("--arm", args->arm, kArmFlagHelp)->capture_default_str();
  cmd->add_option("--cell", args->cell_file,
                  "Work cell file with a tictactoe section (default: the built-in lab cell)");
  cmd->add_option("--camera-model", args->camera_model,
                  "Camera file replacing the cell's camera (e.g. from pickplace calibrate)");
  cmd->add_option("--colors", args->colors_file, "Colour classes (default: built in)");
  cmd->add_option("--robot", args->robot_file, "Robot file (default: built in)");
  cmd->add_option("--first", args->first, "Who places the first piece: person or robot")
      ->capture_default_str();
  CLI::Option* opponent =
      cmd->add_option("--opponent", args->opponent,
                      "The twin's person: random, perfect, or moves:FILE (a script of the "
                      "person's actions, mistakes included)")
          ->capture_default_str();
  cmd->add_option("--seed", args->seed, "The random opponent's seed")->capture_default_str();
  cmd->add_option("--summary", args->summary, "Write the game's summary (JSON) here");
  cmd->add_option("--frames", args->frames, "Save every photo with its overlay in this folder");
  cmd->callback([args, ctx, opponent]() { Run(*args, ctx, opponent->count() > 0); });
}

}  // namespace pickplace::app
