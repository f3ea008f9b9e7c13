// The game logic: the robot never loses against any sequence of the person's moves (exhaustive,
// with either side starting), takes a win the person leaves, draws a perfect person, and the judge
// catches every illegal situation a person can create.
#include "pickplace/tasks/tictactoe_game.h"

#include <gtest/gtest.h>

namespace pickplace::tasks {
namespace {

struct Tally {
  int games = 0;
  int robot_wins = 0;
  int draws = 0;
  int losses = 0;
};

// Plays every sequence of person moves against BestMove from `p`.
void PlayAll(const Position& p, Tally* tally) {
  const Outcome o = Evaluate(p);
  if (o != Outcome::kOngoing) {
    ++tally->games;
    tally->robot_wins += o == Outcome::kRobotWins;
    tally->draws += o == Outcome::kDraw;
    tally->losses += o == Outcome::kPersonWins;
    return;
  }
  if (p.to_move == Mark::kRobot) {
    const int cell = BestMove(p);
    ASSERT_GE(cell, 0);
    ASSERT_EQ(p.cells[cell], Mark::kEmpty);
    // A robot that can win at once does.
    for (int c = 0; c < kCells; ++c) {
      if (p.cells[c] == Mark::kEmpty && Evaluate(Play(p, c)) == Outcome::kRobotWins) {
        ASSERT_EQ(Evaluate(Play(p, cell)), Outcome::kRobotWins);
        break;
      }
    }
    PlayAll(Play(p, cell), tally);
    return;
  }
  for (int c = 0; c < kCells; ++c) {
    if (p.cells[c] == Mark::kEmpty) PlayAll(Play(p, c), tally);
  }
}

TEST(TicTacToeGameTest, TheRobotNeverLosesWhoeverStarts) {
  for (Mark first : {Mark::kPerson, Mark::kRobot}) {
    Position start;
    start.to_move = first;
    Tally tally;
    PlayAll(start, &tally);
    SCOPED_TRACE(first == Mark::kPerson ? "person first" : "robot first");
    EXPECT_EQ(tally.losses, 0);
    EXPECT_GT(tally.robot_wins, 0);  // weak play by the person is punished
    EXPECT_GT(tally.draws, 0);
    EXPECT_GT(tally.games, first == Mark::kPerson ? 100 : 10);
  }
}

TEST(TicTacToeGameTest, PerfectPlayFromBothSidesIsADraw) {
  Position p;
  EXPECT_EQ(Value(p), 0);
  // The person mirrors the robot's perfect choice (BestMove from its side, by symmetry of marks).
  while (Evaluate(p) == Outcome::kOngoing) {
    if (p.to_move == Mark::kRobot) {
      p = Play(p, BestMove(p));
    } else {
      Position flipped = p;
      for (Mark& m : flipped.cells) {
        m = m == Mark::kPerson ? Mark::kRobot : (m == Mark::kRobot ? Mark::kPerson : m);
      }
      flipped.to_move = Mark::kRobot;
      p = Play(p, BestMove(flipped));
    }
  }
  EXPECT_EQ(Evaluate(p), Outcome::kDraw);
}

TEST(TicTacToeGameTest, KnownPositions) {
  Position p;
  // Person X on corners 0 and 8, robot O in the centre: the robot must take an edge, not a corner.
  p.cells = {Mark::kPerson, Mark::kEmpty, Mark::kEmpty, Mark::kEmpty, Mark::kRobot,
             Mark::kEmpty,  Mark::kEmpty, Mark::kEmpty, Mark::kPerson};
  p.to_move = Mark::kRobot;
  const int cell = BestMove(p);
  EXPECT_TRUE(cell == 1 || cell == 3 || cell == 5 || cell == 7) << cell;
  EXPECT_EQ(Value(p), 0);
  // Two in a row for the person: the robot blocks.
  Position q;
  q.cells[0] = q.cells[1] = Mark::kPerson;
  q.cells[4] = Mark::kRobot;
  q.to_move = Mark::kRobot;
  EXPECT_EQ(BestMove(q), 2);
  // The person threatens 0-3-6; blocking at 6 also forks the robot's 2-4-6 and 6-7-8: a win.
  Position r;
  r.cells[0] = r.cells[3] = r.cells[5] = Mark::kPerson;
  r.cells[4] = r.cells[8] = Mark::kRobot;
  r.to_move = Mark::kRobot;
  EXPECT_EQ(BestMove(r), 6);
  EXPECT_EQ(Value(r), 1);
}

GridObservation Seen(const Position& p) {
  GridObservation seen;
  for (int c = 0; c < kCells; ++c) {
    seen.person[c] = p.cells[c] == Mark::kPerson;
    seen.robot[c] = p.cells[c] == Mark::kRobot;
  }
  return seen;
}

TEST(TicTacToeGameTest, JudgeAcceptsOneNewPieceAndWaitsOtherwise) {
  Position p;
  EXPECT_EQ(JudgeObservation(p, Seen(p)).verdict, Verdict::kUnchanged);
  GridObservation seen = Seen(p);
  seen.person[4] = 1;
  const GameJudgement j = JudgeObservation(p, seen);
  EXPECT_EQ(j.verdict, Verdict::kPersonMoved);
  EXPECT_EQ(j.cell, 4);
  EXPECT_EQ(j.position.cells[4], Mark::kPerson);
  EXPECT_EQ(j.position.to_move, Mark::kRobot);
}

TEST(TicTacToeGameTest, JudgeCatchesEveryIllegalSituation) {
  Position p;
  p.cells[4] = Mark::kPerson;
  p.cells[0] = Mark::kRobot;
  p.to_move = Mark::kPerson;
  const GridObservation base = Seen(p);
  const auto verdict = [&](auto edit) {
    GridObservation seen = base;
    edit(seen);
    const GameJudgement j = JudgeObservation(p, seen);
    EXPECT_FALSE(j.message.empty() && IsProblem(j.verdict));
    EXPECT_EQ(j.position, p);  // a problem never changes the legal position
    return j.verdict;
  };
  EXPECT_EQ(verdict([](GridObservation& s) { s.person[1] = s.person[2] = 1; }),
            Verdict::kTwoPiecesAtOnce);
  EXPECT_EQ(verdict([](GridObservation& s) { s.person_off_grid = 1; }), Verdict::kPieceOffGrid);
  EXPECT_EQ(verdict([](GridObservation& s) { s.person[4] = 0, s.person[5] = 1; }),
            Verdict::kPieceMoved);
  EXPECT_EQ(verdict([](GridObservation& s) { s.person[4] = 0; }), Verdict::kPieceMoved);
  EXPECT_EQ(verdict([](GridObservation& s) { s.robot[0] = 0, s.robot[1] = 1; }),
            Verdict::kRobotPieceDisturbed);
  EXPECT_EQ(verdict([](GridObservation& s) { s.robot[0] = 0; }), Verdict::kRobotPieceDisturbed);
  EXPECT_EQ(verdict([](GridObservation& s) { s.robot_off_grid = 1, s.robot[0] = 0; }),
            Verdict::kRobotPieceDisturbed);
  EXPECT_EQ(verdict([](GridObservation& s) { s.other[8] = 1; }), Verdict::kWrongColour);
  EXPECT_EQ(verdict([](GridObservation& s) { s.person[0] = 1; }), Verdict::kStackedPieces);
  // The robot's turn: a person piece now is out of turn.
  Position robot_turn = p;
  robot_turn.to_move = Mark::kRobot;
  GridObservation seen = Seen(robot_turn);
  seen.person[8] = 1;
  EXPECT_EQ(JudgeObservation(robot_turn, seen).verdict, Verdict::kNotYourTurn);
}

}  // namespace
}  // namespace pickplace::tasks
