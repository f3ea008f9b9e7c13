// One test body for every camera model (typed tests over CameraModels): round trips over the
// whole valid field of view, analytic Jacobians against central differences and against Jets,
// Jet against double, the domain limits; then each model against its reference: OpenCV for kb4
// and pinhole, MATLAB's numbers and an independent polynomial root solver for Scaramuzza.
#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>
#include <unsupported/Eigen/Polynomials>
#include <vector>

#include "pickplace/camera/camera_models.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::camera {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kImageWidth = 800;
constexpr int kImageHeight = 600;
// Random parameter sets per model and test; each is checked on thousands of points.
constexpr int kNumRandomModels = 12;

// Realistic parameters for each model: the lab lens (or a lens like it) and random variations
// around it, all valid.
template <typename Model>
struct ModelCase;

template <>
struct ModelCase<KannalaBrandt4<double>> {
  using Params = KannalaBrandt4<double>::Params;
  // Typical size of each parameter, for finite-difference steps.
  static Params Scales() {
    Params p;
    p << 500, 500, 400, 300, 0.1, 0.05, 0.01, 0.002;
    return p;
  }
  static Params Nominal() {
    Params p;
    p << 568.2, 569.1, 401.3, 302.6, -0.052, 0.011, -0.0031, 0.00042;
    return p;
  }
  static Params Random(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double f = 450.0 + 200.0 * u(rng);
    Params p;
    p << f, f * (1.0 + 0.02 * u(rng)), 399.5 + 20.0 * u(rng), 299.5 + 20.0 * u(rng), 0.1 * u(rng),
        0.05 * u(rng), 0.01 * u(rng), 0.002 * u(rng);
    return p;
  }
};

template <>
struct ModelCase<Scaramuzza<double>> {
  using Params = Scaramuzza<double>::Params;
  static Params Scales() {
    constexpr double kA0 = 880.0;  // a_i scale as a0^(1 - i)
    Params p;
    p << kA0, 1.0 / kA0, 1.0 / (kA0 * kA0), 1.0 / (kA0 * kA0 * kA0), 400, 300, 1, 1, 1;
    return p;
  }
  static Params Nominal() {
    Params p;  // MATLAB's calibration of the lab camera, 0-based centre
    p << 880.2157293357864, -0.0006773908341204888, 2.6109319807089123e-07, -8.466936624575033e-10,
        475.7495399809116, 303.84101743762136, 1.0, 0.0, 0.0;
    return p;
  }
  static Params Random(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    // In units of a0: f(a0 x) / a0 = 1 + b2 x^2 + b3 x^3 + b4 x^4.
    const double a0 = 800.0 + 200.0 * u(rng);
    const double b2 = -0.5 + 0.3 * u(rng);
    const double b3 = 0.3 * u(rng);
    const double b4 = -0.25 + 0.35 * u(rng);
    Params p;
    p << a0, b2 / a0, b3 / (a0 * a0), b4 / (a0 * a0 * a0), 399.5 + 20.0 * u(rng),
        299.5 + 20.0 * u(rng), 1.0 + 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng);
    return p;
  }
};

template <>
struct ModelCase<PinholeRadtan<double>> {
  using Params = PinholeRadtan<double>::Params;
  static Params Scales() {
    Params p;
    p << 500, 500, 400, 300, 0.3, 0.1, 0.002, 0.002, 0.05;
    return p;
  }
  static Params Nominal() {
    Params p;  // a wide-angle lens with strong barrel distortion
    p << 512.4, 513.0, 398.7, 301.1, -0.31, 0.12, 0.0011, -0.00052, -0.021;
    return p;
  }
  static Params Random(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double f = 500.0 + 200.0 * u(rng);
    Params p;
    p << f, f * (1.0 + 0.02 * u(rng)), 399.5 + 20.0 * u(rng), 299.5 + 20.0 * u(rng),
        -0.15 + 0.25 * u(rng), 0.05 + 0.15 * u(rng), 0.002 * u(rng), 0.002 * u(rng), 0.05 * u(rng);
    return p;
  }
};

// True when every pixel of the image border has a valid ray, as for any real camera.
template <typename Model>
bool SeesWholeImage(const Model& model) {
  constexpr int kStepPx = 10;
  Eigen::Vector3d ray;
  for (int x = 0; x <= kImageWidth; x += kStepPx) {
    for (double y : {-0.5, kImageHeight - 0.5}) {
      if (!model.Unproject(Eigen::Vector2d(x - 0.5, y), &ray)) return false;
    }
  }
  for (int y = 0; y <= kImageHeight; y += kStepPx) {
    for (double x : {-0.5, kImageWidth - 0.5}) {
      if (!model.Unproject(Eigen::Vector2d(x, y - 0.5), &ray)) return false;
    }
  }
  return true;
}

// The nominal model followed by kNumRandomModels random ones that see their whole image.
template <typename Model>
std::vector<typename Model::Params> TestParams(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<typename Model::Params> params = {ModelCase<Model>::Nominal()};
  while (static_cast<int>(params.size()) <= kNumRandomModels) {
    const typename Model::Params candidate = ModelCase<Model>::Random(rng);
    if (SeesWholeImage(Model(candidate))) params.push_back(candidate);
  }
  return params;
}

// A ray at incidence angle theta and azimuth phi, scaled to `depth` along it.
Eigen::Vector3d Ray(double theta, double phi, double depth = 1.0) {
  return depth * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                 std::cos(theta));
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

template <typename Model>
class CameraModelTest : public ::testing::Test {};

template <typename List>
struct ToGtestTypes;
template <template <typename> class... Models>
struct ToGtestTypes<CameraModelList<Models...>> {
  using Type = ::testing::Types<Models<double>...>;
};
using ModelTypes = ToGtestTypes<CameraModels>::Type;

class ModelNames {
 public:
  template <typename Model>
  static std::string GetName(int) {
    return std::string(Model::kName);
  }
};
TYPED_TEST_SUITE(CameraModelTest, ModelTypes, ModelNames);

// The angles up to which the round trips are tested: the whole valid field of view, up to a
// sliver at its edge where the inverse becomes infinitely sensitive (d theta_d / d theta -> 0).
constexpr double kEdgeFraction = 0.999;
constexpr int kThetaSteps = 200;
constexpr int kPhiSteps = 72;
// Round trip tolerances: pixels are well conditioned everywhere; ray angles lose precision near
// the edge of the field of view, in proportion to the inverse's sensitivity.
constexpr double kPixelRoundTripTolerance = 1e-9;  // [px], on the image
// Far outside the image the polynomials cancel (terms of hundreds of px summing to a few).
// Towards 90 degrees a pinhole's pixels run to 1e9 px, and only relative precision is left.
constexpr double kPixelRoundTripToleranceOutside = 1e-8;  // [px]
constexpr double kPixelRelativeToleranceOutside = 1e-13;

// Rounding of a ray's direction [rad]: a few ulps, times up to ~30 for the cancellation in the
// models' polynomials far out (terms of 800 px summing to 30); and the pixel step that probes
// how fast the ray turns.
constexpr double kRayRounding = 1e-14;
constexpr double kProbePx = 1e-3;

// How far a pixel moves per radian of its ray in the least sensitive direction: 1 / the smallest
// singular value of d ray / d uv, by one-sided differences (the edge may be on one side).
template <typename Model>
double PixelsPerRadian(const Model& model, const Eigen::Vector2d& uv, const Eigen::Vector3d& ray) {
  Eigen::Matrix<double, 3, 2> d_ray;
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Vector2d probe = Eigen::Vector2d::Zero();
    probe[axis] = kProbePx;
    Eigen::Vector3d ray_next;
    if (!model.Unproject(uv + probe, &ray_next)) {
      probe = -probe;
      if (!model.Unproject(uv + probe, &ray_next)) return internal::kInfinity;
    }
    d_ray.col(axis) = (ray_next - ray) / probe[axis];
  }
  const Eigen::Matrix2d gram = d_ray.transpose() * d_ray;
  const double mean = 0.5 * (gram(0, 0) + gram(1, 1));
  const double spread = std::hypot(0.5 * (gram(0, 0) - gram(1, 1)), gram(0, 1));
  return 1.0 / std::sqrt(std::max(mean - spread, 1e-300));
}

bool InImage(const Eigen::Vector2d& uv) {
  return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() <= kImageWidth - 0.5 &&
         uv.y() <= kImageHeight - 0.5;
}
double PixelTolerance(const Eigen::Vector2d& uv) {
  return InImage(uv) ? kPixelRoundTripTolerance
                     : kPixelRoundTripToleranceOutside + kPixelRelativeToleranceOutside * uv.norm();
}
constexpr double kRayRoundTripTolerance = 1e-9;  // [rad], scaled by the sensitivity below

TYPED_TEST(CameraModelTest, RaysRoundTripOverTheValidFieldOfView) {
  using Model = TypeParam;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  for (const auto& params : TestParams<Model>(seed)) {
    const Model model(params);
    const double theta_max = model.MaxIncidenceAngle();
    ASSERT_GT(theta_max, 0.5) << params.transpose();
    for (int i = 0; i < kThetaSteps; ++i) {
      const double theta = kEdgeFraction * theta_max * i / (kThetaSteps - 1);
      for (int j = 0; j < kPhiSteps; ++j) {
        const double phi = 2.0 * kPi * j / kPhiSteps;
        const Eigen::Vector3d p = Ray(theta, phi, 300.0 + 10.0 * j);
        Eigen::Vector2d uv;
        if (!model.Project(p, &uv)) {
          // Only the pinhole's fold may cut the field of view short, and never inside the image
          // (the test lenses see all of it).
          EXPECT_EQ(Model::kType, CameraModelType::kPinholeRadtan) << "theta " << theta;
          EXPECT_FALSE(InImage(uv)) << "theta " << theta << " phi " << phi;
          continue;
        }
        Eigen::Vector3d ray;
        ASSERT_TRUE(model.Unproject(uv, &ray)) << "theta " << theta << " phi " << phi << " uv "
                                               << uv.transpose() << " model " << params.transpose();
        EXPECT_NEAR(ray.norm(), 1.0, 1e-14);
        // Sensitivity of the ray to its pixel, from a finite difference of the projection.
        Eigen::Vector2d uv_next;
        model.Project(Ray(theta + 1e-6, phi), &uv_next);
        const double rad_per_px = 1e-6 / std::max((uv_next - uv).norm(), 1e-12);
        EXPECT_LE(AngleBetween(ray, p), kRayRoundTripTolerance * std::max(1.0, rad_per_px * 1e3))
            << "theta " << theta << " phi " << phi;
        Eigen::Vector2d uv_again;
        ASSERT_TRUE(model.Project(ray, &uv_again));
        EXPECT_LE((uv_again - uv).norm(), PixelTolerance(uv)) << "theta " << theta;
      }
    }
  }
}

TYPED_TEST(CameraModelTest, PixelsRoundTripOverTheValidFieldOfView) {
  using Model = TypeParam;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  // A pixel grid three times the image in each direction, so that the edge of the valid field of
  // view is crossed wherever it lies; every pixel with a ray must come back to itself.
  constexpr int kStepPx = 10;
  for (const auto& params : TestParams<Model>(seed)) {
    const Model model(params);
    int num_valid = 0;
    int num_in_image = 0;
    for (int y = -kImageHeight; y <= 2 * kImageHeight; y += kStepPx) {
      for (int x = -kImageWidth; x <= 2 * kImageWidth; x += kStepPx) {
        const Eigen::Vector2d uv(x + 0.25, y + 0.75);
        Eigen::Vector3d ray;
        if (!model.Unproject(uv, &ray)) continue;
        ++num_valid;
        const bool in_image = x >= 0 && x < kImageWidth && y >= 0 && y < kImageHeight;
        num_in_image += in_image ? 1 : 0;
        EXPECT_NEAR(ray.norm(), 1.0, 1e-14);
        Eigen::Vector2d uv_again;
        ASSERT_TRUE(model.Project(ray * 250.0, &uv_again)) << uv.transpose();
        // Near the edge of the field of view a pixel's ray barely moves with it, so rounding of
        // the ray (a few 1e-16 rad) moves the projected pixel by that over the ray's rate.
        const double px_per_rad = PixelsPerRadian(model, uv, ray);
        EXPECT_LE((uv_again - uv).norm(), PixelTolerance(uv) + kRayRounding * px_per_rad)
            << uv.transpose() << " model " << params.transpose();
      }
    }
    // The test lenses see their whole image, and beyond it.
    EXPECT_EQ(num_in_image, (kImageWidth / kStepPx) * (kImageHeight / kStepPx));
    EXPECT_GT(num_valid, num_in_image);
  }
}

// (f(x + h) - f(x - h)) / 2 with Richardson extrapolation from h and h / 2 (error O(h^5)):
// `f(delta)` evaluates at x + delta.
template <typename F>
Eigen::Vector2d CentralDifference(const F& f, double h) {
  const auto half_difference = [&](double step) {
    return Eigen::Vector2d(0.5 * (f(step) - f(-step)));
  };
  // D(h) = J h + c h^3 + ..., D(h / 2) = J h / 2 + c h^3 / 8: (8 D(h/2) - D(h)) / 3 = J h.
  return (8.0 * half_difference(0.5 * h) - half_difference(h)) / 3.0;
}

// Central differences in natural units: the pixel change for a step h along one variable, where
// the analytic Jacobian predicts J h. Truncation (h^5 after extrapolation) and rounding (1e-13
// px) are both far below the tolerance.
constexpr double kRelativeStep = 1e-5;
constexpr double kPoleStepFloor = 0.05;
constexpr double kJacobianTolerancePx = 1e-8;
// Far out, where a parameter's effect is large, truncation grows with it: a relative allowance.
constexpr double kJacobianRelativeTolerance = 1e-6;
// Rounding of the differenced pixels, relative to their size (pinhole pixels near 90 degrees).
constexpr double kJacobianRoundingTolerance = 1e-14;

TYPED_TEST(CameraModelTest, AnalyticJacobiansMatchCentralDifferences) {
  using Model = TypeParam;
  using Params = typename Model::Params;
  constexpr int kN = Model::kNumParams;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const Params& params : TestParams<Model>(seed)) {
    const Model model(params);
    for (int k = 0; k < 200; ++k) {
      // Points all over the valid field of view, including the optical axis.
      const double theta = k == 0 ? 0.0 : 0.98 * model.MaxIncidenceAngle() * unit(rng);
      const Eigen::Vector3d p = Ray(theta, 2.0 * kPi * unit(rng), 100.0 + 400.0 * unit(rng));
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_p;
      Eigen::Matrix<double, 2, kN> J_params;
      ASSERT_TRUE(model.Project(p, &uv, &J_p, &J_params));
      Eigen::Vector2d uv_plain;
      model.Project(p, &uv_plain);
      EXPECT_EQ(uv, uv_plain);  // asking for Jacobians does not change the pixel

      for (int i = 0; i < 3; ++i) {
        // Near the back pole (theta -> pi) the projection curves on the scale of r: step less.
        const double h = kRelativeStep * p.norm() * std::max(kPoleStepFloor, std::sin(theta));
        const Eigen::Vector2d numeric = CentralDifference(
            [&](double delta) {
              Eigen::Vector3d moved = p;
              moved[i] += delta;
              Eigen::Vector2d moved_uv;
              model.Project(moved, &moved_uv);
              return moved_uv;
            },
            h);
        EXPECT_LE((J_p.col(i) * h - numeric).norm(),
                  kJacobianTolerancePx + kJacobianRelativeTolerance * numeric.norm() +
                      kJacobianRoundingTolerance * uv.norm())
            << "d/dp" << i << " theta " << theta << " analytic " << J_p.col(i).transpose() * h
            << " numeric " << numeric.transpose();
      }
      const Params scales = ModelCase<Model>::Scales();
      for (int i = 0; i < kN; ++i) {
        const double h = kRelativeStep * scales[i];
        const Eigen::Vector2d numeric = CentralDifference(
            [&](double delta) {
              Params moved = params;
              moved[i] += delta;
              Eigen::Vector2d moved_uv;
              Model(moved).Project(p, &moved_uv);
              return moved_uv;
            },
            h);
        EXPECT_LE((J_params.col(i) * h - numeric).norm(),
                  kJacobianTolerancePx + kJacobianRelativeTolerance * numeric.norm() +
                      kJacobianRoundingTolerance * uv.norm())
            << "d/d" << Model::ParamName(i) << " theta " << theta;
      }
    }
  }
}

// Jets: values equal the double maths, derivatives equal the analytic Jacobians (both exact up
// to rounding), and Unproject's derivatives (from one Newton step in Jets) equal the inverse of
// the projection's.
constexpr double kJetValueTolerance = 1e-12;    // relative
constexpr double kJetJacobianTolerance = 1e-9;  // relative to the Jacobian's size

TYPED_TEST(CameraModelTest, JetsAgreeWithDoublesAndAnalyticJacobians) {
  using Model = TypeParam;
  constexpr int kN = Model::kNumParams;
  constexpr int kDims = 3 + kN;
  using Jet = ceres::Jet<double, kDims>;
  using ModelJ = ModelWithScalar<Model, Jet>;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const auto& params : TestParams<Model>(seed)) {
    const Model model(params);
    typename ModelJ::Params params_jet;
    for (int i = 0; i < kN; ++i) params_jet[i] = Jet(params[i], 3 + i);
    const ModelJ model_jet(params_jet);
    EXPECT_EQ(model_jet.MaxIncidenceAngle(), model.MaxIncidenceAngle());
    for (int k = 0; k < 100; ++k) {
      const double theta = k == 0 ? 0.0 : 0.98 * model.MaxIncidenceAngle() * unit(rng);
      const Eigen::Vector3d p = Ray(theta, 2.0 * kPi * unit(rng), 100.0 + 400.0 * unit(rng));
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_p;
      Eigen::Matrix<double, 2, kN> J_params;
      ASSERT_TRUE(model.Project(p, &uv, &J_p, &J_params));

      const Eigen::Matrix<Jet, 3, 1> p_jet(Jet(p[0], 0), Jet(p[1], 1), Jet(p[2], 2));
      Eigen::Matrix<Jet, 2, 1> uv_jet;
      ASSERT_TRUE(model_jet.Project(p_jet, &uv_jet));
      Eigen::Matrix<double, 2, kDims> J_jet;
      for (int r = 0; r < 2; ++r) {
        EXPECT_NEAR(uv_jet[r].a, uv[r], kJetValueTolerance * uv.norm());
        J_jet.row(r) = uv_jet[r].v.transpose();
      }
      Eigen::Matrix<double, 2, kDims> J_analytic;
      J_analytic << J_p, J_params;
      for (int c = 0; c < kDims; ++c) {
        EXPECT_LE((J_jet.col(c) - J_analytic.col(c)).norm(),
                  kJetJacobianTolerance * std::max(1.0, J_analytic.col(c).norm()))
            << "column " << c << " theta " << theta;
      }

      // Unproject in Jets: d ray / d uv must invert d uv / d ray along the ray's sphere, so
      // J_p * (d ray / d uv) scaled by the depth is the identity.
      using Jet2 = ceres::Jet<double, 2>;
      using Model2 = ModelWithScalar<Model, Jet2>;
      const Model2 model2(params.template cast<Jet2>());
      Eigen::Matrix<Jet2, 3, 1> ray_jet;
      ASSERT_TRUE(
          model2.Unproject(Eigen::Matrix<Jet2, 2, 1>(Jet2(uv[0], 0), Jet2(uv[1], 1)), &ray_jet));
      Eigen::Vector3d ray;
      Eigen::Matrix<double, 3, 2> dray_duv;
      for (int r = 0; r < 3; ++r) {
        ray[r] = ray_jet[r].a;
        dray_duv.row(r) = ray_jet[r].v.transpose();
      }
      Eigen::Matrix<double, 2, 3> J_ray;  // the projection's Jacobian at the unit ray
      Eigen::Vector2d uv_ray;
      model.Project(ray, &uv_ray, &J_ray);
      EXPECT_LE((J_ray * dray_duv - Eigen::Matrix2d::Identity()).norm(), 1e-7) << "theta " << theta;
    }
  }
}

TYPED_TEST(CameraModelTest, RejectsRaysBeyondTheFieldOfView) {
  using Model = TypeParam;
  const uint64_t seed = testing::TestSeed();
  for (const auto& params : TestParams<Model>(seed)) {
    const Model model(params);
    const double theta_max = model.MaxIncidenceAngle();
    Eigen::Vector2d uv;
    EXPECT_FALSE(model.Project(Eigen::Vector3d(0.0, 0.0, -1.0), &uv));  // straight back
    if (theta_max < kPi) {
      for (int j = 0; j < 8; ++j) {
        EXPECT_FALSE(model.Project(Ray(theta_max * 1.001, kPi * j / 4.0), &uv))
            << "theta_max " << theta_max;
        if (theta_max * 1.001 < kPi) {
          EXPECT_FALSE(model.Project(Ray(0.5 * (theta_max + kPi), kPi * j / 4.0), &uv));
        }
      }
    }
  }
}

// ---- kb4 against OpenCV's cv::fisheye ----

constexpr double kOpenCvAgreementPx = 1e-9;

// Random points in front of the camera within `max_theta` of the axis whose pixels lie within
// the image or up to one image size beyond it (further out the pixels of a pinhole run to
// 1e15 px, where no absolute tolerance means anything).
template <typename Model>
std::vector<cv::Point3d> RandomPointsInFront(const Model& model, std::mt19937_64& rng,
                                             double max_theta, int n) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<cv::Point3d> points;
  while (static_cast<int>(points.size()) < n) {
    const Eigen::Vector3d p =
        Ray(max_theta * unit(rng), 2.0 * kPi * unit(rng), 50.0 + 950.0 * unit(rng));
    Eigen::Vector2d uv;
    if (!model.Project(p, &uv) || uv.x() < -kImageWidth || uv.x() > 2 * kImageWidth ||
        uv.y() < -kImageHeight || uv.y() > 2 * kImageHeight) {
      continue;
    }
    points.emplace_back(p.x(), p.y(), p.z());
  }
  return points;
}

TEST(KannalaBrandt4Test, MatchesOpenCvFisheyeProjectionAndJacobians) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  for (const auto& params : TestParams<KannalaBrandt4<double>>(seed)) {
    const KannalaBrandt4<double> model(params);
    // cv::fisheye uses atan(r / z): it agrees in front of the camera.
    const double max_theta = std::min(model.MaxIncidenceAngle(), 0.49 * kPi);
    const std::vector<cv::Point3d> points = RandomPointsInFront(model, rng, max_theta, 500);
    const cv::Matx33d K(params[0], 0, params[2], 0, params[1], params[3], 0, 0, 1);
    const cv::Vec4d D(params[4], params[5], params[6], params[7]);
    std::vector<cv::Point2d> pixels;
    cv::Mat jacobian;  // 2N x 15: fx, fy, cx, cy, k1..k4, rvec, tvec, alpha
    cv::fisheye::projectPoints(points, pixels, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, 0.0,
                               jacobian);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p(points[i].x, points[i].y, points[i].z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_p;
      Eigen::Matrix<double, 2, 8> J_params;
      ASSERT_TRUE(model.Project(p, &uv, &J_p, &J_params));
      EXPECT_NEAR(uv.x(), pixels[i].x, kOpenCvAgreementPx);
      EXPECT_NEAR(uv.y(), pixels[i].y, kOpenCvAgreementPx);
      for (int r = 0; r < 2; ++r) {
        const int row = 2 * static_cast<int>(i) + r;
        for (int c = 0; c < 8; ++c) {
          EXPECT_NEAR(J_params(r, c), jacobian.at<double>(row, c),
                      1e-9 * std::max(1.0, std::abs(J_params(r, c))));
        }
        for (int c = 0; c < 3; ++c) {  // d pixel / d tvec = d pixel / d p at rvec = 0
          EXPECT_NEAR(J_p(r, c), jacobian.at<double>(row, 11 + c),
                      1e-9 * std::max(1.0, std::abs(J_p(r, c))));
        }
      }
    }
  }
}

TEST(KannalaBrandt4Test, WorksBeyondNinetyDegrees) {
  // A lens whose theta_d keeps increasing to pi: rays from behind the image plane still project,
  // on a circle larger than the 90 degree one, and come back.
  KannalaBrandt4<double>::Params params;
  params << 300, 300, 400, 300, 0.01, 0.0, 0.0, 0.0;
  const KannalaBrandt4<double> model(params);
  EXPECT_DOUBLE_EQ(model.MaxIncidenceAngle(), kPi);
  Eigen::Vector2d uv90;
  Eigen::Vector2d uv120;
  ASSERT_TRUE(model.Project(Ray(kPi / 2, 0.0), &uv90));
  ASSERT_TRUE(model.Project(Ray(2 * kPi / 3, 0.0), &uv120));
  const auto theta_d = [](double t) { return t * (1 + 0.01 * t * t); };
  EXPECT_NEAR(uv90.x() - 400, 300 * theta_d(kPi / 2), 1e-9);
  EXPECT_NEAR(uv120.x() - 400, 300 * theta_d(2 * kPi / 3), 1e-9);
  Eigen::Vector3d ray;
  ASSERT_TRUE(model.Unproject(uv120, &ray));
  EXPECT_LT(AngleBetween(ray, Ray(2 * kPi / 3, 0.0)), 1e-12);
}

// ---- pinhole against OpenCV's cv::projectPoints ----

TEST(PinholeRadtanTest, MatchesOpenCvProjectionAndJacobians) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  for (const auto& params : TestParams<PinholeRadtan<double>>(seed)) {
    const PinholeRadtan<double> model(params);
    const std::vector<cv::Point3d> points =
        RandomPointsInFront(model, rng, 0.999 * model.MaxIncidenceAngle(), 500);
    const cv::Matx33d K(params[0], 0, params[2], 0, params[1], params[3], 0, 0, 1);
    const std::vector<double> dist = {params[4], params[5], params[6], params[7], params[8]};
    std::vector<cv::Point2d> pixels;
    cv::Mat jacobian;  // 2N x 15: rvec, tvec, fx, fy, cx, cy, k1, k2, p1, p2, k3
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, pixels, jacobian);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p(points[i].x, points[i].y, points[i].z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_p;
      Eigen::Matrix<double, 2, 9> J_params;
      ASSERT_TRUE(model.Project(p, &uv, &J_p, &J_params));
      EXPECT_NEAR(uv.x(), pixels[i].x, kOpenCvAgreementPx);
      EXPECT_NEAR(uv.y(), pixels[i].y, kOpenCvAgreementPx);
      for (int r = 0; r < 2; ++r) {
        const int row = 2 * static_cast<int>(i) + r;
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(J_p(r, c), jacobian.at<double>(row, 3 + c),
                      1e-9 * std::max(1.0, std::abs(J_p(r, c))));
        }
        for (int c = 0; c < 9; ++c) {
          EXPECT_NEAR(J_params(r, c), jacobian.at<double>(row, 6 + c),
                      1e-9 * std::max(1.0, std::abs(J_params(r, c))));
        }
      }
    }
  }
}

// det of the distortion map's Jacobian at normalised point (mx, my), from the projection's J_p at
// depth 1 (J_p = diag(fx, fy) J_m there, in its first two columns).
double DistortionDeterminant(const PinholeRadtan<double>& model, double mx, double my) {
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_p;
  model.Project(Eigen::Vector3d(mx, my, 1.0), &uv, &J_p);
  return J_p.leftCols<2>().determinant() / (model.params()[0] * model.params()[1]);
}

// The model caps the normalised radius at 10 (84 degrees) where its map never folds.
constexpr double kPinholeRadiusCap = 10.0;

TEST(PinholeRadtanTest, FieldOfViewEndsWhereTheDistortionFirstFolds) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  constexpr int kDirections = 3600;
  for (const auto& params : TestParams<PinholeRadtan<double>>(seed)) {
    const PinholeRadtan<double> model(params);
    const double r_max = std::tan(model.MaxIncidenceAngle());
    // Brute force over directions: the determinant is positive on every circle inside r_max and
    // touches zero on the circle at r_max.
    for (const double fraction : {0.5, 0.9, 0.999, 1.0}) {
      const double r = fraction * r_max;
      double min_det = internal::kInfinity;
      for (int j = 0; j < kDirections; ++j) {
        const double phi = 2.0 * kPi * j / kDirections;
        min_det =
            std::min(min_det, DistortionDeterminant(model, r * std::cos(phi), r * std::sin(phi)));
      }
      if (fraction < 1.0) {
        EXPECT_GT(min_det, 0.0) << "r " << r << " of " << r_max;
      } else if (r_max < kPinholeRadiusCap * (1.0 - 1e-9)) {
        EXPECT_NEAR(min_det, 0.0, 1e-5) << params.transpose();
      }
    }
  }
}

TEST(PinholeRadtanTest, UndistortsWhereOpenCvsFixedPointIterationDoesNot) {
  // Strong barrel distortion: OpenCV's undistortPoints (fixed-point iteration) fails in the image
  // corners; the bracketed radial start plus 2-D Newton inverts exactly.
  const PinholeRadtan<double> model(ModelCase<PinholeRadtan<double>>::Nominal());
  const Eigen::Vector2d corner(0.0, 0.0);
  Eigen::Vector3d ray;
  ASSERT_TRUE(model.Unproject(corner, &ray));
  Eigen::Vector2d uv;
  ASSERT_TRUE(model.Project(ray, &uv));
  EXPECT_LT((uv - corner).norm(), 1e-10);
}

// ---- Scaramuzza against an independent root solver and MATLAB ----

// MATLAB's projection: all roots of a4 rho^4 + a3 rho^3 + a2 rho^2 - m rho + a0 by the companion
// matrix (as MATLAB's roots() does), then the smallest positive real one.
std::optional<double> SmallestPositiveRootByCompanionMatrix(const Eigen::Matrix<double, 9, 1>& a,
                                                            double m) {
  Eigen::Matrix<double, 5, 1> coefficients;
  coefficients << a[0], -m, a[1], a[2], a[3];
  Eigen::PolynomialSolver<double, 4> solver(coefficients);
  std::optional<double> best;
  for (int i = 0; i < 4; ++i) {
    const std::complex<double> root = solver.roots()[i];
    if (std::abs(root.imag()) > 1e-9 * std::abs(root) || root.real() <= 0.0) continue;
    if (!best || root.real() < *best) best = root.real();
  }
  return best;
}

TEST(ScaramuzzaTest, ProjectionTakesTheSmallestPositiveRootAsMatlabDoes) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "seed " << seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const auto& params : TestParams<Scaramuzza<double>>(seed)) {
    const Scaramuzza<double> model(params);
    for (int k = 0; k < 500; ++k) {
      const double theta = 0.999 * model.MaxIncidenceAngle() * unit(rng);
      const Eigen::Vector3d p = Ray(theta, 2.0 * kPi * unit(rng), 200.0);
      const double r = std::hypot(p.x(), p.y());
      if (r == 0.0) continue;
      const std::optional<double> rho = SmallestPositiveRootByCompanionMatrix(params, p.z() / r);
      ASSERT_TRUE(rho.has_value());
      Eigen::Vector2d uv;
      ASSERT_TRUE(model.Project(p, &uv));
      // Undo the stretch and centre to get the sensor radius back.
      const double px = uv.x() - params[4];
      const double py = uv.y() - params[5];
      const double det = params[6] - params[7] * params[8];
      const double rho_ours =
          std::hypot((px - params[7] * py) / det, (params[6] * py - params[8] * px) / det);
      // The companion matrix's roots are accurate to about 1e-12 relative.
      EXPECT_NEAR(rho_ours, *rho, 1e-9 * std::max(1.0, *rho)) << "theta " << theta;
    }
  }
}

TEST(ScaramuzzaTest, DomainEndsWhereTheIncidenceAngleStopsIncreasing) {
  // a4 > 0 bends f back up: the angle atan2(rho, f(rho)) peaks at a finite radius, beyond which
  // MATLAB's smallest root jumps to another branch. Project must refuse those rays.
  Scaramuzza<double>::Params params;
  params << 300.0, -1.2e-3, 0.0, 1.5e-9, 400, 300, 1, 0, 0;
  const Scaramuzza<double> model(params);
  const double rho_max = model.MaxSensorRadius();
  ASSERT_LT(rho_max, internal::kInfinity);
  const auto f = [&](double rho) { return 300.0 - 1.2e-3 * rho * rho + 1.5e-9 * std::pow(rho, 4); };
  // f - rho f' = 0 at rho_max, and the angle there is the largest.
  const double h = f(rho_max) - rho_max * (-2.4e-3 * rho_max + 6e-9 * std::pow(rho_max, 3));
  EXPECT_NEAR(h, 0.0, 1e-9 * 300.0);
  EXPECT_NEAR(model.MaxIncidenceAngle(), std::atan2(rho_max, f(rho_max)), 1e-12);
  for (double rho : {0.5 * rho_max, 0.9 * rho_max, 0.999 * rho_max, 1.1 * rho_max, 2 * rho_max}) {
    EXPECT_LT(std::atan2(rho, f(rho)), model.MaxIncidenceAngle() + 1e-15);
  }
  Eigen::Vector2d uv;
  EXPECT_TRUE(model.Project(Ray(0.999 * model.MaxIncidenceAngle(), 0.3), &uv));
  EXPECT_FALSE(model.Project(Ray(1.001 * model.MaxIncidenceAngle(), 0.3), &uv));
  Eigen::Vector3d ray;
  EXPECT_TRUE(model.Unproject(Eigen::Vector2d(400 + 0.99 * rho_max, 300), &ray));
  EXPECT_FALSE(model.Unproject(Eigen::Vector2d(400 + 1.01 * rho_max, 300), &ray));
}

Eigen::Matrix3d RotationFromRodrigues(const Eigen::Vector3d& rvec) {
  const double angle = rvec.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

// MATLAB's stored corners, extrinsics and reprojection errors (matlab_session.json): projecting
// its world points through its extrinsics and our model must give its reprojected points.
constexpr double kMatlabAgreementPx = 1e-9;

TEST(ScaramuzzaTest, ReproducesMatlabReprojectionErrors) {
  PICKPLACE_REQUIRE_REAL_DATA(data_dir);
  const std::filesystem::path path = data_dir / "rbe3001-2021-a" / "matlab_session.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent";
  std::ifstream in(path);
  const nlohmann::json session = nlohmann::json::parse(in);
  const std::vector<double> a = session["mapping_coefficients"];
  const std::vector<double> centre = session["distortion_center"];
  const auto& stretch = session["stretch_matrix"];
  Scaramuzza<double>::Params params;
  // MATLAB's centre is 1-based; the project is 0-based.
  params << a[0], a[1], a[2], a[3], centre[0] - 1.0, centre[1] - 1.0, stretch[0][0], stretch[0][1],
      stretch[1][0];
  EXPECT_EQ(params, ModelCase<Scaramuzza<double>>::Nominal());  // the nominal case is the lab's
  const Scaramuzza<double> model(params);

  std::vector<Eigen::Vector3d> world_points;
  for (const auto& w : session["world_points"]) world_points.emplace_back(w[0], w[1], 0.0);
  double max_difference = 0.0;
  double error_sum = 0.0;
  int count = 0;
  for (const auto& image : session["images"]) {
    const std::vector<double> rvec = image["rotation_vector"];
    const std::vector<double> tvec = image["translation_vector_mm"];
    const Eigen::Matrix3d R = RotationFromRodrigues(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
    const Eigen::Vector3d t(tvec[0], tvec[1], tvec[2]);
    for (size_t i = 0; i < world_points.size(); ++i) {
      const Eigen::Vector2d detected(image["image_points"][i][0], image["image_points"][i][1]);
      const Eigen::Vector2d error(image["reprojection_errors"][i][0],
                                  image["reprojection_errors"][i][1]);
      const Eigen::Vector2d matlab_reprojected = detected + error - Eigen::Vector2d::Ones();
      Eigen::Vector2d uv;
      ASSERT_TRUE(model.Project(R * world_points[i] + t, &uv));
      max_difference = std::max(max_difference, (uv - matlab_reprojected).norm());
      error_sum += (uv + Eigen::Vector2d::Ones() - detected).norm();
      ++count;
    }
  }
  EXPECT_EQ(count, 53 * 36);
  EXPECT_LE(max_difference, kMatlabAgreementPx);
  // MATLAB's mean reprojection error, recomputed.
  EXPECT_NEAR(error_sum / count, session["mean_reprojection_error_px"].get<double>(), 1e-9);
  RecordProperty("max_difference_to_matlab_px", fmt::format("{:.3e}", max_difference));
}

}  // namespace
}  // namespace pickplace::camera
