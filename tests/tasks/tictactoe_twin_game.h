// The twin for the tic-tac-toe tests: the lab cell, an opponent's hand carried out with the
// simulated arm's balls, one game played in-process on the simulated clock, and the checks every
// game must pass.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/tasks/tictactoe_opponent.h"
#include "pickplace/tasks/tictactoe_player.h"

namespace pickplace::tasks::testing_twin {

inline const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

inline const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), Model());
  return twin;
}

inline const vision::ColorClasses& Colors() {
  static const vision::ColorClasses colors = vision::LoadColorClasses("");
  return colors;
}

// A hand finds the piece it reaches for within this distance of where it reaches [mm].
constexpr double kHandReachMm = 15.0;

// What the person's hand does, done to the simulated arm's balls.
inline void CarryOut(sim::SimulatedArm& arm, const HandAction& a) {
  if (a.kind == HandActionKind::kPut) {
    arm.AddBall({a.color, a.radius_mm, a.to_base});
    return;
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
  ASSERT_GE(best, 0) << "the hand finds no piece: " << a.description;
  arm.MoveBall(best, a.to_base);
}

struct Game {
  TicTacToeSummary summary;
  std::vector<sim::Ball> balls;  // the twin's truth at the end
  sim::ArmRecord record;
  std::vector<std::string> hand;  // what the hand did
};

inline Game PlayGame(Opponent& opponent, Mark first, TicTacToeOptions options = {}) {
  const sim::Twin& twin = LabTwin();
  options.first = first;
  TicTacToePlayer player(twin.cell(), Model(), Colors(), options);
  sim::Scene scene = twin.EmptyScene();
  scene.arm.reset();
  const std::string robot = player.layout().robot_color;
  for (int s = 0; s < static_cast<int>(player.layout().supply_squares.size()); ++s) {
    scene.balls.push_back({robot, twin.cell().BallRadius(robot),
                           player.SupplyPoint(s, twin.cell().BallRadius(robot))});
  }
  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = options.pick_place.camera_clear_q;
  sim::SimulatedArm arm(Model(), twin.cell(), scene.balls, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, Model());
  sim::TwinCamera camera(twin, scene, sim::TwinCamera::Watching(&arm));
  Game game;
  TicTacToeHooks hooks;
  const bool verbose = std::getenv("PICKPLACE_TEST_VERBOSE") != nullptr;
  hooks.progress = [verbose](const std::string& line) {
    if (verbose) std::fprintf(stderr, "%s\n", line.c_str());
  };
  hooks.person = [&](const Position& legal, const GameJudgement& last) {
    for (const HandAction& a : opponent.Act(legal, last)) {
      game.hand.push_back(a.description);
      if (verbose) std::fprintf(stderr, "person %s\n", a.description.c_str());
      CarryOut(arm, a);
    }
  };
  game.summary = player.Run(camera, driver, hooks);
  game.balls = arm.balls();
  game.record = arm.record();
  return game;
}

// The game's last legal position is the twin's: each cell holds one piece of its mark's colour
// or none, and the moves alternate from the one who started and add up to it.
inline void ExpectConsistent(const Game& game, Mark first) {
  const cell::WorkCell& cell = LabTwin().cell();
  const cell::TicTacToeLayout& t = *cell.tictactoe;
  const Position& p = game.summary.position;
  std::array<std::vector<std::string>, kCells> on_cell;
  for (const sim::Ball& b : game.balls) {
    const int c = t.CellAt(cell.board, (cell.base_T_board.inverse() * b.p_base).head<2>());
    if (c >= 0 && std::abs(b.p_base.z() - b.radius_mm) < 1.0) on_cell[c].push_back(b.color);
  }
  for (int c = 0; c < kCells; ++c) {
    SCOPED_TRACE("cell " + std::to_string(c));
    if (p.cells[c] == Mark::kEmpty) {
      EXPECT_TRUE(on_cell[c].empty());
    } else {
      ASSERT_EQ(on_cell[c].size(), 1u);
      EXPECT_EQ(on_cell[c][0], p.cells[c] == Mark::kRobot ? t.robot_color : t.person_color);
    }
  }
  Position replay;
  replay.to_move = first;
  for (const GameMove& m : game.summary.moves) {
    EXPECT_EQ(m.who, replay.to_move);
    ASSERT_EQ(replay.cells[m.cell], Mark::kEmpty);
    replay = Play(replay, m.cell);
  }
  EXPECT_EQ(replay, p);
  EXPECT_EQ(game.record.Collisions(), 0);
  EXPECT_EQ(game.record.LimitViolations(), 0);
}

}  // namespace pickplace::tasks::testing_twin
