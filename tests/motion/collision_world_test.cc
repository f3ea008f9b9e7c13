// The lab work cell as the planner's collision world: every part of the cell is there, where the
// cell file puts it, balls rest on the plate, drop points lie inside their bins, and the arm can
// reach its camera-clear pose and pick over most of the board.
#include "pickplace/motion/collision_world.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "pickplace/core/units.h"
#include "pickplace/motion/collision_checker.h"
#include "pickplace/motion/pick_place.h"
#include "pickplace/motion/planner.h"
#include "pickplace/motion/smooth_planner.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;
using motion::JointVector;

constexpr double kBallRadius = 10.0;  // [mm]
constexpr double kDropHeight = 20.0;  // ball bottom above the rim at release [mm]
// Each bin is a floor, four walls and a label strip.
constexpr int kPartsPerBin = 6;

const cell::WorkCell& Cell() {
  static const cell::WorkCell cell = cell::LoadWorkCell("");
  return cell;
}

const motion::RobotModel& Model() {
  static const motion::RobotModel model = motion::RobotModel::Load();
  return model;
}

TEST(WorkCellCollisionTest, WorldHoldsEveryPartOfTheCell) {
  const motion::CollisionWorld world = MakeCollisionWorld(Cell());
  EXPECT_EQ(world.size(), 2 + kPartsPerBin * static_cast<int>(Cell().bins.size()) +
                              static_cast<int>(Cell().obstacles.size()));
  const int table = world.Find("table");
  ASSERT_GE(table, 0);
  EXPECT_EQ(world.objects[table].kind, motion::ObjectKind::kTable);
  const auto& half = std::get<motion::HalfSpace>(world.objects[table].shape);
  EXPECT_DOUBLE_EQ(half.offset, Cell().table_z_mm);
  ASSERT_GE(world.Find("board plate"), 0);
  for (const cell::Bin& bin : Cell().bins) {
    for (const char* part : {"floor", "wall +x", "wall -x", "wall +y", "wall -y"}) {
      EXPECT_GE(world.Find("bin " + bin.color + " " + part), 0) << bin.color << " " << part;
    }
  }
  for (const cell::Obstacle& o : Cell().obstacles) {
    const int i = world.Find(o.name);
    ASSERT_GE(i, 0) << o.name;
    EXPECT_EQ(world.objects[i].kind, motion::ObjectKind::kObstacle);
  }
}

TEST(WorkCellCollisionTest, BallsRestOnThePlate) {
  const motion::CollisionWorld world = MakeCollisionWorld(Cell());
  const motion::Shape& plate = world.objects[world.Find("board plate")].shape;
  for (double x : {0.0, 100.0, 225.0}) {
    for (double y : {0.0, 75.0, 150.0}) {
      const Vector3d p = Cell().BallOnBoard(x, y, kBallRadius);
      const motion::Sphere ball{p, kBallRadius};
      // Touching: the ball's bottom is on the printed face, the plate's top.
      EXPECT_NEAR(motion::ShapeDistance(ball, plate).distance, 0.0, 1e-9) << x << ", " << y;
      const motion::Sphere lifted{p + Vector3d(0, 0, 1.0), kBallRadius};
      EXPECT_NEAR(motion::ShapeDistance(lifted, plate).distance, 1.0, 1e-9);
    }
  }
}

TEST(WorkCellCollisionTest, DropPointsLieOverTheirBins) {
  const motion::CollisionWorld world = MakeCollisionWorld(Cell());
  for (const cell::Bin& bin : Cell().bins) {
    const Vector3d drop = cell::BinDropPoint(Cell(), bin, kBallRadius, kDropHeight);
    EXPECT_NEAR(drop.x(), bin.center_mm.x(), 1e-12);
    EXPECT_NEAR(drop.y(), bin.center_mm.y(), 1e-12);
    EXPECT_NEAR(drop.z() - kBallRadius, Cell().table_z_mm + bin.size_mm.z() + kDropHeight, 1e-12);
    // The ball falls straight down into the bin: its column clears every wall.
    for (double z = drop.z(); z > Cell().table_z_mm + bin.wall_mm + kBallRadius; z -= 1.0) {
      const motion::Sphere ball{Vector3d(drop.x(), drop.y(), z), kBallRadius};
      for (const char* part : {"wall +x", "wall -x", "wall +y", "wall -y"}) {
        const int i = world.Find("bin " + bin.color + " " + part);
        EXPECT_GT(motion::ShapeDistance(ball, world.objects[i].shape).distance, 0.0)
            << bin.color << " " << part << " at z " << z;
      }
    }
  }
}

// Whether two axis-aligned rectangles (centre, full size) overlap in x-y.
bool Overlap(const Eigen::Vector2d& c_a, const Eigen::Vector2d& s_a, const Eigen::Vector2d& c_b,
             const Eigen::Vector2d& s_b) {
  return ((c_a - c_b).cwiseAbs() - 0.5 * (s_a + s_b)).maxCoeff() < 0.0;
}

TEST(WorkCellCollisionTest, BinsLieOffTheSheetAndApartWithDropsInReach) {
  const cell::WorkCell& cell = Cell();
  ASSERT_FALSE(cell.bins.empty());
  // The sheet (squares plus margin) and the plate, in the base frame: board x is base y and
  // board y base x (base_T_board in config/lab_cell.yaml).
  const cell::Board& b = cell.board;
  const Eigen::Vector2d sheet_min =
      (cell.base_T_board * Vector3d(-b.square_mm - b.margin_mm, -b.square_mm - b.margin_mm, 0))
          .head<2>();
  const Eigen::Vector2d sheet_max =
      (cell.base_T_board * Vector3d(b.InnerCols() * b.square_mm + b.margin_mm,
                                    b.InnerRows() * b.square_mm + b.margin_mm, 0))
          .head<2>();
  const Eigen::Vector2d plate_a =
      (cell.base_T_board * Vector3d(cell.plate.min_mm.x(), cell.plate.min_mm.y(), 0)).head<2>();
  const Eigen::Vector2d plate_b =
      (cell.base_T_board * Vector3d(cell.plate.max_mm.x(), cell.plate.max_mm.y(), 0)).head<2>();
  const Eigen::Vector2d sheet_c = 0.5 * (sheet_min + sheet_max);
  const Eigen::Vector2d sheet_s = (sheet_max - sheet_min).cwiseAbs();
  const Eigen::Vector2d plate_c = 0.5 * (plate_a + plate_b);
  const Eigen::Vector2d plate_s = (plate_b - plate_a).cwiseAbs();
  ASSERT_NEAR(sheet_s.y(), b.squares_cols * b.square_mm + 2 * b.margin_mm, 1e-9);

  const motion::CollisionWorld world = MakeCollisionWorld(cell);
  const double kJointMargin = DegToRad(5.0);
  for (size_t i = 0; i < cell.bins.size(); ++i) {
    const cell::Bin& bin = cell.bins[i];
    const Eigen::Vector2d size = bin.size_mm.head<2>();
    EXPECT_FALSE(Overlap(bin.center_mm, size, sheet_c, sheet_s)) << bin.color << " on the sheet";
    // Wholly on the plate or wholly beside it: never across its edge.
    const bool touches_plate = Overlap(bin.center_mm, size, plate_c, plate_s);
    const bool inside_plate =
        ((bin.center_mm - plate_c).cwiseAbs() + 0.5 * size - 0.5 * plate_s).maxCoeff() <= 0.0;
    EXPECT_TRUE(!touches_plate || inside_plate) << bin.color << " straddles the plate's edge";
    for (size_t k = i + 1; k < cell.bins.size(); ++k) {
      EXPECT_FALSE(
          Overlap(bin.center_mm, size, cell.bins[k].center_mm, cell.bins[k].size_mm.head<2>()))
          << bin.color << " and " << cell.bins[k].color;
    }
    // No bin part touches a fixed obstacle.
    for (const char* part : {"floor", "wall +x", "wall -x", "wall +y", "wall -y"}) {
      const motion::Shape& shape = world.objects[world.Find("bin " + bin.color + " " + part)].shape;
      for (const cell::Obstacle& o : cell.obstacles) {
        EXPECT_GT(motion::ShapeDistance(shape, world.objects[world.Find(o.name)].shape).distance,
                  0.0)
            << bin.color << " " << part << " vs " << o.name;
      }
    }
    // The drop point and the approach above it have an IK solution well inside the limits.
    const Vector3d drop = cell::BinDropPoint(cell, bin, kBallRadius, kDropHeight);
    for (const double above : {0.0, motion::PickPlaceOptions().approach_height_mm}) {
      const motion::PositionGoals goals =
          motion::GoalsForPosition(Model(), drop + Vector3d(0, 0, above), JointVector::Zero());
      ASSERT_EQ(goals.termination, motion::PlanTermination::kSuccess)
          << bin.color << ": " << goals.message;
      bool inside = false;
      for (const JointVector& q : goals.goals) {
        inside |= (q - Model().LowerLimits()).minCoeff() >= kJointMargin &&
                  (Model().UpperLimits() - q).minCoeff() >= kJointMargin;
      }
      EXPECT_TRUE(inside) << bin.color << " at " << above << " mm above the drop point";
    }
  }
}

TEST(WorkCellCollisionTest, CameraClearAndHomePosesAreValid) {
  const motion::CollisionChecker checker(Model(), MakeCollisionWorld(Cell()));
  const JointVector clear = motion::PickPlaceOptions().camera_clear_q;
  EXPECT_TRUE(checker.IsValid(clear)) << checker.Describe(checker.Clearance(clear));
  EXPECT_TRUE(checker.IsValid(JointVector::Zero()))
      << checker.Describe(checker.Clearance(JointVector::Zero()));
}

TEST(WorkCellCollisionTest, MostOfTheBoardCanBePicked) {
  // A ball on each inner corner of the board, one at a time. Near the base (under the shoulder)
  // and at the far corners no vertical approach exists within the limits; the middle rows must
  // all be pickable.
  const motion::CollisionWorld base_world = MakeCollisionWorld(Cell());
  int pickable = 0, total = 0;
  for (int row = 0; row < Cell().board.squares_rows - 1; ++row) {
    for (int col = 0; col < Cell().board.squares_cols - 1; ++col) {
      motion::CollisionWorld world = base_world;
      const Vector3d p = Cell().BallOnBoard(col * Cell().board.square_mm,
                                            row * Cell().board.square_mm, kBallRadius);
      const int ball = world.AddBall("ball", p, kBallRadius);
      auto checker = std::make_shared<motion::CollisionChecker>(Model(), std::move(world));
      motion::PickPlacePlanner primitives(checker, motion::MakePlanner(motion::PlannerKind::kOmpl));
      const motion::PrimitiveSummary pick =
          primitives.Pick(motion::PickPlaceOptions().camera_clear_q, ball, kBallRadius);
      ++total;
      pickable += pick.ok();
      if (row >= 3 && row <= 5) {
        EXPECT_TRUE(pick.ok()) << "row " << row << " col " << col << ": " << pick.message;
      }
      if (!pick.ok()) {
        EXPECT_EQ(pick.termination, motion::PrimitiveTermination::kNoApproach) << pick.message;
      }
    }
  }
  RecordProperty("pickable", pickable);
  EXPECT_GE(pickable, total * 2 / 3) << pickable << " of " << total;
}

}  // namespace
}  // namespace pickplace::motion
