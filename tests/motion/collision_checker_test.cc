// The collision checker: its distances agree with FCL's, the clearance gradient matches central
// differences, the continuous motion check agrees with dense sampling, and grasp states exempt
// and carry balls as documented.
#include "pickplace/motion/collision_checker.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "pickplace/core/error.h"
#include "pickplace/core/units.h"
#include "pickplace/core/yaml.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/testing/fcl_oracle.h"
#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;
using testing::Deg;

const RobotModel& Model() {
  static const RobotModel model = RobotModel::Load();
  return model;
}

// A cell of every shape kind: table, a box fixture, a cylinder mast, spheres and a tilted box.
CollisionWorld TestWorld() {
  CollisionWorld world;
  world.Add("table", ObjectKind::kTable, HalfSpace{Vector3d::UnitZ(), -6.0});
  Eigen::Isometry3d plate = Eigen::Isometry3d::Identity();
  plate.translation() = Vector3d(60, 0, -3);
  world.Add("plate", ObjectKind::kFixture, Box{plate, Vector3d(100, 130, 3)});
  Eigen::Isometry3d mast = Eigen::Isometry3d::Identity();
  mast.translation() = Vector3d(230, 0, 144);
  world.Add("mast", ObjectKind::kObstacle, Cylinder{mast, 12.0, 150.0});
  Eigen::Isometry3d tilted = Eigen::Isometry3d::Identity();
  tilted.linear() = Eigen::AngleAxisd(0.6, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  tilted.translation() = Vector3d(60, -150, 80);
  world.Add("tilted box", ObjectKind::kObstacle, Box{tilted, Vector3d(20, 15, 25)});
  world.Add("sphere", ObjectKind::kObstacle, Sphere{Vector3d(40, 140, 120), 20.0});
  world.AddBall("ball", Vector3d(120, 40, 10), 10.0);
  return world;
}

CollisionChecker Checker() { return CollisionChecker(Model(), TestWorld()); }

// The clearance at q as CollisionChecker defines it (nothing held), with FCL's distances to the
// world's bounded objects; half-spaces (which FCL cannot measure) and the arm-arm pairs by the
// library's closed forms.
double FclClearance(const CollisionChecker& checker, const JointVector& q) {
  const PosedArm arm = checker.arm().Pose(q);
  const ArmCollisionSpec& spec = Model().collision();
  double clearance = std::numeric_limits<double>::infinity();
  for (ArmBody body : {ArmBody::kUpperArm, ArmBody::kForearm, ArmBody::kGripper}) {
    const testing::FclShape fcl_body = testing::ToFcl(arm.Body(body));
    for (const CollisionObject& object : checker.world().objects) {
      const double d = std::holds_alternative<HalfSpace>(object.shape)
                           ? ShapeDistance(arm.Body(body), object.shape).distance
                           : testing::FclDistance(fcl_body, testing::ToFcl(object.shape));
      clearance = std::min(clearance, d - spec.clearance);
    }
  }
  for (const auto& [a, b] : {std::pair{ArmBody::kGripper, ArmBody::kColumn},
                             std::pair{ArmBody::kGripper, ArmBody::kUpperArm},
                             std::pair{ArmBody::kForearm, ArmBody::kColumn}}) {
    clearance =
        std::min(clearance, ShapeDistance(arm.Body(a), arm.Body(b)).distance - spec.self_clearance);
  }
  return clearance;
}

TEST(CollisionCheckerTest, FclAndPrimitivesAgree) {
  const CollisionChecker ours = Checker();
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  int separated = 0, agree = 0;
  for (int i = 0; i < 2000; ++i) {
    const JointVector q = testing::RandomWithinLimits(Model(), rng);
    const ClearanceReport a = ours.Clearance(q);
    const double fcl = FclClearance(ours, q);
    if (a.distance > 1e-3) {
      // GJK's estimate never lies below the true distance, and FCL's box-box GJK sometimes stops
      // early: at PICKPLACE_SEED=99 it gives 7.95 mm for the gripper against the tilted box at
      // q = (-1.0742, 1.2785, -1.5351) rad, where ours gives 5.8634 mm and the smallest point-box
      // distance over a 201 x 201 grid on each of the gripper's faces is 5.8645 mm. So ours may
      // lie below FCL's, never above, and the two agree to FCL's tolerance nearly always.
      EXPECT_LE(a.clearance, fcl + 1e-3)
          << q.transpose() << ": " << ours.Describe(a) << " / fcl: clearance " << fcl << " mm";
      if (std::abs(a.clearance - fcl) <= 1e-3) ++agree;
      ++separated;
    }
    // Away from the boundary both make the same call (q is within the limits).
    if (std::abs(a.clearance) > 1e-2) {
      EXPECT_EQ(ours.IsValid(q), fcl > 0.0) << q.transpose();
    }
  }
  EXPECT_GT(separated, 500);
  EXPECT_GE(agree, 0.99 * separated);
}

TEST(CollisionCheckerTest, ClearanceIsTheSmallestPairDistance) {
  const CollisionChecker checker = Checker();
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 1);
  for (int i = 0; i < 300; ++i) {
    const JointVector q = testing::RandomWithinLimits(Model(), rng);
    const ClearanceReport r = checker.Clearance(q);
    const PosedArm arm = checker.arm().Pose(q);
    const double margin = Model().collision().clearance;
    double best = INFINITY;
    for (ArmBody body : {ArmBody::kUpperArm, ArmBody::kForearm, ArmBody::kGripper}) {
      for (int o = 0; o < checker.world().size(); ++o) {
        best = std::min(
            best,
            ShapeDistance(arm.Body(body), checker.world().objects[o].shape).distance - margin);
      }
    }
    // Self pairs may decide instead; then they are smaller still.
    EXPECT_LE(r.clearance, best + 1e-9);
    if (r.object >= 0) {
      EXPECT_NEAR(r.clearance, best, 1e-9);
    }
    EXPECT_EQ(checker.IsValid(q), r.clearance > 0.0) << checker.Describe(r);
  }
}

TEST(CollisionCheckerTest, ClearanceGradientMatchesCentralDifferences) {
  const CollisionChecker checker = Checker();
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 2);
  int checked = 0;
  const double h = 1e-6;
  for (int i = 0; i < 500 && checked < 100; ++i) {
    const JointVector q = testing::RandomWithinLimits(Model(), rng);
    JointVector g;
    const double c = checker.ClearanceWithGradient(q, &g);
    if (c <= 0.5) continue;  // overlaps have no direction; stay clear of them
    // Where the deciding pair changes within h the clearance has a kink: skip those.
    const ClearanceReport r0 = checker.Clearance(q);
    JointVector numeric;
    bool smooth = true;
    for (int j = 0; j < kNumJoints; ++j) {
      JointVector dq = JointVector::Zero();
      dq[j] = h;
      const ClearanceReport plus = checker.Clearance(q + dq);
      const ClearanceReport minus = checker.Clearance(q - dq);
      smooth &= plus.body == r0.body && plus.object == r0.object && minus.body == r0.body &&
                minus.object == r0.object;
      numeric[j] = (plus.clearance - minus.clearance) / (2 * h);
    }
    if (!smooth) continue;
    EXPECT_LE((g - numeric).norm(), 1e-3 * std::max(1.0, numeric.norm()))
        << "q " << q.transpose() << ": " << g.transpose() << " vs " << numeric.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(CollisionCheckerTest, MotionCheckAgreesWithDenseSampling) {
  // A certified motion has no invalid sample; a motion with an invalid sample is not certified.
  const CollisionChecker checker = Checker();
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 3);
  int valid = 0, invalid = 0;
  // About 4 % of random valid pairs collide in between: enough pairs for 20 whatever the seed.
  for (int i = 0; i < 1000; ++i) {
    const JointVector a = testing::RandomWithinLimits(Model(), rng);
    const JointVector b = testing::RandomWithinLimits(Model(), rng);
    if (!checker.IsValid(a) || !checker.IsValid(b)) continue;
    double last_valid = -1.0;
    const bool certified = checker.IsMotionValid(a, b, &last_valid);
    // Without a prefix to report the pieces are visited breadth-first: the same verdict.
    EXPECT_EQ(checker.IsMotionValid(a, b), certified) << a.transpose() << " -> " << b.transpose();
    bool sampled = true;
    double first_invalid = 2.0;
    // Samples no more than a quarter degree apart in any joint.
    const int n = static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / DegToRad(0.25))) + 1;
    for (int k = 0; k <= n; ++k) {
      if (!checker.IsValid(a + (b - a) * (double(k) / n))) {
        sampled = false;
        first_invalid = double(k) / n;
        break;
      }
    }
    if (certified) {
      EXPECT_TRUE(sampled) << a.transpose() << " -> " << b.transpose();
      EXPECT_EQ(last_valid, 1.0);
      ++valid;
    } else {
      // The certified prefix ends before the first collision the samples see.
      EXPECT_LE(last_valid, first_invalid);
      invalid += !sampled;
    }
  }
  EXPECT_GT(valid, 20);
  EXPECT_GT(invalid, 20);
}

TEST(CollisionCheckerTest, GraspExemptsAndCarries) {
  // A ball inside the gripper housing at q collides with it...
  const JointVector q = Deg(10, 40, 10);
  CollisionWorld world = TestWorld();
  const Vector3d p_housing =
      CollisionChecker(Model(), world).arm().Pose(q).gripper.frame_T_box.translation();
  const int ball = world.AddBall("grasped ball", p_housing, 10.0);
  CollisionChecker checker(Model(), std::move(world));
  const ClearanceReport hit = checker.Clearance(q);
  ASSERT_LE(hit.clearance, 0.0);
  // ... unless the ball is exempt (being grasped).
  checker.set_grasp(GraspState{ball, 0.0});
  const ClearanceReport exempt = checker.Clearance(q);
  EXPECT_NE(exempt.object, ball);
  // Carried, the ball is a sphere at the tool point: the table is then closer.
  const JointVector high = Deg(0, 0, 0);
  checker.set_grasp(GraspState{});
  const double free_clearance = checker.Clearance(high).clearance;
  checker.set_grasp(GraspState{ball, 30.0});
  EXPECT_LT(checker.Clearance(high).clearance, free_clearance + 1e-9);
  // A deactivated object is ignored.
  checker.set_grasp(GraspState{});
  checker.SetObjectActive(ball, false);
  EXPECT_NE(checker.Clearance(q).object, ball);
  EXPECT_THROW(checker.set_grasp(GraspState{99, 0.0}), Error);
  EXPECT_THROW(checker.SetObjectActive(-1, false), Error);
  // Malformed shapes are named.
  CollisionWorld bad;
  bad.Add("negative sphere", ObjectKind::kObstacle, Sphere{Vector3d::Zero(), -1.0});
  try {
    CollisionChecker c(Model(), bad);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("negative sphere"), std::string::npos) << e.what();
  }
}

// A certified motion whose sampled clearance falls below this passed close to a collision [mm].
constexpr double kNearSelfCollision = 3.0;

TEST(CollisionCheckerTest, ArmArmMotionCheckAgreesWithDenseSampling) {
  // In an empty world only the arm-arm pairs decide: their bound counts only the joints the pair
  // does not share (ArmCollisionModel::SharedJoints). Random motions, and on the skewed arm (whose
  // elbow folds the gripper onto the upper arm within its limits) motions through a
  // self-collision; a certified one has no invalid sample.
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 4);
  std::normal_distribution<double> normal;
  for (const RobotModel& model : {Model(), testing::SkewedArm()}) {
    const CollisionChecker checker(model, CollisionWorld{});
    int valid = 0, near = 0, through = 0;
    for (int i = 0; i < 1000; ++i) {
      JointVector a = testing::RandomWithinLimits(model, rng);
      JointVector b = testing::RandomWithinLimits(model, rng);
      if (!checker.IsValid(a)) {
        // From a self-collision, out to a valid end each way along a random direction.
        const JointVector step =
            DegToRad(1.0) * JointVector(normal(rng), normal(rng), normal(rng)).normalized();
        b = a;
        while (model.WithinLimits(a) && !checker.IsValid(a)) a -= step;
        while (model.WithinLimits(b) && !checker.IsValid(b)) b += step;
      }
      if (!model.WithinLimits(a) || !model.WithinLimits(b)) continue;
      if (!checker.IsValid(a) || !checker.IsValid(b)) continue;
      const bool certified = checker.IsMotionValid(a, b);
      const int n = static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / DegToRad(0.25))) + 1;
      double lowest = std::numeric_limits<double>::infinity();  // smallest sampled clearance [mm]
      for (int k = 0; k <= n && lowest > 0.0; ++k) {
        lowest = std::min(lowest, checker.Clearance(a + (b - a) * (double(k) / n)).clearance);
      }
      if (certified) {
        EXPECT_GT(lowest, 0.0) << model.name() << ": " << a.transpose() << " -> " << b.transpose();
        ++valid;
        near += lowest < kNearSelfCollision;
      } else {
        through += lowest <= 0.0;
      }
    }
    EXPECT_GE(valid, 100) << model.name();
    EXPECT_GE(near, 10) << model.name();  // certified within a few mm of touching
    if (model.name() == "skewed") {
      EXPECT_GE(through, 10);
    }
  }
}

TEST(CollisionCheckerTest, WithoutSelfCollisionOnlyTheWorldAndTheLimitsCount) {
  // In an empty world only arm-arm pairs and the limits can make a configuration invalid.
  CollisionOptions no_self;
  no_self.self_collision = false;
  const CollisionChecker full(Model(), CollisionWorld{});
  const CollisionChecker world_only(Model(), CollisionWorld{}, no_self);
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  int self_colliding = 0;
  for (int i = 0; i < 2000; ++i) {
    const JointVector q = testing::RandomWithinLimits(Model(), rng);
    EXPECT_TRUE(world_only.IsValid(q));
    if (full.IsValid(q)) continue;
    ++self_colliding;
    EXPECT_LT(full.Clearance(q).object, 0);  // an arm-arm pair decided it
  }
  EXPECT_GT(self_colliding, 0);  // the folded arm's gripper meets the column or upper arm
  EXPECT_FALSE(world_only.IsValid(Model().UpperLimits() + JointVector::Constant(0.1)));
  // With a world, the world still counts.
  CollisionWorld table;
  table.Add("table", ObjectKind::kTable, HalfSpace{Vector3d::UnitZ(), 500.0});
  EXPECT_FALSE(CollisionChecker(Model(), table, no_self).IsValid(JointVector::Zero()));
}

}  // namespace
}  // namespace pickplace::motion

namespace pickplace::motion {
namespace {

TEST(ArmCollisionSpecTest, RobotFileSectionIsReadAndValidated) {
  const ArmCollisionSpec& c = Model().collision();
  EXPECT_EQ(c.clearance, 3.0);
  EXPECT_EQ(c.self_clearance, 2.0);
  EXPECT_EQ(c.column_radius, 38.0);
  EXPECT_EQ(c.upper_arm_radius, 17.0);
  EXPECT_EQ(c.forearm_radius, 17.0);
  EXPECT_EQ(c.forearm_end, -34.0);
  EXPECT_EQ(c.gripper_center, Vector3d(-34, 0, 0));
  EXPECT_EQ(c.gripper_size, Vector3d(46, 40, 58));
  // Malformed values name the field and the value.
  const std::string good = testing::kSkewedArmYaml;
  const auto load_with = [&](const std::string& from, const std::string& to) {
    std::string yaml = good;
    const size_t at = yaml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    yaml.replace(at, from.size(), to);
    return RobotModel::FromYaml(YamlNode::LoadString(yaml, "arm.yaml"));
  };
  for (const auto& [from, to, field] : std::vector<std::array<std::string, 3>>{
           {"forearm_radius_mm: 10", "forearm_radius_mm: -1", "collision.forearm_radius_mm"},
           {"clearance_mm: 2", "clearance_mm: -2", "collision.clearance_mm"},
           {"size_mm: [30, 20, 25]", "size_mm: [30, 0, 25]", "collision.gripper_box.size_mm[1]"},
           {"column_radius_mm: 20", "column_radius: 20", "column_radius_mm"},
       }) {
    try {
      load_with(from, to);
      ADD_FAILURE() << "no exception for " << to;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("arm.yaml"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pickplace::motion
