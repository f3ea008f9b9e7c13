// The person across the board when there is none: what a hand does to the board between two
// photos, and opponents that decide it: a random player, a perfect one, or a script that may hold
// a person's mistakes. The game (tictactoe_player.h) asks before each photo it takes while it
// waits for the person; whoever owns the board carries the actions out (on the twin, the
// simulated arm's MoveBall and AddBall).
//
//   std::unique_ptr<Opponent> person = MakeOpponent("moves:mistakes.yaml", cell, seed);
//   hooks.person = [&](const Position& legal, const GameJudgement& last) {
//     for (const HandAction& a : person->Act(legal, last)) carry_out(a);
//   };
//
// Script file (moves:FILE), YAML: one step per photo the robot takes while it waits for the
// person, each a list of actions done together; a place is a cell (0..8) or {square: [c, r]}, a
// board square's centre (board.h's numbering).
//   steps:
//     - [{put: 0}, {put: 8}]          # two of the person's pieces at once
//     - [{take: 8}]                   # one taken back into the hand
//     - [{put: {square: [2, 5]}}]     # a piece on the board off the grid
//     - [{move: {square: [2, 5]}, to: 2}]
//     - [{move: 4, to: 5}]            # a robot piece disturbed (whatever lies on cell 4)
//     - [{put: 6, color: green}]      # a piece of another colour
//     - []                            # nothing before this photo
//   then: perfect                     # after the steps: perfect, random or none (the default)
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pickplace/cell/work_cell.h"
#include "pickplace/tasks/tictactoe_game.h"

namespace pickplace::tasks {

enum class HandActionKind {
  kPut,   // a piece from the hand onto the board
  kMove,  // a piece on the board to another place on it
  kTake,  // a piece on the board back into the hand (off the board)
};

struct HandAction {
  HandActionKind kind = HandActionKind::kPut;
  std::string color;       // kPut: the piece's colour class
  double radius_mm = 0.0;  // kPut: the piece's radius [mm]
  // kMove, kTake: the piece nearest this point [mm, base frame].
  Eigen::Vector3d from_base = Eigen::Vector3d::Zero();
  // kPut, kMove: where the piece comes to rest, its centre on the board; kTake: the hand's place
  // beside the plate, out of the camera's view of the board [mm, base frame].
  Eigen::Vector3d to_base = Eigen::Vector3d::Zero();
  std::string description;  // "puts a blue piece on cell 4"
};

class Opponent {
 public:
  virtual ~Opponent() = default;
  // Before a photo taken while the robot waits for the person: `legal` is the last legal
  // position, `last` the judgement of the previous photo. Returns what the hand does now (often
  // nothing).
  virtual std::vector<HandAction> Act(const Position& legal, const GameJudgement& last) = 0;
  virtual std::string Describe() const = 0;
};

// The person's move of a perfect player in an ongoing position where the person is to move:
// never loses, wins when the robot errs. Deterministic.
int PerfectPersonMove(const Position& p);

struct OpponentOptions {
  // A random opponent's pieces land up to this far from their cell's centre (a person's hand),
  // uniformly over the disc [mm].
  double random_jitter_mm = 3.0;
};

// "random" (a uniformly random empty cell, from `seed`), "perfect", or "moves:FILE" (a script);
// throws pickplace::Error naming the spec, or the file and field. The cell needs a tictactoe
// section.
std::unique_ptr<Opponent> MakeOpponent(const std::string& spec, const cell::WorkCell& cell,
                                       uint64_t seed, const OpponentOptions& options = {});
// A script from a file (the format above).
std::unique_ptr<Opponent> ReadScriptedOpponent(const std::filesystem::path& path,
                                               const cell::WorkCell& cell, uint64_t seed,
                                               const OpponentOptions& options = {});

}  // namespace pickplace::tasks
