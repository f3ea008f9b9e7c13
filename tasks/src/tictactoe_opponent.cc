#include "pickplace/tasks/tictactoe_opponent.h"

#include <fmt/format.h>

#include <cassert>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/core/yaml.h"

namespace pickplace::tasks {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr std::string_view kMovesPrefix = "moves:";
// The hand puts a taken piece down this far beyond the plate's +x edge (board frame) [mm].
constexpr double kHandBeyondPlateMm = 40.0;

// A place on the board: a grid cell, or a board square's centre.
struct Spot {
  int cell = -1;
  Eigen::Vector2i square = Eigen::Vector2i::Zero();

  std::string Describe(const cell::TicTacToeLayout& t) const {
    if (cell >= 0) return fmt::format("cell {}", cell);
    const bool on_grid = t.InGrid(square);
    return fmt::format("square [{}, {}]{}", square.x(), square.y(),
                       on_grid ? "" : " (off the grid)");
  }
};

// Where the hand puts things.
class Hand {
 public:
  explicit Hand(const cell::WorkCell& cell) : cell_(cell) {
    if (!cell_.tictactoe) throw Error("the work cell has no tictactoe section");
  }
  const cell::TicTacToeLayout& layout() const { return *cell_.tictactoe; }
  double Radius(const std::string& color) const { return cell_.BallRadius(color); }
  // A piece of `radius_mm` resting on `spot`, shifted by `offset_mm` in the board plane.
  Vector3d At(const Spot& spot, double radius_mm,
              const Vector2d& offset_mm = Vector2d::Zero()) const {
    const double s = cell_.board.square_mm;
    const Vector2d c = spot.cell >= 0
                           ? layout().CellCenter(cell_.board, spot.cell)
                           : Vector2d((spot.square.x() - 0.5) * s, (spot.square.y() - 0.5) * s);
    return cell_.BallOnBoard(c.x() + offset_mm.x(), c.y() + offset_mm.y(), radius_mm);
  }
  // The hand's place for a taken piece: on the table beyond the plate.
  Vector3d Away(double radius_mm) const {
    const Vector2d p(cell_.plate.max_mm.x() + kHandBeyondPlateMm + radius_mm,
                     0.5 * (cell_.plate.min_mm.y() + cell_.plate.max_mm.y()));
    return cell_.BallOnBoard(p.x(), p.y(), radius_mm);
  }
  HandAction Put(const std::string& color, const Spot& spot,
                 const Vector2d& offset_mm = Vector2d::Zero()) const {
    HandAction a;
    a.kind = HandActionKind::kPut;
    a.color = color;
    a.radius_mm = Radius(color);
    a.to_base = At(spot, a.radius_mm, offset_mm);
    a.description = fmt::format("puts a {} piece on {}", color, spot.Describe(layout()));
    return a;
  }
  HandAction Move(const Spot& from, const Spot& to) const {
    HandAction a;
    a.kind = HandActionKind::kMove;
    const double r = Radius(layout().person_color);
    a.from_base = At(from, r);
    a.to_base = At(to, r);
    a.description =
        fmt::format("moves the piece on {} to {}", from.Describe(layout()), to.Describe(layout()));
    return a;
  }
  HandAction Take(const Spot& from) const {
    HandAction a;
    a.kind = HandActionKind::kTake;
    const double r = Radius(layout().person_color);
    a.from_base = At(from, r);
    a.to_base = Away(r);
    a.description = fmt::format("takes the piece on {} back", from.Describe(layout()));
    return a;
  }

 private:
  cell::WorkCell cell_;
};

Position Swapped(const Position& p) {
  Position s = p;
  for (Mark& m : s.cells) {
    m = m == Mark::kPerson ? Mark::kRobot : (m == Mark::kRobot ? Mark::kPerson : Mark::kEmpty);
  }
  s.to_move = p.to_move == Mark::kPerson ? Mark::kRobot : Mark::kPerson;
  return s;
}

// Plays the person's move once per turn, when nothing is wrong on the board.
class PlayingOpponent : public Opponent {
 public:
  PlayingOpponent(const cell::WorkCell& cell, bool perfect, uint64_t seed,
                  const OpponentOptions& options)
      : hand_(cell), perfect_(perfect), rng_(seed), options_(options) {}

  std::vector<HandAction> Act(const Position& legal, const GameJudgement& last) override {
    if (legal.to_move != Mark::kPerson || Evaluate(legal) != Outcome::kOngoing ||
        IsProblem(last.verdict)) {
      return {};
    }
    if (placed_at_ && *placed_at_ == legal) return {};  // its piece is down, not yet seen
    int cell = -1;
    Vector2d offset = Vector2d::Zero();
    if (perfect_) {
      cell = PerfectPersonMove(legal);
    } else {
      std::vector<int> empty;
      for (int c = 0; c < kCells; ++c) {
        if (legal.cells[c] == Mark::kEmpty) empty.push_back(c);
      }
      cell = empty[std::uniform_int_distribution<size_t>(0, empty.size() - 1)(rng_)];
      // Uniform over the disc: the radius goes as the square root.
      std::uniform_real_distribution<double> u(0.0, 1.0);
      const double r = options_.random_jitter_mm * std::sqrt(u(rng_));
      const double a = 2.0 * std::numbers::pi * u(rng_);
      offset = Vector2d(r * std::cos(a), r * std::sin(a));
    }
    placed_at_ = legal;
    return {hand_.Put(hand_.layout().person_color, Spot{cell}, offset)};
  }

  std::string Describe() const override { return perfect_ ? "perfect" : "random"; }

 private:
  Hand hand_;
  bool perfect_;
  std::mt19937_64 rng_;
  OpponentOptions options_;
  std::optional<Position> placed_at_;  // the legal position it last placed a piece in
};

class ScriptedOpponent : public Opponent {
 public:
  ScriptedOpponent(std::string name, std::vector<std::vector<HandAction>> steps,
                   std::unique_ptr<Opponent> then)
      : name_(std::move(name)), steps_(std::move(steps)), then_(std::move(then)) {}

  std::vector<HandAction> Act(const Position& legal, const GameJudgement& last) override {
    if (next_ < steps_.size()) return steps_[next_++];
    return then_ ? then_->Act(legal, last) : std::vector<HandAction>{};
  }
  std::string Describe() const override {
    return fmt::format("moves:{} ({} steps{})", name_, steps_.size(),
                       then_ ? ", then " + then_->Describe() : "");
  }

 private:
  std::string name_;
  std::vector<std::vector<HandAction>> steps_;
  std::unique_ptr<Opponent> then_;
  size_t next_ = 0;
};

void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    bool found = false;
    for (std::string_view k : known) found = found || key == k;
    if (!found) node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
  }
}

Spot ReadSpot(const YamlNode& node, const cell::WorkCell& cell) {
  Spot spot;
  if (node.IsMap()) {
    CheckKeys(node, {"square"});
    const YamlNode sq = node["square"];
    const Eigen::Vector2d v = sq.AsVector<2>();
    if (v.x() != std::round(v.x()) || v.y() != std::round(v.y()) || v.x() < 0 || v.y() < 0 ||
        v.x() >= cell.board.squares_cols || v.y() >= cell.board.squares_rows) {
      sq.Fail(fmt::format("a square on the {} x {} board: [column 0..{}, row 0..{}]",
                          cell.board.squares_rows, cell.board.squares_cols,
                          cell.board.squares_cols - 1, cell.board.squares_rows - 1));
    }
    spot.square = v.cast<int>();
    return spot;
  }
  spot.cell = node.AsInt();
  if (spot.cell < 0 || spot.cell >= kCells) {
    node.Fail(fmt::format("a cell is 0..8, got {}", spot.cell));
  }
  return spot;
}

}  // namespace

int PerfectPersonMove(const Position& p) {
  assert(p.to_move == Mark::kPerson);
  return BestMove(Swapped(p));
}

std::unique_ptr<Opponent> ReadScriptedOpponent(const std::filesystem::path& path,
                                               const cell::WorkCell& cell, uint64_t seed,
                                               const OpponentOptions& options) {
  const Hand hand(cell);
  const YamlNode root = YamlNode::LoadFile(path);
  CheckKeys(root, {"steps", "then"});
  const YamlNode steps = root["steps"];
  std::vector<std::vector<HandAction>> script;
  for (size_t i = 0; i < steps.SequenceSize(); ++i) {
    const YamlNode step = steps.At(i);
    std::vector<HandAction> actions;
    for (size_t k = 0; k < step.SequenceSize(); ++k) {
      const YamlNode a = step.At(k);
      if (a.Has("put")) {
        CheckKeys(a, {"put", "color"});
        const std::string color =
            a.Has("color") ? a["color"].AsString() : hand.layout().person_color;
        actions.push_back(hand.Put(color, ReadSpot(a["put"], cell)));
      } else if (a.Has("move")) {
        CheckKeys(a, {"move", "to"});
        actions.push_back(hand.Move(ReadSpot(a["move"], cell), ReadSpot(a["to"], cell)));
      } else if (a.Has("take")) {
        CheckKeys(a, {"take"});
        actions.push_back(hand.Take(ReadSpot(a["take"], cell)));
      } else {
        a.Fail("an action is {put: PLACE[, color: C]}, {move: PLACE, to: PLACE} or {take: PLACE}");
      }
    }
    script.push_back(std::move(actions));
  }
  std::unique_ptr<Opponent> then;
  if (const auto t = root.Find("then")) {
    const std::string name = t->AsString();
    if (name == "random" || name == "perfect") {
      then = std::make_unique<PlayingOpponent>(cell, name == "perfect", seed, options);
    } else if (name != "none") {
      t->Fail(fmt::format("'{}': expected perfect, random or none", name));
    }
  }
  return std::make_unique<ScriptedOpponent>(path.filename().string(), std::move(script),
                                            std::move(then));
}

std::unique_ptr<Opponent> MakeOpponent(const std::string& spec, const cell::WorkCell& cell,
                                       uint64_t seed, const OpponentOptions& options) {
  if (spec == "random" || spec == "perfect") {
    return std::make_unique<PlayingOpponent>(cell, spec == "perfect", seed, options);
  }
  if (spec.rfind(kMovesPrefix, 0) == 0 && spec.size() > kMovesPrefix.size()) {
    return ReadScriptedOpponent(spec.substr(kMovesPrefix.size()), cell, seed, options);
  }
  throw Error(fmt::format("opponent '{}': expected random, perfect or moves:FILE", spec));
}

}  // namespace pickplace::tasks
