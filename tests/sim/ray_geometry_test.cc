#include "pickplace/sim/ray_geometry.h"

#include <gtest/gtest.h>

#include <random>

#include "pickplace/testing/test_support.h"

namespace pickplace::sim {
namespace {

constexpr int kCases = 2000;
constexpr double kTolMm = 1e-9;
// Distance-field march along the ray to find the first contact independently [mm].
constexpr double kMarchStopMm = 1e-10;

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Signed distances of the primitives (negative inside), for a sphere-traced reference.
double Sdf(const Sphere& s, const Eigen::Vector3d& p) { return (p - s.center).norm() - s.radius; }
double Sdf(const Capsule& c, const Eigen::Vector3d& p) {
  return DistanceToSegment(p, c.a, c.b) - c.radius;
}
double Sdf(const Box& b, const Eigen::Vector3d& p_frame) {
  const Eigen::Vector3d p = b.frame_T_box.inverse() * p_frame;
  const Eigen::Vector3d q = p.cwiseAbs() - b.half_size;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}
double Sdf(const Cylinder& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = c.EndA();
  const Eigen::Vector3d b = c.EndB();
  const Eigen::Vector3d axis = (b - a).normalized();
  const double len = (b - a).norm();
  const double along = (p - a).dot(axis);
  const double radial = (p - a - along * axis).norm();
  const Eigen::Vector2d d(radial - c.radius, std::abs(along - 0.5 * len) - 0.5 * len);
  return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm();
}

template <typename Shape>
std::optional<double> March(const Ray& ray, const Shape& shape) {
  double t = 0.0;
  for (int i = 0; i < 100000 && t < 1e4; ++i) {
    const double d = Sdf(shape, ray.At(t));
    if (d < kMarchStopMm) return t;
    t += d;
  }
  return std::nullopt;
}

struct RandomScene {
  explicit RandomScene(uint64_t seed) : rng(seed) {}
  double U(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  Eigen::Vector3d V(double r) { return {U(-r, r), U(-r, r), U(-r, r)}; }
  // A ray from outside that aims near `target`.
  Ray RayToward(const Eigen::Vector3d& target, double spread) {
    Ray ray;
    ray.origin = target + Eigen::Vector3d(U(-1, 1), U(-1, 1), U(-1, 1)).normalized() * 200.0;
    ray.direction = (target + V(spread) - ray.origin).normalized();
    return ray;
  }
  std::mt19937_64 rng;
};

template <typename Shape, typename Intersect>
void CheckAgainstMarch(const char* name, uint64_t seed, Shape (*make)(RandomScene&),
                       Intersect intersect) {
  SCOPED_TRACE(name);
  RandomScene r(seed);
  int hits = 0;
  for (int i = 0; i < kCases; ++i) {
    const Shape shape = make(r);
    const Ray ray = r.RayToward(Eigen::Vector3d::Zero(), 25.0);
    RayHit hit;
    const bool got = intersect(ray, shape, 0.0, 1e9, &hit);
    const std::optional<double> ref = March(ray, shape);
    ASSERT_EQ(got, ref.has_value()) << "case " << i;
    if (!got) continue;
    ++hits;
    EXPECT_NEAR(hit.t, *ref, 1e-6) << "case " << i;
    const Eigen::Vector3d p = ray.At(hit.t);
    EXPECT_NEAR(Sdf(shape, p), 0.0, 1e-7) << "case " << i;
    // The outward normal is the distance field's gradient.
    constexpr double h = 1e-5;
    Eigen::Vector3d grad;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[k] = h;
      grad[k] = (Sdf(shape, p + e) - Sdf(shape, p - e)) / (2 * h);
    }
    EXPECT_NEAR(hit.normal.norm(), 1.0, kTolMm);
    EXPECT_GT(hit.normal.dot(grad.normalized()), 1.0 - 1e-4) << "case " << i;
    // A window that ends before the hit sees nothing.
    RayHit none;
    EXPECT_FALSE(intersect(ray, shape, 0.0, hit.t - 1e-6, &none));
  }
  // The rays aim at the shapes: most of them hit, some miss.
  EXPECT_GT(hits, kCases / 10);
  EXPECT_LT(hits, kCases);
}

Eigen::Isometry3d RandomPose(RandomScene& r) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(r.U(-1, 1), r.U(-1, 1), r.U(-1, 1), r.U(-1, 1))
                   .normalized()
                   .toRotationMatrix();
  t.translation() = r.V(10);
  return t;
}

TEST(RayGeometryTest, SphereAgreesWithDistanceFieldMarch) {
  CheckAgainstMarch<Sphere>(
      "sphere", testing::TestSeed(),
      +[](RandomScene& r) {
        return Sphere{r.V(10), r.U(5, 30)};
      },
      IntersectSphere);
}

TEST(RayGeometryTest, CapsuleAgreesWithDistanceFieldMarch) {
  CheckAgainstMarch<Capsule>(
      "capsule", testing::TestSeed() + 1,
      +[](RandomScene& r) {
        return Capsule{r.V(30), r.V(30), r.U(3, 20)};
      },
      IntersectCapsule);
}

TEST(RayGeometryTest, CylinderAgreesWithDistanceFieldMarch) {
  CheckAgainstMarch<Cylinder>(
      "cylinder", testing::TestSeed() + 2,
      +[](RandomScene& r) { return Cylinder::Between(r.V(30), r.V(30), r.U(3, 20)); },
      IntersectCylinder);
}

TEST(RayGeometryTest, BoxAgreesWithDistanceFieldMarch) {
  CheckAgainstMarch<Box>(
      "box", testing::TestSeed() + 3,
      +[](RandomScene& r) {
        return Box{RandomPose(r), Eigen::Vector3d(r.U(2, 30), r.U(2, 30), r.U(2, 30))};
      },
      IntersectBox);
}

TEST(RayGeometryTest, RayAlongCapsuleAxisHitsTheCap) {
  const Capsule c{{0, 0, 0}, {0, 0, 50}, 5};
  const Ray ray{{0, 0, -100}, {0, 0, 1}};
  RayHit hit;
  ASSERT_TRUE(IntersectCapsule(ray, c, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 95.0, kTolMm);
  EXPECT_NEAR(hit.normal.z(), -1.0, kTolMm);
  const Cylinder cyl = Cylinder::Between({0, 0, 0}, {0, 0, 50}, 5);
  ASSERT_TRUE(IntersectCylinder(ray, cyl, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 100.0, kTolMm);
}

TEST(RayGeometryTest, PlaneHitsFromBothSidesAndFacesTheRay) {
  RayHit hit;
  ASSERT_TRUE(IntersectPlane({{0, 0, 10}, {0, 0, -1}}, {0, 0, 1}, 2.0, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 8.0, kTolMm);
  EXPECT_NEAR(hit.normal.z(), 1.0, kTolMm);
  ASSERT_TRUE(IntersectPlane({{0, 0, -10}, {0, 0, 1}}, {0, 0, 1}, 2.0, 0, 1e9, &hit));
  EXPECT_NEAR(hit.t, 12.0, kTolMm);
  EXPECT_NEAR(hit.normal.z(), -1.0, kTolMm);
  EXPECT_FALSE(IntersectPlane({{0, 0, 10}, {1, 0, 0}}, {0, 0, 1}, 2.0, 0, 1e9, &hit));
}

TEST(RayGeometryTest, BoundingSpheresContainTheirShapes) {
  RandomScene r(testing::TestSeed() + 4);
  for (int i = 0; i < 200; ++i) {
    const Capsule c{r.V(30), r.V(30), r.U(1, 10)};
    const Box b{RandomPose(r), Eigen::Vector3d(r.U(1, 20), r.U(1, 20), r.U(1, 20))};
    const Cylinder y = Cylinder::Between(r.V(30), r.V(30), r.U(1, 10));
    const Sphere sc = cell::BoundingSphere(c), sb = cell::BoundingSphere(b),
                 sy = cell::BoundingSphere(y);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d p = r.V(60);
      if (Sdf(c, p) <= 0) {
        EXPECT_LE((p - sc.center).norm(), sc.radius + kTolMm);
      }
      if (Sdf(b, p) <= 0) {
        EXPECT_LE((p - sb.center).norm(), sb.radius + kTolMm);
      }
      if (Sdf(y, p) <= 0) {
        EXPECT_LE((p - sy.center).norm(), sy.radius + kTolMm);
      }
    }
  }
}

}  // namespace
}  // namespace pickplace::sim
