// The sorter's motion primitives in the lab cell: the documented step sequences, continuity
// between steps, straight vertical approaches, and every motion collision free under the grasp
// state it runs in (checked densely).
#include "pickplace/motion/pick_place.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/smooth_planner.h"
#include "pickplace/testing/motion_worlds.h"
#include "pickplace/testing/test_support.h"
#include "planning_support.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;
using testing::Deg;

constexpr double kBallRadius = 10.0;    // the lab's balls [mm]
constexpr double kDropHeight = 20.0;    // ball bottom above the bin's rim at release [mm]
constexpr double kLineTolerance = 0.1;  // vertical motions stay this close to their line [mm]

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

std::vector<std::string> Labels(const MotionProgram& p) {
  std::vector<std::string> labels;
  for (const MotionStep& s : p.steps) labels.push_back(s.label);
  return labels;
}

// Steps join without a jump, and the program ends at final_q.
void ExpectContinuous(const MotionProgram& p, const JointVector& q_start) {
  JointVector q = q_start;
  for (const MotionStep& s : p.steps) {
    EXPECT_LE((s.trajectory.Start() - q).norm(), 1e-9) << s.label;
    q = s.trajectory.End();
  }
  EXPECT_LE((q - p.final_q).norm(), 1e-9);
  EXPECT_NEAR(p.Duration(), p.Flatten().duration(), 1e-9);
}

// The tool moves straight up or down (x, y fixed) during a vertical step.
void ExpectVertical(const JointTrajectory& t) {
  const Vector3d p0 = ToolPosition(Model(), t.Start());
  for (int i = 0; i <= 1000; ++i) {
    const Vector3d p = ToolPosition(Model(), t.Position(t.duration() * i / 1000.0));
    EXPECT_LE((p - p0).head<2>().norm(), kLineTolerance);
  }
}

void ExpectDenselyValid(const CollisionChecker& checker, const GraspState& grasp,
                        const MotionStep& step) {
  CollisionChecker copy(checker);
  copy.set_grasp(grasp);
  std::string why;
  EXPECT_TRUE(testing::DenselyValid(copy, step.trajectory, &why)) << step.label << ": " << why;
  testing::ExpectWithinDynamicLimits(Model(), step.trajectory);
}

class PickPlaceTest : public ::testing::Test {
 protected:
  // The lab cell with balls at board positions (x, y) [mm].
  void MakeCell(const std::vector<Eigen::Vector2d>& balls) {
    CollisionWorld world = testing::LabWorld();
    for (size_t i = 0; i < balls.size(); ++i) {
      const Vector3d p = testing::LabCell().BallOnBoard(balls[i].x(), balls[i].y(), kBallRadius);
      ball_index_.push_back(world.AddBall("ball " + std::to_string(i), p, kBallRadius));
    }
    checker_ = std::make_shared<CollisionChecker>(Model(), std::move(world));
    primitives_ = std::make_unique<PickPlacePlanner>(checker_, MakePlanner(PlannerKind::kBoth));
  }
  Vector3d Drop(const char* color) const {
    return cell::BinDropPoint(testing::LabCell(), *testing::LabCell().FindBin(color), kBallRadius,
                              kDropHeight);
  }

  std::shared_ptr<CollisionChecker> checker_;
  std::unique_ptr<PickPlacePlanner> primitives_;
  std::vector<int> ball_index_;
};

TEST_F(PickPlaceTest, CameraClearPickPlaceSequence) {
  MakeCell({{100, 75}, {150, 100}, {50, 125}});
  const int ball = ball_index_[0];
  const JointVector home = Deg(0, 0, 0);

  const PrimitiveSummary clear = primitives_->MoveToCameraClear(home);
  ASSERT_TRUE(clear.ok()) << clear.message;
  ASSERT_EQ(clear.program.steps.size(), 1u);
  EXPECT_EQ(clear.program.steps[0].kind, StepKind::kMove);
  EXPECT_LE((clear.program.final_q - primitives_->options().camera_clear_q).norm(), 1e-9);
  ExpectContinuous(clear.program, home);
  ExpectDenselyValid(*checker_, GraspState{}, clear.program.steps[0]);

  const JointVector q0 = clear.program.final_q;
  const PrimitiveSummary pick = primitives_->Pick(q0, ball, kBallRadius);
  ASSERT_TRUE(pick.ok()) << pick.message;
  const MotionProgram& p = pick.program;
  EXPECT_EQ(Labels(p),
            (std::vector<std::string>{"move above ball 0", "open gripper", "descend to ball 0",
                                      "close gripper", "lift ball 0"}));
  ASSERT_EQ(p.steps.size(), 5u);
  const std::vector<StepKind> kinds = {StepKind::kMove, StepKind::kGripper, StepKind::kMove,
                                       StepKind::kGripper, StepKind::kMove};
  for (size_t i = 0; i < kinds.size(); ++i) EXPECT_EQ(p.steps[i].kind, kinds[i]) << i;
  EXPECT_EQ(p.steps[1].gripper_command, Model().gripper().open_command);
  EXPECT_EQ(p.steps[3].gripper_command, Model().gripper().closed_command);
  EXPECT_NEAR(p.steps[1].trajectory.duration(), primitives_->options().gripper_open_s, 1e-12);
  EXPECT_NEAR(p.steps[3].trajectory.duration(), primitives_->options().gripper_close_s, 1e-12);
  ExpectContinuous(p, q0);
  // The tool ends the descent at the ball's centre, approach_height_mm below where it started.
  const Vector3d p_ball = std::get<Sphere>(checker_->world().objects[ball].shape).center;
  EXPECT_LE((ToolPosition(Model(), p.steps[2].trajectory.End()) - p_ball).norm(), 1e-6);
  EXPECT_NEAR(ToolPosition(Model(), p.steps[2].trajectory.Start()).z() - p_ball.z(),
              primitives_->options().approach_height_mm, 1e-6);
  ExpectVertical(p.steps[2].trajectory);
  ExpectVertical(p.steps[4].trajectory);
  // Free motion with every ball an obstacle; the descent with the picked ball exempt.
  ExpectDenselyValid(*checker_, GraspState{}, p.steps[0]);
  ExpectDenselyValid(*checker_, GraspState{ball, 0.0}, p.steps[2]);
  ExpectDenselyValid(*checker_, GraspState{ball, 0.0}, p.steps[4]);
  EXPECT_EQ(checker_->grasp().exempt_object, ball);
  EXPECT_EQ(checker_->grasp().held_radius, kBallRadius);

  const PrimitiveSummary place = primitives_->Place(p.final_q, Drop("yellow"));
  ASSERT_TRUE(place.ok()) << place.message;
  const MotionProgram& d = place.program;
  EXPECT_EQ(Labels(d),
            (std::vector<std::string>{"move above the drop point", "descend to the drop point",
                                      "open gripper", "retreat"}));
  ASSERT_EQ(d.steps.size(), 4u);
  EXPECT_EQ(d.steps[2].kind, StepKind::kGripper);
  EXPECT_EQ(d.steps[2].gripper_command, Model().gripper().open_command);
  ExpectContinuous(d, p.final_q);
  EXPECT_LE((ToolPosition(Model(), d.steps[1].trajectory.End()) - Drop("yellow")).norm(), 1e-6);
  ExpectVertical(d.steps[1].trajectory);
  // The ball is carried (a sphere at the tool point) until it is released.
  const GraspState carrying{ball, kBallRadius};
  ExpectDenselyValid(*checker_, carrying, d.steps[0]);
  ExpectDenselyValid(*checker_, carrying, d.steps[1]);
  ExpectDenselyValid(*checker_, GraspState{}, d.steps[3]);
  // Afterwards nothing is held and the placed ball is gone from the world.
  EXPECT_EQ(checker_->grasp().held_radius, 0.0);
  EXPECT_FALSE(checker_->object_active(ball));

  // The next ball can be picked from where the place ended.
  const PrimitiveSummary next = primitives_->Pick(d.final_q, ball_index_[1], kBallRadius);
  ASSERT_TRUE(next.ok()) << next.message;
  ExpectDenselyValid(*checker_, GraspState{}, next.program.steps[0]);
}

TEST_F(PickPlaceTest, EveryLabBinTakesABall) {
  // One ball per bin, 50 mm apart (the 40 mm wide housing needs room beside a ball), sorted in
  // turn, each place starting where the previous one ended: every bin of the lab cell is reached
  // by a vertical drop, with the arm at least kJointMargin inside its limits along the descent.
  const double kJointMargin = DegToRad(5.0);
  std::vector<Eigen::Vector2d> balls;
  for (int i = 0; i < 6; ++i) balls.emplace_back(25.0 + 50.0 * (i % 4), 75.0 + 50.0 * (i / 4));
  MakeCell(balls);
  ASSERT_EQ(testing::LabCell().bins.size(), balls.size());
  JointVector q = primitives_->options().camera_clear_q;
  int i = 0;
  for (const cell::Bin& bin : testing::LabCell().bins) {
    const PrimitiveSummary pick = primitives_->Pick(q, ball_index_[i], kBallRadius);
    ASSERT_TRUE(pick.ok()) << pick.message;
    const Vector3d drop = Drop(bin.color.c_str());
    const PrimitiveSummary place = primitives_->Place(pick.program.final_q, drop);
    ASSERT_TRUE(place.ok()) << bin.color << ": " << place.message;
    const GraspState carrying{ball_index_[i], kBallRadius};
    ExpectDenselyValid(*checker_, carrying, place.program.steps[0]);
    ExpectDenselyValid(*checker_, carrying, place.program.steps[1]);
    ExpectDenselyValid(*checker_, GraspState{}, place.program.steps[3]);
    const JointTrajectory& descent = place.program.steps[1].trajectory;
    EXPECT_LE((ToolPosition(Model(), descent.End()) - drop).norm(), 1e-6) << bin.color;
    for (int k = 0; k <= 100; ++k) {
      const JointVector qk = descent.Position(descent.duration() * k / 100.0);
      for (int j = 0; j < kNumJoints; ++j) {
        EXPECT_GE(qk[j], Model().joint(j).min + kJointMargin) << bin.color << " joint " << j;
        EXPECT_LE(qk[j], Model().joint(j).max - kJointMargin) << bin.color << " joint " << j;
      }
    }
    q = place.program.final_q;
    ++i;
  }
}

TEST_F(PickPlaceTest, DropBehindTheBaseSaysWhy) {
  // Behind the base (|atan2(y, x)| > 90 deg) is outside J1's range: the reason says so and the
  // ball stays held, to be placed elsewhere.
  MakeCell({{100, 75}});
  const PrimitiveSummary pick =
      primitives_->Pick(primitives_->options().camera_clear_q, ball_index_[0], kBallRadius);
  ASSERT_TRUE(pick.ok()) << pick.message;
  const Vector3d behind(-60.0, -170.0, Drop("red").z());
  const PrimitiveSummary place = primitives_->Place(pick.program.final_q, behind);
  EXPECT_EQ(place.termination, PrimitiveTermination::kNoApproach);
  EXPECT_NE(place.message.find("outside limits"), std::string::npos) << place.message;
  EXPECT_EQ(checker_->grasp().held_radius, kBallRadius);
  const PrimitiveSummary fallback = primitives_->Place(pick.program.final_q, Drop("orange"));
  EXPECT_TRUE(fallback.ok()) << fallback.message;
}

TEST_F(PickPlaceTest, FailuresSayWhy) {
  // Board x = 100 mm is the base axis (base y = 0); a ball at board y = 0 lies 0 mm in front of
  // the base, under the shoulder: no configuration within the limits is above it.
  MakeCell({{100, 0}, {100, 100}});
  const JointVector q = primitives_->options().camera_clear_q;
  const PrimitiveSummary under = primitives_->Pick(q, ball_index_[0], kBallRadius);
  EXPECT_EQ(under.termination, PrimitiveTermination::kNoApproach);
  EXPECT_NE(under.message.find("ball 0"), std::string::npos) << under.message;

  EXPECT_THROW(primitives_->Place(q, Drop("red")), Error);    // nothing held
  EXPECT_THROW(primitives_->Pick(q, 0, kBallRadius), Error);  // object 0 is the table
  EXPECT_THROW(primitives_->Pick(q, ball_index_[1], 0.0), Error);

  // A shelf just above a ball blocks the vertical approach.
  CollisionWorld world = testing::LabWorld();
  const Vector3d p = testing::LabCell().BallOnBoard(100, 100, kBallRadius);
  const int ball = world.AddBall("shelved ball", p, kBallRadius);
  Eigen::Isometry3d shelf = Eigen::Isometry3d::Identity();
  shelf.translation() = p + Vector3d(0, 0, 30);
  world.Add("shelf", ObjectKind::kObstacle, Box{shelf, Vector3d(40, 40, 2)});
  auto checker = std::make_shared<CollisionChecker>(Model(), std::move(world));
  PickPlacePlanner primitives(checker, MakePlanner(PlannerKind::kOmpl));
  const PrimitiveSummary shelved = primitives.Pick(q, ball, kBallRadius);
  EXPECT_EQ(shelved.termination, PrimitiveTermination::kNoApproach);
  EXPECT_NE(shelved.message.find("shelf"), std::string::npos) << shelved.message;
  EXPECT_EQ(checker->grasp().held_radius, 0.0);  // a failed pick holds nothing

  PickPlaceOptions bad;
  bad.approach_height_mm = 0.0;
  EXPECT_THROW(PickPlacePlanner(checker, MakePlanner(PlannerKind::kOmpl), bad), Error);
}

}  // namespace
}  // namespace pickplace::motion
