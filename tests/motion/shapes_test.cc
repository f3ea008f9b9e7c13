#include "pickplace/motion/shape_distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pickplace/testing/test_support.h"

namespace pickplace::motion {
namespace {

using Eigen::Vector3d;

// A separated pair's distance is certified when the witness points lie on their shapes, are
// `distance` apart, and the slab between the planes through them (normal along their
// difference) separates the shapes: then no closer pair exists (convexity).
constexpr double kWitnessTolerance = 1e-6;  // [mm]
// GJK converges to kGjkTolerance; the certificate allows a few times that.
constexpr double kCertificateTolerance = 1e-5;  // [mm]

// Independent of the library: the largest value of n . x over each shape.
double MaxAlong(const Shape& shape, const Vector3d& n) {
  struct Visitor {
    const Vector3d& n;
    double operator()(const Sphere& s) const { return n.dot(s.center) + s.radius * n.norm(); }
    double operator()(const Capsule& c) const {
      return std::max(n.dot(c.a), n.dot(c.b)) + c.radius * n.norm();
    }
    double operator()(const Box& b) const {
      const Vector3d local = b.frame_T_box.linear().transpose() * n;
      return n.dot(b.frame_T_box.translation()) + local.cwiseAbs().dot(b.half_size);
    }
    double operator()(const Cylinder& c) const {
      const Vector3d local = c.frame_T_cylinder.linear().transpose() * n;
      return n.dot(c.frame_T_cylinder.translation()) + c.radius * std::hypot(local.x(), local.y()) +
             c.half_length * std::abs(local.z());
    }
    double operator()(const HalfSpace& h) const {
      // Bounded only along the normal itself.
      const double along = n.dot(h.normal);
      if ((n - along * h.normal).norm() > 1e-12 || along < 0.0) return INFINITY;
      return along * h.offset;
    }
  };
  return std::visit(Visitor{n}, shape);
}

// Whether p lies in the shape, to a tolerance.
bool Contains(const Shape& shape, const Vector3d& p, double tol) {
  struct Visitor {
    const Vector3d& p;
    double tol;
    bool operator()(const Sphere& s) const { return (p - s.center).norm() <= s.radius + tol; }
    bool operator()(const Capsule& c) const {
      const Vector3d ab = c.b - c.a;
      const double t = std::clamp((p - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      return (p - c.a - t * ab).norm() <= c.radius + tol;
    }
    bool operator()(const Box& b) const {
      const Vector3d local = b.frame_T_box.inverse() * p;
      return (local.cwiseAbs() - b.half_size).maxCoeff() <= tol;
    }
    bool operator()(const Cylinder& c) const {
      const Vector3d local = c.frame_T_cylinder.inverse() * p;
      return std::hypot(local.x(), local.y()) <= c.radius + tol &&
             std::abs(local.z()) <= c.half_length + tol;
    }
    bool operator()(const HalfSpace& h) const { return h.normal.dot(p) <= h.offset + tol; }
  };
  return std::visit(Visitor{p, tol}, shape);
}

Eigen::Isometry3d RandomPose(std::mt19937_64& rng, double extent) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> position(-extent, extent);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  q.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Vector3d(position(rng), position(rng), position(rng));
  return pose;
}

// A random shape of each kind (kind 0..4) within about +-extent of the origin.
Shape RandomShape(int kind, std::mt19937_64& rng, double extent) {
  std::uniform_real_distribution<double> size(2.0, 40.0);
  const Eigen::Isometry3d pose = RandomPose(rng, extent);
  switch (kind) {
    case 0:
      return Sphere{pose.translation(), size(rng)};
    case 1:
      return Capsule{pose.translation(), pose * Vector3d(size(rng) * 2.0, 0, 0), size(rng) * 0.5};
    case 2:
      return Box{pose, Vector3d(size(rng), size(rng), size(rng))};
    case 3:
      return Cylinder{pose, size(rng), size(rng)};
    default:
      return HalfSpace{pose.linear().col(2), pose.translation().dot(pose.linear().col(2))};
  }
}

void ExpectCertified(const Shape& a, const Shape& b, const ShapeDistanceResult& r) {
  ASSERT_GT(r.distance, 0.0);
  EXPECT_TRUE(Contains(a, r.point_a, kWitnessTolerance));
  EXPECT_TRUE(Contains(b, r.point_b, kWitnessTolerance));
  EXPECT_NEAR((r.point_a - r.point_b).norm(), r.distance, kCertificateTolerance);
  const Vector3d n = (r.point_a - r.point_b).normalized();
  EXPECT_NEAR((r.normal - n).norm(), 0.0, 1e-6);
  // Every point of a lies at or beyond the plane through point_a, every point of b at or before
  // the plane through point_b.
  EXPECT_GE(-MaxAlong(a, -n), n.dot(r.point_a) - kCertificateTolerance);
  EXPECT_LE(MaxAlong(b, n), n.dot(r.point_b) + kCertificateTolerance);
}

// Overlapping convex shapes have no separating direction: for every n, max over b of n.x is at
// least min over a of n.x. Sampled directions catch a false "overlap" of separated shapes.
void ExpectNoSeparatingDirection(const Shape& a, const Shape& b, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  for (int k = 0; k < 500; ++k) {
    const Vector3d n = Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double gap = -MaxAlong(a, -n) - MaxAlong(b, n);
    EXPECT_LE(gap, 1e-6) << "direction " << n.transpose();
  }
}

TEST(ShapesTest, DistancesOfRandomPairsAreCertified) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  int separated = 0;
  int overlapping = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int kind_a = trial % 4;  // the arm's side: never a half-space
    const int kind_b = (trial / 4) % 5;
    const Shape a = RandomShape(kind_a, rng, 60.0);
    const Shape b = RandomShape(kind_b, rng, 60.0);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " kinds " << kind_a << " " << kind_b);
    const ShapeDistanceResult r = ShapeDistance(a, b);
    const ShapeDistanceResult swapped = ShapeDistance(b, a);
    EXPECT_NEAR(r.distance, swapped.distance, 1e-9);
    // The distance alone is the same number, in either order.
    EXPECT_EQ(ShapeGap(a, b), r.distance);
    EXPECT_EQ(ShapeGap(b, a), swapped.distance);
    if (r.distance > 0.0) {
      ++separated;
      ExpectCertified(a, b, r);
      ExpectCertified(b, a, swapped);
    } else {
      ++overlapping;
      ExpectNoSeparatingDirection(a, b, rng);
    }
    if (::testing::Test::HasFailure()) return;
  }
  // Both outcomes were exercised.
  EXPECT_GT(separated, 1000);
  EXPECT_GT(overlapping, 500);
}

TEST(ShapesTest, KnownAnswers) {
  // Spheres 30 apart centre to centre, radii 5 and 10.
  EXPECT_DOUBLE_EQ(
      ShapeDistance(Sphere{Vector3d(0, 0, 0), 5}, Sphere{Vector3d(30, 0, 0), 10}).distance, 15.0);
  // Signed when overlapping: 20 apart, radii 15 + 10 -> -5.
  EXPECT_DOUBLE_EQ(
      ShapeDistance(Sphere{Vector3d(0, 0, 0), 15}, Sphere{Vector3d(20, 0, 0), 10}).distance, -5.0);
  // A capsule lying 20 above a table with radius 5: 15; dipping 3 into it: -3.
  const HalfSpace table{Vector3d::UnitZ(), 0.0};
  EXPECT_DOUBLE_EQ(
      ShapeDistance(Capsule{Vector3d(0, 0, 20), Vector3d(50, 0, 30), 5}, table).distance, 15.0);
  EXPECT_DOUBLE_EQ(
      ShapeDistance(Capsule{Vector3d(0, 0, 2), Vector3d(50, 0, 30), 5}, table).distance, -3.0);
  // A unit-free box (half 10) rotated 45 deg about z: its corner is 10 sqrt(2) from the centre.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitZ()).toRotationMatrix();
  const Box box{pose, Vector3d(10, 10, 10)};
  EXPECT_NEAR(ShapeDistance(Sphere{Vector3d(30, 0, 0), 2}, box).distance,
              30.0 - 10.0 * std::sqrt(2.0) - 2.0, 1e-12);
  // A point inside the box, 3 from the nearest face: -3 minus the radius.
  EXPECT_NEAR(ShapeDistance(Sphere{Vector3d(0, 0, 7), 1},
                            Box{Eigen::Isometry3d::Identity(), Vector3d(10, 10, 10)})
                  .distance,
              -4.0, 1e-12);
  // Box against box, edge to face: the second box 25 along x, both half 10, the first turned
  // 45 deg: gap 25 - 10 - 10 sqrt(2).
  Eigen::Isometry3d other = Eigen::Isometry3d::Identity();
  other.translation() = Vector3d(35, 0, 0);
  EXPECT_NEAR(ShapeDistance(box, Box{other, Vector3d(10, 10, 10)}).distance,
              25.0 - 10.0 * std::sqrt(2.0), 1e-6);
  // A cylinder (radius 12, axis z) and a sphere beside its middle: 40 - 12 - 5.
  EXPECT_NEAR(
      ShapeDistance(Sphere{Vector3d(40, 0, 0), 5}, Cylinder{Eigen::Isometry3d::Identity(), 12, 100})
          .distance,
      23.0, 1e-6);
  // Parallel capsules 30 apart, radii 4 and 6.
  EXPECT_NEAR(ShapeDistance(Capsule{Vector3d(0, 0, 0), Vector3d(100, 0, 0), 4},
                            Capsule{Vector3d(20, 30, 0), Vector3d(60, 30, 0), 6})
                  .distance,
              20.0, 1e-12);
}

TEST(ShapesTest, ABoxOverAPlateIsItsLowestCornersHeight) {
  // The gripper over the board: the distance is the height of the box's lowest corner above the
  // plate's top face (a face-vertex pair), exactly, and certified.
  std::mt19937_64 rng(pickplace::testing::TestSeed() + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3d plate_half(100, 100, 5);
  const Vector3d box_half(23, 20, 29);
  for (int trial = 0; trial < 1000; ++trial) {
    SCOPED_TRACE(trial);
    const Eigen::Isometry3d plate_pose = RandomPose(rng, 60.0);
    // Any orientation; the centre over the plate, far enough inside that every corner is over it
    // (the box reaches 42 mm from its centre), and 0.01-50 mm of air under its lowest corner.
    Eigen::Isometry3d in_plate = RandomPose(rng, 0.0);
    const double reach =
        (in_plate.linear().transpose() * Vector3d::UnitZ()).cwiseAbs().dot(box_half);
    const double air = 0.01 + 25.0 * (1.0 + u(rng));
    in_plate.translation() = Vector3d(50 * u(rng), 50 * u(rng), plate_half.z() + reach + air);
    const Box plate{plate_pose, plate_half};
    const Box box{plate_pose * in_plate, box_half};
    const ShapeDistanceResult r = ShapeDistance(box, plate);
    EXPECT_NEAR(r.distance, air, 1e-9);
    ExpectCertified(box, plate, r);
    EXPECT_NEAR(ShapeDistance(plate, box).distance, air, 1e-9);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(ShapesTest, BoundingSpheresContainTheirShapes) {
  std::mt19937_64 rng(pickplace::testing::TestSeed());
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 400; ++trial) {
    const Shape shape = RandomShape(trial % 4, rng, 50.0);
    const Sphere bound = BoundingSphere(shape);
    for (int k = 0; k < 50; ++k) {
      const Vector3d n = Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      EXPECT_LE(MaxAlong(shape, n), n.dot(bound.center) + bound.radius + 1e-9);
    }
  }
}

}  // namespace
}  // namespace pickplace::motion
