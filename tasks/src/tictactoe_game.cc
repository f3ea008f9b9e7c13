#include "pickplace/tasks/tictactoe_game.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <unordered_map>

namespace pickplace::tasks {
namespace {

constexpr std::array<std::array<int, 3>, 8> kLines = {
    {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {0, 3, 6}, {1, 4, 7}, {2, 5, 8}, {0, 4, 8}, {2, 4, 6}}};
// Ties between equally good moves go to the centre, then the corners, then the edges.
constexpr std::array<int, kCells> kPreference = {4, 0, 2, 6, 8, 1, 3, 5, 7};
// Scores for the robot: a win is worth more the sooner it comes (a loss less the later).
constexpr int kWinScore = 10;

Mark Other(Mark m) { return m == Mark::kPerson ? Mark::kRobot : Mark::kPerson; }

int Key(const Position& p) {
  int key = p.to_move == Mark::kRobot ? 1 : 0;
  for (Mark m : p.cells) key = key * 3 + static_cast<int>(m);
  return key;
}

// Minimax from the robot's point of view: the score of `p` with `depth` moves made. The whole game
// has 5,478 positions, so each call memoises its own.
int Score(const Position& p, int depth, std::unordered_map<int, int>* memo) {
  switch (Evaluate(p)) {
    case Outcome::kRobotWins:
      return kWinScore - depth;
    case Outcome::kPersonWins:
      return depth - kWinScore;
    case Outcome::kDraw:
      return 0;
    case Outcome::kOngoing:
      break;
  }
  const int key = Key(p);  // the depth follows from the position
  if (const auto it = memo->find(key); it != memo->end()) return it->second;
  const bool robot = p.to_move == Mark::kRobot;
  int best = robot ? -kWinScore - 1 : kWinScore + 1;
  for (int cell : kPreference) {
    if (p.cells[cell] != Mark::kEmpty) continue;
    const int s = Score(Play(p, cell), depth + 1, memo);
    best = robot ? std::max(best, s) : std::min(best, s);
  }
  (*memo)[key] = best;
  return best;
}

std::string CellList(const std::vector<int>& cells) {
  std::string out;
  for (size_t i = 0; i < cells.size(); ++i) {
    out += (i == 0 ? "" : (i + 1 == cells.size() ? " and " : ", ")) + std::to_string(cells[i]);
  }
  return out;
}

}  // namespace

int Position::Count(Mark m) const {
  return static_cast<int>(std::count(cells.begin(), cells.end(), m));
}

const char* ToString(Outcome outcome) {
  switch (outcome) {
    case Outcome::kOngoing:
      return "ongoing";
    case Outcome::kPersonWins:
      return "person_wins";
    case Outcome::kRobotWins:
      return "robot_wins";
    case Outcome::kDraw:
      return "draw";
  }
  return "?";
}

std::optional<std::array<int, 3>> WinningLine(const Position& p) {
  for (const auto& line : kLines) {
    const Mark m = p.cells[line[0]];
    if (m != Mark::kEmpty && p.cells[line[1]] == m && p.cells[line[2]] == m) return line;
  }
  return std::nullopt;
}

Outcome Evaluate(const Position& p) {
  if (const auto line = WinningLine(p)) {
    return p.cells[(*line)[0]] == Mark::kRobot ? Outcome::kRobotWins : Outcome::kPersonWins;
  }
  return p.Count(Mark::kEmpty) == 0 ? Outcome::kDraw : Outcome::kOngoing;
}

Position Play(const Position& p, int cell) {
  assert(cell >= 0 && cell < kCells && p.cells[cell] == Mark::kEmpty);
  Position next = p;
  next.cells[cell] = p.to_move;
  next.to_move = Other(p.to_move);
  return next;
}

int BestMove(const Position& p) {
  assert(p.to_move == Mark::kRobot && Evaluate(p) == Outcome::kOngoing);
  const int depth = kCells - p.Count(Mark::kEmpty);
  std::unordered_map<int, int> memo;
  int best_cell = -1;
  int best = -kWinScore - 1;
  for (int cell : kPreference) {
    if (p.cells[cell] != Mark::kEmpty) continue;
    const int s = Score(Play(p, cell), depth + 1, &memo);
    if (s > best) {
      best = s;
      best_cell = cell;
    }
  }
  return best_cell;
}

int Value(const Position& p) {
  std::unordered_map<int, int> memo;
  const int s = Score(p, kCells - p.Count(Mark::kEmpty), &memo);
  return s > 0 ? 1 : (s < 0 ? -1 : 0);
}

const char* ToString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kUnchanged:
      return "unchanged";
    case Verdict::kPersonMoved:
      return "person_moved";
    case Verdict::kTwoPiecesAtOnce:
      return "two_pieces_at_once";
    case Verdict::kPieceOffGrid:
      return "piece_off_grid";
    case Verdict::kPieceMoved:
      return "piece_moved";
    case Verdict::kRobotPieceDisturbed:
      return "robot_piece_disturbed";
    case Verdict::kWrongColour:
      return "wrong_colour";
    case Verdict::kStackedPieces:
      return "stacked_pieces";
    case Verdict::kNotYourTurn:
      return "not_your_turn";
  }
  return "?";
}

bool IsProblem(Verdict verdict) {
  return verdict != Verdict::kUnchanged && verdict != Verdict::kPersonMoved;
}

GameJudgement JudgeObservation(const Position& last, const GridObservation& seen) {
  GameJudgement j;
  j.position = last;
  const auto problem = [&](Verdict v, int cell, std::string message) {
    j.verdict = v;
    j.cell = cell;
    j.message = std::move(message);
    return j;
  };
  std::vector<int> stacked, wrong, robot_gone, robot_new, person_gone, person_new;
  for (int c = 0; c < kCells; ++c) {
    const int pieces = seen.person[c] + seen.robot[c] + seen.other[c];
    if (pieces > 1) stacked.push_back(c);
    if (seen.other[c] > 0) wrong.push_back(c);
    const bool robot_there = last.cells[c] == Mark::kRobot;
    const bool person_there = last.cells[c] == Mark::kPerson;
    if (robot_there && seen.robot[c] == 0) robot_gone.push_back(c);
    if (!robot_there && seen.robot[c] > 0) robot_new.push_back(c);
    if (person_there && seen.person[c] == 0) person_gone.push_back(c);
    if (!person_there && seen.person[c] > 0) person_new.push_back(c);
  }
  if (!wrong.empty()) {
    return problem(Verdict::kWrongColour, wrong.front(),
                   fmt::format("a piece of neither player's colour on cell {}", CellList(wrong)));
  }
  if (!stacked.empty()) {
    return problem(Verdict::kStackedPieces, stacked.front(),
                   fmt::format("more than one piece on cell {}", CellList(stacked)));
  }
  if (!robot_gone.empty() || !robot_new.empty() || seen.robot_off_grid > 0) {
    const int cell =
        !robot_gone.empty() ? robot_gone.front() : (!robot_new.empty() ? robot_new.front() : -1);
    std::string what;
    if (!robot_gone.empty()) what = fmt::format("gone from cell {}", CellList(robot_gone));
    if (!robot_new.empty()) {
      what += fmt::format("{}on cell {} where the robot put none", what.empty() ? "" : ", ",
                          CellList(robot_new));
    }
    if (seen.robot_off_grid > 0) {
      what += fmt::format("{}{} on the board off the grid", what.empty() ? "" : ", ",
                          seen.robot_off_grid);
    }
    return problem(Verdict::kRobotPieceDisturbed, cell,
                   fmt::format("a robot piece was disturbed: {}", what));
  }
  if (!person_gone.empty()) {
    return problem(Verdict::kPieceMoved, person_gone.front(),
                   person_new.empty()
                       ? fmt::format("a piece was taken from cell {}", CellList(person_gone))
                       : fmt::format("a piece moved from cell {} to cell {}", CellList(person_gone),
                                     CellList(person_new)));
  }
  if (seen.person_off_grid > 0 || seen.other_off_grid > 0) {
    return problem(Verdict::kPieceOffGrid, -1,
                   fmt::format("{} piece(s) on the board but off the grid",
                               seen.person_off_grid + seen.other_off_grid));
  }
  if (person_new.empty()) return j;  // kUnchanged
  if (person_new.size() > 1) {
    return problem(Verdict::kTwoPiecesAtOnce, person_new.front(),
                   fmt::format("{} pieces placed at once (cells {})", person_new.size(),
                               CellList(person_new)));
  }
  if (last.to_move != Mark::kPerson || Evaluate(last) != Outcome::kOngoing) {
    return problem(Verdict::kNotYourTurn, person_new.front(),
                   fmt::format("a piece was placed on cell {} while it is not the person's turn",
                               person_new.front()));
  }
  j.verdict = Verdict::kPersonMoved;
  j.cell = person_new.front();
  j.position = Play(last, j.cell);
  j.message = fmt::format("the person played cell {}", j.cell);
  return j;
}

}  // namespace pickplace::tasks
