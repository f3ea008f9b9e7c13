// Full tic-tac-toe games on the twin (tictactoe_twin_game.h): the simulated arm in-process on its
// simulated clock, the twin's camera rendering what it does, an opponent's hand putting the
// person's pieces on the board. A perfect opponent draws, a random one never wins; the pieces the
// game says are on the grid are there in the twin's truth, and nothing collides or leaves the
// joint limits.
#include <gtest/gtest.h>

#include "pickplace/testing/test_support.h"
#include "tictactoe_twin_game.h"

namespace pickplace::tasks {
namespace {

using testing_twin::Colors;
using testing_twin::ExpectConsistent;
using testing_twin::Game;
using testing_twin::LabTwin;
using testing_twin::Model;
using testing_twin::PlayGame;

TEST(TicTacToePlayerTest, APerfectOpponentDraws) {
  const std::unique_ptr<Opponent> perfect = MakeOpponent("perfect", LabTwin().cell(), 1);
  const Game game = PlayGame(*perfect, Mark::kPerson);
  SCOPED_TRACE(game.summary.BriefReport());
  EXPECT_EQ(game.summary.termination, TicTacToeTermination::kGameOver);
  EXPECT_STREQ(game.summary.Result(), "draw");
  EXPECT_EQ(game.summary.moves.size(), 9u);
  EXPECT_TRUE(game.summary.notices.empty());
  ExpectConsistent(game, Mark::kPerson);
}

TEST(TicTacToePlayerTest, ARandomOpponentNeverWins) {
  const uint64_t seed = testing::TestSeed();
  int robot_wins = 0;
  for (uint64_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("seed " + std::to_string(seed + k));
    const std::unique_ptr<Opponent> random = MakeOpponent("random", LabTwin().cell(), seed + k);
    const Mark first = k % 2 == 0 ? Mark::kPerson : Mark::kRobot;
    const Game game = PlayGame(*random, first);
    SCOPED_TRACE(game.summary.BriefReport());
    EXPECT_EQ(game.summary.termination, TicTacToeTermination::kGameOver);
    EXPECT_STRNE(game.summary.Result(), "robot_loses");
    EXPECT_STRNE(game.summary.Result(), "unfinished");
    robot_wins += std::string(game.summary.Result()) == "robot_wins";
    ExpectConsistent(game, first);
  }
  // Random play loses to a perfect player most of the time.
  EXPECT_GE(robot_wins, 1);
}

}  // namespace
}  // namespace pickplace::tasks
