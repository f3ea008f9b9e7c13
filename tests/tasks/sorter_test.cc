// The sorting run end to end on the twin: the simulated arm in-process on its simulated clock,
// the twin's camera rendering what it does. Every ball on the board ends in its colour's bin,
// nothing collides, no setpoint leaves the limits (from the simulator's record), balls off the
// board stay where they are, and a bad cell is refused before anything moves.
#include "pickplace/tasks/sorter.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>

#include "pickplace/core/error.h"
#include "pickplace/sim/in_process_transport.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_camera.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::tasks {
namespace {

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), Model());
  return twin;
}

// The bin whose inside holds p, or nullptr.
const cell::Bin* BinHolding(const cell::WorkCell& cell, const Eigen::Vector3d& p) {
  for (const cell::Bin& bin : cell.bins) {
    const Eigen::Vector2d d = (p.head<2>() - bin.center_mm).cwiseAbs();
    if (d.x() < 0.5 * bin.size_mm.x() && d.y() < 0.5 * bin.size_mm.y() &&
        p.z() < cell.table_z_mm + bin.size_mm.z()) {
      return &bin;
    }
  }
  return nullptr;
}

struct SortRun {
  SortSummary summary;
  std::vector<sim::Ball> before, after;
  sim::ArmRecord record;
};

// Called with each photo's index and the simulated arm, after the photo: the world may change.
using AfterPhoto = std::function<void(int photo, sim::SimulatedArm& arm)>;

SortRun SortScene(const sim::Scene& scene, const SortOptions& options = {},
                  const AfterPhoto& after_photo = {}) {
  const sim::Twin& twin = LabTwin();
  sim::SimulatedArmOptions arm_options;
  arm_options.initial_q = options.pick_place.camera_clear_q;
  sim::SimulatedArm arm(Model(), twin.cell(), scene.balls, arm_options);
  sim::InProcessTransport link(&arm);
  driver::ArmDriver driver(link, Model());
  sim::TwinCamera camera(twin, scene, sim::TwinCamera::Watching(&arm));
  Sorter sorter(twin.cell(), Model(), vision::LoadColorClasses(""), options);
  sorter.CheckSetup();
  SortHooks hooks;
  hooks.progress = [](const std::string& line) {
    if (std::getenv("PICKPLACE_TEST_VERBOSE")) std::fprintf(stderr, "%s\n", line.c_str());
  };
  hooks.truth = [&arm] {
    std::vector<std::pair<std::string, Eigen::Vector3d>> t;
    for (const sim::Ball& b : arm.balls()) t.push_back({b.color, b.p_base});
    return t;
  };
  if (after_photo) {
    hooks.photo = [&](const vision::Frame& frame, const vision::BallDetectionResult&) {
      after_photo(frame.index, arm);
    };
  }
  SortRun run;
  run.before = scene.balls;
  run.summary = sorter.Run(camera, driver, hooks);
  run.after = arm.balls();
  run.record = arm.record();
  return run;
}

TEST(SorterTest, EveryBallOnTheBoardEndsInItsBin) {
  const sim::Twin& twin = LabTwin();
  sim::BallSceneOptions options;
  options.balls = 5;
  options.off_board_fraction = 0.2;
  options.gripper_probability = 0.0;
  const sim::Scene scene = sim::SampleBallScene(twin, options, testing::TestSeed());
  const SortRun run = SortScene(scene);
  SCOPED_TRACE(run.summary.BriefReport());
  EXPECT_EQ(run.summary.termination, SortTermination::kBoardEmpty);
  int on_board = 0;
  for (size_t i = 0; i < run.before.size(); ++i) {
    const sim::Ball& b = run.before[i];
    if (twin.cell().IsOverBoard(b.p_base) && b.p_base.z() > twin.cell().table_z_mm + b.radius_mm) {
      ++on_board;
      const cell::Bin* bin = BinHolding(twin.cell(), run.after[i].p_base);
      ASSERT_NE(bin, nullptr) << "ball " << i << " (" << b.color << ") is not in a bin";
      EXPECT_EQ(bin->color, b.color) << "ball " << i;
    } else {
      // Off the board: left alone.
      EXPECT_LT((run.after[i].p_base - b.p_base).norm(), 1e-9) << "ball " << i;
    }
  }
  EXPECT_GT(on_board, 0);
  EXPECT_EQ(run.summary.sorted, on_board);
  EXPECT_EQ(run.record.Collisions(), 0);
  EXPECT_EQ(run.record.LimitViolations(), 0);
  for (const SortedBall& b : run.summary.balls) {
    EXPECT_EQ(b.outcome, BallOutcome::kSorted) << b.id << ": " << b.reason;
    ASSERT_TRUE(b.true_base.has_value());
    EXPECT_LT((*b.true_base - b.detected_base).norm(), 3.0) << "ball " << b.id;
  }
  EXPECT_GT(run.summary.BallsPerMinute(), 0.0);
}

// Every ball that was on the board is in its colour's bin.
void ExpectAllSorted(const SortRun& run) {
  const cell::WorkCell& cell = LabTwin().cell();
  for (size_t i = 0; i < run.before.size(); ++i) {
    const sim::Ball& b = run.before[i];
    if (!cell.IsOverBoard(b.p_base)) continue;
    const cell::Bin* bin = BinHolding(cell, run.after[i].p_base);
    ASSERT_NE(bin, nullptr) << "ball " << i << " (" << b.color << ") is not in a bin";
    EXPECT_EQ(bin->color, b.color) << "ball " << i;
  }
  EXPECT_EQ(run.record.Collisions(), 0);
  EXPECT_EQ(run.record.LimitViolations(), 0);
}

// A ball resting on the board under base-frame (x, y) [mm].
Eigen::Vector3d OnBoardAt(double x_mm, double y_mm) {
  const cell::WorkCell& cell = LabTwin().cell();
  const Eigen::Vector3d p_board = cell.base_T_board.inverse() * Eigen::Vector3d(x_mm, y_mm, 0.0);
  return cell.BallOnBoard(p_board.x(), p_board.y(), 10.0);
}

// Three balls apart from each other in the arm's easy reach.
sim::Scene ThreeApart() {
  sim::Scene scene = LabTwin().EmptyScene();
  scene.arm.reset();
  scene.balls = {{"red", 10.0, OnBoardAt(130.0, 0.0)},
                 {"green", 10.0, OnBoardAt(150.0, 60.0)},
                 {"blue", 10.0, OnBoardAt(140.0, -60.0)}};
  return scene;
}

TEST(SorterTest, AMissedGraspIsRetried) {
  // After the second photo every ball on the board is pushed 10 mm: the planned pick closes on
  // nothing, and the next photo finds the ball still there (outside the grasp's reach).
  const SortRun run = SortScene(ThreeApart(), {}, [](int photo, sim::SimulatedArm& arm) {
    if (photo != 1) return;
    for (int i = 0; i < static_cast<int>(arm.balls().size()); ++i) {
      if (LabTwin().cell().IsOverBoard(arm.balls()[i].p_base)) {
        arm.MoveBall(i, arm.balls()[i].p_base + Eigen::Vector3d(10.0, 0.0, 1.0));
      }
    }
  });
  SCOPED_TRACE(run.summary.BriefReport());
  EXPECT_EQ(run.summary.termination, SortTermination::kBoardEmpty);
  ExpectAllSorted(run);
  int retried = 0;
  for (const SortedBall& b : run.summary.balls) {
    EXPECT_EQ(b.outcome, BallOutcome::kSorted) << b.reason;
    retried += b.attempts == 2;
  }
  EXPECT_EQ(retried, 1);
  EXPECT_EQ(run.summary.balls.size(), 3u);
}

TEST(SorterTest, AKnockedBallIsFoundAgain) {
  // After the first photo a ball is knocked 80 mm across the board.
  const SortRun run = SortScene(ThreeApart(), {}, [](int photo, sim::SimulatedArm& arm) {
    if (photo == 0)
      arm.MoveBall(2,
                   LabTwin().cell().BallOnBoard(130.0, 130.0, 10.0) + Eigen::Vector3d(0, 0, 1.0));
  });
  SCOPED_TRACE(run.summary.BriefReport());
  EXPECT_EQ(run.summary.termination, SortTermination::kBoardEmpty);
  ExpectAllSorted(run);
  EXPECT_EQ(run.summary.balls.size(), 3u);  // the same three balls, none counted twice
  EXPECT_EQ(run.summary.sorted, 3);
}

TEST(SorterTest, ABinOutOfReachOrAColourWithoutABinIsRefusedBeforeAnythingMoves) {
  cell::WorkCell far = LabTwin().cell();
  far.bins[0].center_mm = Eigen::Vector2d(600.0, 0.0);
  Sorter sorter(far, Model(), vision::LoadColorClasses(""));
  try {
    sorter.CheckSetup();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bin '" + far.bins[0].color + "'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("out of reach"), std::string::npos) << e.what();
  }
  cell::WorkCell missing = LabTwin().cell();
  const std::string color = missing.bins.back().color;
  missing.bins.pop_back();
  Sorter sorter2(missing, Model(), vision::LoadColorClasses(""));
  try {
    sorter2.CheckSetup();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'" + color + "' has no bin"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pickplace::tasks
