// Tic-tac-toe as the robot plays it against a person: the rules, a perfect player, and a judge
// that compares what the camera sees with the last legal position and says what a person did
// wrong.
//
//   Position p;                                        // empty, the person to move
//   const GameJudgement j = JudgeObservation(p, seen);  // seen: pieces read from a photo
//   if (j.verdict == Verdict::kPersonMoved) p = j.position;
//   const int cell = BestMove(p);                      // the robot's reply, a cell 0..8
//
// Cells are numbered row by row, 0 (row 0, column 0) to 8 (row 2, column 2).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace pickplace::tasks {

enum class Mark : unsigned char { kEmpty, kPerson, kRobot };

inline constexpr int kCells = 9;

struct Position {
  std::array<Mark, kCells> cells{};  // all kEmpty
  Mark to_move = Mark::kPerson;

  int Count(Mark m) const;
  bool operator==(const Position&) const = default;
};

enum class Outcome { kOngoing, kPersonWins, kRobotWins, kDraw };
const char* ToString(Outcome outcome);  // "ongoing", "person_wins", "robot_wins", "draw"

// The winner, a draw (full board) or ongoing.
Outcome Evaluate(const Position& p);
// The three cells of the completed line, when there is one.
std::optional<std::array<int, 3>> WinningLine(const Position& p);

// The position after `to_move` marks `cell` (which must be empty in an ongoing game).
Position Play(const Position& p, int cell);

// The robot's move in an ongoing position where it is to move: perfect play (never loses; wins
// when the person has erred), preferring the quickest win and, among equal moves, the centre,
// then corners, then edges. Deterministic.
int BestMove(const Position& p);

// The game's value for the robot under perfect play from both sides: +1 win, 0 draw, -1 loss.
int Value(const Position& p);

// What the camera reads of the grid: per cell the pieces of each kind on it, and pieces seen on
// the board but in no cell.
struct GridObservation {
  std::array<int, kCells> person{};  // person's pieces on each cell
  std::array<int, kCells> robot{};   // robot's pieces on each cell
  std::array<int, kCells> other{};   // pieces of another colour on each cell
  int person_off_grid = 0;           // person's pieces on the board outside the grid
  int robot_off_grid = 0;  // robot's pieces on the board outside the grid (not in the supply)
  int other_off_grid = 0;
};

enum class Verdict {
  kUnchanged,            // the position is as it was (wait for the person)
  kPersonMoved,          // one new person piece on an empty cell: a legal move
  kTwoPiecesAtOnce,      // more than one new person piece
  kPieceOffGrid,         // a person piece on the board but in no cell
  kPieceMoved,           // a person piece left its cell (and may be on another)
  kRobotPieceDisturbed,  // a robot piece left its cell, moved, or one appeared that it did not
                         // place
  kWrongColour,          // a piece of neither player's colour on the grid
  kStackedPieces,        // two pieces on one cell
  kNotYourTurn,          // the person placed a piece while the robot was to move
};
const char* ToString(Verdict verdict);  // "unchanged", "person_moved", ...
bool IsProblem(Verdict verdict);        // a person error the robot reports and waits out

struct GameJudgement {
  Verdict verdict = Verdict::kUnchanged;
  Position position;    // kPersonMoved: the new position; otherwise the last legal one
  int cell = -1;        // the cell concerned, -1 when none
  std::string message;  // "two pieces placed at once (cells 2 and 5)"
};

// Compares `seen` with the last legal position `last` (which holds the robot's own moves as soon
// as it has placed them). Problems are reported in the order of the enum above when several
// apply; the first found decides.
GameJudgement JudgeObservation(const Position& last, const GridObservation& seen);

}  // namespace pickplace::tasks
