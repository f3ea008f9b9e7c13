// The arm's collision volumes and the bounds that continuous collision checking rests on: every
// point of a body stays within SweepRate and SweepLength of where it was, and within PlaneOffset
// of the arm plane. Checked on the RBE3001 and on a skewed arm with every offset the closed form
// allows, at random configurations, points and joint speeds; and the joints an arm-arm pair
// shares leave its distance unchanged.
#include "pickplace/motion/arm_collision_model.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "pickplace/testing/motion_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// Rounding in the pose and the Jacobian [mm, mm/rad].
constexpr double kTolerance = 1e-9;
constexpr double kHeldRadius = 12.0;  // [mm]
constexpr int kConfigurations = 300;
constexpr int kPointsPerBody = 20;

struct Arm {
  const char* name;
  RobotModel model;
};

std::vector<Arm> Arms() {
  return {{"rbe3001", RobotModel::Load()}, {"skewed", testing::SkewedArm()}};
}

constexpr ArmBody kBodies[] = {ArmBody::kColumn, ArmBody::kUpperArm, ArmBody::kForearm,
                               ArmBody::kGripper, ArmBody::kHeld};

Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Vector3d v(normal(rng), normal(rng), normal(rng));
  return v.normalized();
}

// Points on the body's surface: its extremes (capsule ends and box corners pushed out along the
// arm plane's normal, where the plane offset is reached) and random ones.
std::vector<Vector3d> SurfacePoints(const PosedArm& arm, ArmBody body, const Vector3d& normal,
                                    std::mt19937_64& rng) {
  std::vector<Vector3d> points;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Shape shape = arm.Body(body);
  if (const auto* c = std::get_if<Capsule>(&shape)) {
    for (const Vector3d& end : {c->a, c->b}) {
      points.push_back(end + c->radius * normal);
      points.push_back(end - c->radius * normal);
    }
    for (int i = 0; i < kPointsPerBody; ++i) {
      points.push_back(c->a + u(rng) * (c->b - c->a) + c->radius * RandomUnit(rng));
    }
  } else if (const auto* b = std::get_if<Box>(&shape)) {
    for (int corner = 0; corner < 8; ++corner) {
      const Vector3d sign((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0,
                          (corner & 4) ? 1.0 : -1.0);
      points.push_back(b->frame_T_box * sign.cwiseProduct(b->half_size));
    }
    for (int i = 0; i < kPointsPerBody; ++i) {
      const Vector3d inside(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1);
      points.push_back(b->frame_T_box * inside.cwiseProduct(b->half_size));
    }
  } else if (const auto* s = std::get_if<Sphere>(&shape)) {
    points.push_back(s->center + s->radius * normal);
    for (int i = 0; i < kPointsPerBody; ++i)
      points.push_back(s->center + s->radius * RandomUnit(rng));
  }
  return points;
}

// The arm plane at a pose: through the J1 axis, normal to the pitch axes.
struct ArmPlane {
  Vector3d origin, normal;
};
ArmPlane PlaneAt(const PosedArm& arm) {
  return {arm.frames[1].translation(), arm.frames[2].linear().col(2)};
}

// A point's distances from the three joint axes [mm] (zero for the joints that do not move it).
JointVector Levers(const PosedArm& arm, ArmBody body, const Vector3d& p) {
  const Eigen::Matrix3d J = arm.PointJacobian(body, p);  // column j = z_j x (p - o_j)
  return JointVector(J.col(0).norm(), J.col(1).norm(), J.col(2).norm());
}

TEST(ArmCollisionModelTest, PlaneOffsetBoundsEveryPointsDistanceFromTheArmPlaneTightly) {
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  for (const Arm& a : Arms()) {
    const ArmCollisionModel model(a.model);
    // The column, which J1 alone moves, has no bound (its base end is fixed).
    EXPECT_EQ(model.PlaneOffset(ArmBody::kColumn), std::numeric_limits<double>::infinity());
    for (ArmBody body : kBodies) {
      if (body == ArmBody::kColumn) continue;
      const double offset = model.PlaneOffset(body, kHeldRadius);
      ASSERT_TRUE(std::isfinite(offset)) << a.name << " " << ToString(body);
      double farthest = 0.0;
      for (int k = 0; k < kConfigurations; ++k) {
        const PosedArm arm = model.Pose(testing::RandomWithinLimits(a.model, rng), kHeldRadius);
        const ArmPlane plane = PlaneAt(arm);
        for (const Vector3d& p : SurfacePoints(arm, body, plane.normal, rng)) {
          const double distance = std::abs(plane.normal.dot(p - plane.origin));
          EXPECT_LE(distance, offset + kTolerance) << a.name << " " << ToString(body);
          farthest = std::max(farthest, distance);
        }
      }
      // Reached at the extremes (a larger offset would be a valid but looser bound).
      EXPECT_NEAR(farthest, offset, 1e-6) << a.name << " " << ToString(body);
    }
  }
}

TEST(ArmCollisionModelTest, SweepLengthBoundsEveryPointsSpeedAndItsCrossTermIsNeeded) {
  // |v|^2 <= (|w1| L1)^2 + 2 |w1| s P + P^2 with the point's own levers L and plane offset s.
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 1);
  std::uniform_real_distribution<double> speed(-1.0, 1.0);
  std::uniform_int_distribution<int> zeroed(0, 3);  // 0-2: that joint at rest; 3: none
  for (const Arm& a : Arms()) {
    const ArmCollisionModel model(a.model);
    int beyond_without_cross_term = 0, below_plain_sum = 0;
    for (int k = 0; k < kConfigurations; ++k) {
      const PosedArm arm = model.Pose(testing::RandomWithinLimits(a.model, rng), kHeldRadius);
      const ArmPlane plane = PlaneAt(arm);
      for (ArmBody body : kBodies) {
        for (const Vector3d& p : SurfacePoints(arm, body, plane.normal, rng)) {
          JointVector w(speed(rng), speed(rng), speed(rng));
          // One joint at rest now and then: J2 and J3 then push a point along one line, where
          // the bound is reached.
          if (const int j = zeroed(rng); j < kNumJoints) w[j] = 0.0;
          const double v = (arm.PointJacobian(body, p) * w).norm();
          const JointVector lever = Levers(arm, body, p);
          const double s = std::abs(plane.normal.dot(p - plane.origin));
          const double bound = ArmCollisionModel::SweepLength(lever, w.cwiseAbs(), s);
          EXPECT_LE(v, bound + kTolerance) << a.name << " " << ToString(body);
          const double yaw = lever[0] * std::abs(w[0]);
          const double pitch = lever[1] * std::abs(w[1]) + lever[2] * std::abs(w[2]);
          beyond_without_cross_term += v > std::hypot(yaw, pitch) + kTolerance;
          below_plain_sum += bound < 0.95 * (yaw + pitch);
        }
      }
    }
    // Without the cross term the bound would fail; and it is tighter than the plain sum.
    EXPECT_GT(beyond_without_cross_term, 100) << a.name;
    EXPECT_GT(below_plain_sum, 1000) << a.name;
  }
}

TEST(ArmCollisionModelTest, SharedJointsLeaveThePairsDistanceUnchanged) {
  // The non-adjacent pairs the motion check certifies: moving only the shared joints keeps their
  // distance, and (so the count is not too low to matter) moving the next joint changes it.
  constexpr std::array<std::array<ArmBody, 2>, 5> kPairs = {{
      {ArmBody::kGripper, ArmBody::kColumn},
      {ArmBody::kGripper, ArmBody::kUpperArm},
      {ArmBody::kForearm, ArmBody::kColumn},
      {ArmBody::kHeld, ArmBody::kColumn},
      {ArmBody::kHeld, ArmBody::kUpperArm},
  }};
  const ArmCollisionModel rbe(RobotModel::Load());
  EXPECT_EQ(rbe.SharedJoints(ArmBody::kGripper, ArmBody::kUpperArm), 2);
  EXPECT_EQ(rbe.SharedJoints(ArmBody::kGripper, ArmBody::kColumn), 1);  // on the J1 axis
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 3);
  std::uniform_real_distribution<double> turn(-1.0, 1.0);  // [rad]
  for (const Arm& a : Arms()) {
    const ArmCollisionModel model(a.model);
    for (const auto& [body, other] : kPairs) {
      const int shared = model.SharedJoints(body, other);
      EXPECT_EQ(shared, model.SharedJoints(other, body));
      int changed = 0;
      for (int i = 0; i < kConfigurations; ++i) {
        const JointVector q = testing::RandomWithinLimits(a.model, rng);
        const auto gap = [&](const JointVector& at) {
          const PosedArm arm = model.Pose(at, kHeldRadius);
          return ShapeGap(arm.Body(body), arm.Body(other));
        };
        JointVector moved = q;
        for (int j = 0; j < shared; ++j) moved[j] += turn(rng);
        EXPECT_NEAR(gap(moved), gap(q), kTolerance)
            << a.name << " " << ToString(body) << " vs " << ToString(other);
        if (shared < kNumJoints) {
          moved[shared] += turn(rng);
          changed += std::abs(gap(moved) - gap(q)) > 1e-3;
        }
      }
      EXPECT_GT(changed, kConfigurations / 10)
          << a.name << " " << ToString(body) << " vs " << ToString(other);
    }
  }
}

TEST(ArmCollisionModelTest, NoPointMovesFartherThanTheSweepLengthOfItsBody) {
  // Over straight joint-space motions, with the configuration-independent rates and offsets.
  constexpr int kMotions = 100;
  constexpr int kSteps = 200;         // arc length summed over this many chords
  constexpr double kMaxTravel = 0.8;  // per joint [rad]
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 2);
  std::uniform_real_distribution<double> step(-kMaxTravel, kMaxTravel);
  for (const Arm& a : Arms()) {
    const ArmCollisionModel model(a.model);
    double tightest = 0.0;
    for (int m = 0; m < kMotions; ++m) {
      const JointVector qa = testing::RandomWithinLimits(a.model, rng);
      const JointVector qb = qa + JointVector(step(rng), step(rng), step(rng));
      const PosedArm start = model.Pose(qa, kHeldRadius);
      for (ArmBody body : kBodies) {
        // The column's rate bounds it as a set (on the RBE3001 it turns in place about the J1
        // axis: rate 0), not its points' paths.
        if (body == ArmBody::kColumn) continue;
        const double bound =
            ArmCollisionModel::SweepLength(model.SweepRate(body, kHeldRadius), (qb - qa).cwiseAbs(),
                                           model.PlaneOffset(body, kHeldRadius));
        for (const Vector3d& p0 : SurfacePoints(start, body, PlaneAt(start).normal, rng)) {
          // The point in the body's own frame: T3 for the upper arm, T4 for the bodies J3 moves.
          const int frame = body == ArmBody::kUpperArm ? 3 : 4;
          const Vector3d local = start.frames[frame].inverse() * p0;
          double length = 0.0;
          Vector3d previous = p0;
          for (int i = 1; i <= kSteps; ++i) {
            const PosedArm at = model.Pose(qa + (qb - qa) * (double(i) / kSteps), kHeldRadius);
            const Vector3d p = at.frames[frame] * local;
            length += (p - previous).norm();
            previous = p;
          }
          EXPECT_LE(length, bound + kTolerance) << a.name << " " << ToString(body);
          if (bound > 0.0) tightest = std::max(tightest, length / bound);
        }
      }
    }
    // Not a vacuous bound.
    EXPECT_GT(tightest, 0.5) << a.name;
  }
}

}  // namespace
}  // namespace pickplace::motion
