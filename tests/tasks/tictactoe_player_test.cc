// The tic-tac-toe player on the twin (tictactoe_twin_game.h): the pieces a photo shows read into
// cells, supply and off the grid; the setup checks; a person's every mistake noticed and waited
// out, in a game that still ends properly; a person who never moves; the opponents' scripts.
#include "pickplace/tasks/tictactoe_player.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pickplace/core/error.h"
#include "pickplace/testing/test_support.h"
#include "tictactoe_twin_game.h"

namespace pickplace::tasks {
namespace {

using ::testing::HasSubstr;

using testing_twin::Colors;
using testing_twin::ExpectConsistent;
using testing_twin::Game;
using testing_twin::LabTwin;
using testing_twin::Model;
using testing_twin::PlayGame;

TEST(TicTacToePlayerTest, ReadsPiecesOnCellsInTheSupplyAndOffTheGrid) {
  const sim::Twin& twin = LabTwin();
  const TicTacToePlayer player(twin.cell(), Model(), Colors());
  const cell::TicTacToeLayout& t = player.layout();
  const double r = 10.0;
  sim::Scene scene = twin.EmptyScene();
  scene.arm.reset();
  // Person on cells 0 and 4, robot on 8, a green piece on 2; robot pieces in supply squares 0 and
  // 3; a person piece and a robot piece on the board off the grid; a ball off the board.
  scene.balls = {{t.person_color, r, player.CellPoint(0, r)},
                 {t.person_color, r, player.CellPoint(4, r)},
                 {t.robot_color, r, player.CellPoint(8, r)},
                 {"green", r, player.CellPoint(2, r)},
                 {t.robot_color, r, player.SupplyPoint(0, r)},
                 {t.robot_color, r, player.SupplyPoint(3, r)},
                 {t.person_color, r, twin.cell().BallOnBoard(37.5, 112.5, r)},
                 {t.robot_color, r, twin.cell().BallOnBoard(12.5, 37.5, r)},
                 {t.person_color, r, twin.cell().BallOnBoard(-45.0, 130.0, r)}};
  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = TicTacToeOptions().pick_place.camera_clear_q;
  const sim::SimulatedArm arm(Model(), twin.cell(), scene.balls, arm_options);
  sim::TwinCamera camera(twin, scene, sim::TwinCamera::Watching(&arm));
  vision::Frame frame;
  std::string why;
  ASSERT_EQ(camera.Grab(&frame, &why), vision::FrameStatus::kOk) << why;
  vision::BallDetector detector(Colors());
  const vision::BoardRegion region = vision::BoardRegion::FromWorkCell(twin.cell());
  const GridReading reading = player.Read(detector.Detect(frame.image_bgr, &region));
  GridObservation expected;
  expected.person[0] = expected.person[4] = 1;
  expected.robot[8] = 1;
  expected.other[2] = 1;
  expected.person_off_grid = 1;
  expected.robot_off_grid = 1;
  EXPECT_EQ(reading.grid.person, expected.person);
  EXPECT_EQ(reading.grid.robot, expected.robot);
  EXPECT_EQ(reading.grid.other, expected.other);
  EXPECT_EQ(reading.grid.person_off_grid, 1);
  EXPECT_EQ(reading.grid.robot_off_grid, 1);
  EXPECT_EQ(reading.grid.other_off_grid, 0);
  EXPECT_EQ(reading.supply, 2);
  ASSERT_EQ(reading.pieces.size(), 8u);  // the ball off the board is not read
  for (const SeenPiece& p : reading.pieces) {
    if (p.place == PiecePlace::kSupply) {
      EXPECT_TRUE(p.index == 0 || p.index == 3) << p.index;
    }
    // Located within 3 mm of the truth.
    double nearest = 1e9;
    for (const sim::Ball& b : scene.balls)
      nearest = std::min(nearest, (b.p_base - p.p_base).norm());
    EXPECT_LT(nearest, 3.0) << p.color << " at " << p.p_base.transpose();
  }
  // Judged against the empty board: the wrong colour comes first.
  EXPECT_EQ(JudgeObservation(Position{}, reading.grid).verdict, Verdict::kWrongColour);
}

TEST(TicTacToePlayerTest, SetupChecksReachAndColours) {
  const sim::Twin& twin = LabTwin();
  TicTacToePlayer(twin.cell(), Model(), Colors()).CheckSetup();
  // A supply square beside the arm's column has no pick.
  cell::WorkCell near = twin.cell();
  near.tictactoe->supply_squares[2] = Eigen::Vector2i(5, 1);
  try {
    TicTacToePlayer(near, Model(), Colors()).CheckSetup();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("tictactoe.supply_squares[2] (square [5, 1]): no pick"));
  }
  // A supply square next to another: the housing would touch its neighbour.
  cell::WorkCell crowded = twin.cell();
  crowded.tictactoe->supply_squares[1] = Eigen::Vector2i(9, 5);
  EXPECT_THROW(TicTacToePlayer(crowded, Model(), Colors()).CheckSetup(), Error);
  cell::WorkCell colour = twin.cell();
  colour.tictactoe->person_color = "black";
  try {
    TicTacToePlayer(colour, Model(), Colors()).CheckSetup();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("tictactoe.person_color 'black' is not a colour class"));
  }
  cell::WorkCell none = twin.cell();
  none.tictactoe.reset();
  EXPECT_THROW(TicTacToePlayer(none, Model(), Colors()), Error);
}

std::filesystem::path WriteScript(const std::string& name, const std::string& text) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << text;
  return path;
}

TEST(TicTacToePlayerTest, EveryMistakeIsNoticedAndWaitedOut) {
  // Person first: cell 0 (after two at once), the robot answers 4; cell 2 (after a piece off the
  // grid), the robot blocks on 1; then a piece moved, a robot piece disturbed, a wrong colour,
  // each put right; then perfect play.
  const std::filesystem::path path = WriteScript("mistakes", R"(
steps:
  - [{put: 0}, {put: 8}]
  - [{take: 8}]
  - [{put: {square: [2, 5]}}]
  - [{move: {square: [2, 5]}, to: 2}]
  - [{move: 0, to: 3}]
  - [{move: 3, to: 0}]
  - [{move: 4, to: 5}]
  - []
  - [{move: 5, to: 4}]
  - [{put: 6, color: green}]
  - [{take: 6}]
then: perfect
)");
  const std::unique_ptr<Opponent> script =
      MakeOpponent("moves:" + path.string(), LabTwin().cell(), 1);
  std::filesystem::remove(path);
  const Game game = PlayGame(*script, Mark::kPerson);
  SCOPED_TRACE(game.summary.BriefReport());
  EXPECT_EQ(game.summary.termination, TicTacToeTermination::kGameOver);
  EXPECT_STREQ(game.summary.Result(), "draw");
  ExpectConsistent(game, Mark::kPerson);
  ASSERT_GE(game.summary.moves.size(), 4u);
  EXPECT_EQ(game.summary.moves[0].cell, 0);
  EXPECT_EQ(game.summary.moves[1].cell, 4);
  EXPECT_EQ(game.summary.moves[2].cell, 2);
  EXPECT_EQ(game.summary.moves[3].cell, 1);
  const std::vector<std::pair<Verdict, int>> expected = {{Verdict::kTwoPiecesAtOnce, 0},
                                                         {Verdict::kPieceOffGrid, -1},
                                                         {Verdict::kPieceMoved, 0},
                                                         {Verdict::kRobotPieceDisturbed, 4},
                                                         {Verdict::kWrongColour, 6}};
  ASSERT_EQ(game.summary.notices.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    const GameNotice& n = game.summary.notices[i];
    SCOPED_TRACE(n.message);
    EXPECT_EQ(n.verdict, expected[i].first);
    EXPECT_EQ(n.cell, expected[i].second);
    // Seen for as long as it lasted, and put right by the next step.
    EXPECT_GT(n.resolved_photo, n.photo);
  }
  // The disturbed robot piece stayed one photo (the empty step): noticed once, resolved after two.
  EXPECT_EQ(game.summary.notices[3].resolved_photo, game.summary.notices[3].photo + 2);
}

TEST(TicTacToePlayerTest, APieceBeforeTheRobotsFirstMoveIsNotThePersonsTurn) {
  const std::filesystem::path path = WriteScript("early", R"(
steps:
  - [{put: 4}]
  - [{take: 4}]
then: random
)");
  const std::unique_ptr<Opponent> script =
      MakeOpponent("moves:" + path.string(), LabTwin().cell(), 7);
  std::filesystem::remove(path);
  const Game game = PlayGame(*script, Mark::kRobot);
  SCOPED_TRACE(game.summary.BriefReport());
  EXPECT_EQ(game.summary.termination, TicTacToeTermination::kGameOver);
  ASSERT_EQ(game.summary.notices.size(), 1u);
  EXPECT_EQ(game.summary.notices[0].verdict, Verdict::kNotYourTurn);
  EXPECT_EQ(game.summary.notices[0].cell, 4);
  ASSERT_FALSE(game.summary.moves.empty());
  EXPECT_EQ(game.summary.moves[0].who, Mark::kRobot);
  EXPECT_STRNE(game.summary.Result(), "robot_loses");
  ExpectConsistent(game, Mark::kRobot);
}

TEST(TicTacToePlayerTest, APersonWhoNeverMovesEndsTheGameUnfinished) {
  const std::filesystem::path path = WriteScript("idle", "steps: []\n");
  const std::unique_ptr<Opponent> idle =
      MakeOpponent("moves:" + path.string(), LabTwin().cell(), 1);
  std::filesystem::remove(path);
  TicTacToeOptions options;
  options.max_wait_photos = 6;
  options.photo_interval_s = 2.0;
  const Game game = PlayGame(*idle, Mark::kPerson, options);
  EXPECT_EQ(game.summary.termination, TicTacToeTermination::kPersonTimeout);
  EXPECT_STREQ(game.summary.Result(), "unfinished");
  EXPECT_EQ(game.summary.photos, 6);
  EXPECT_TRUE(game.summary.moves.empty());
  // The waits ran on the arm's clock, one interval between photos.
  EXPECT_GE(game.summary.arm_time_s, 5 * 2.0);
}

TEST(TicTacToeOpponentTest, BadScriptsNameTheField) {
  const auto expect_error = [](const std::string& text, const std::string& what) {
    const std::filesystem::path path = WriteScript("bad", text);
    try {
      MakeOpponent("moves:" + path.string(), LabTwin().cell(), 1);
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(path.filename().string()));
    }
    std::filesystem::remove(path);
  };
  expect_error("steps: [[{put: 9}]]\n", "steps[0][0].put");
  expect_error("steps: [[{put: {square: [10, 0]}}]]\n", "steps[0][0].put.square");
  expect_error("steps: [[{push: 3}]]\n", "steps[0][0]");
  expect_error("steps: [[{move: 3}]]\n", "to");
  expect_error("steps: []\nthen: clever\n", "then");
  expect_error("stepz: []\n", "unknown key 'stepz'");
  EXPECT_THROW(MakeOpponent("clever", LabTwin().cell(), 1), Error);
  EXPECT_THROW(MakeOpponent("moves:/no/such/file.yaml", LabTwin().cell(), 1), Error);
}

TEST(TicTacToeOpponentTest, PerfectPlayNeverLosesAgainstTheRobotNorItself) {
  // The person's perfect player against every robot reply order is a draw with BestMove; against
  // a robot that plays the first empty cell it wins.
  Position p;
  while (Evaluate(p) == Outcome::kOngoing) {
    p = Play(p, p.to_move == Mark::kPerson ? PerfectPersonMove(p) : BestMove(p));
  }
  EXPECT_EQ(Evaluate(p), Outcome::kDraw);
  Position q;
  while (Evaluate(q) == Outcome::kOngoing) {
    int first_empty = 0;
    while (q.cells[first_empty] != Mark::kEmpty) ++first_empty;
    q = Play(q, q.to_move == Mark::kPerson ? PerfectPersonMove(q) : first_empty);
  }
  EXPECT_EQ(Evaluate(q), Outcome::kPersonWins);
}

}  // namespace
}  // namespace pickplace::tasks
