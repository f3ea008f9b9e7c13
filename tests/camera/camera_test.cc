// The runtime Camera: model names, construction checks, dispatch to the concrete models.
#include "pickplace/camera/camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pickplace/core/error.h"

namespace pickplace::camera {
namespace {

using ::testing::HasSubstr;

template <typename F>
void ExpectErrorMentions(F fn, std::initializer_list<const char*> parts) {
  try {
    fn();
    FAIL() << "expected pickplace::Error";
  } catch (const Error& e) {
    for (const char* part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

Eigen::VectorXd Kb4Params() {
  Eigen::VectorXd p(8);
  p << 568.2, 569.1, 401.3, 302.6, -0.052, 0.011, -0.0031, 0.00042;
  return p;
}

TEST(CameraModelTypeTest, NamesRoundTrip) {
  EXPECT_EQ(AllCameraModelTypes().size(), 3u);
  for (CameraModelType type : AllCameraModelTypes()) {
    EXPECT_EQ(ParseCameraModelType(CameraModelName(type)), type);
  }
  EXPECT_EQ(CameraModelName(CameraModelType::kKannalaBrandt4), "kb4");
  EXPECT_EQ(CameraModelName(CameraModelType::kScaramuzza), "scaramuzza");
  EXPECT_EQ(CameraModelName(CameraModelType::kPinholeRadtan), "pinhole");
  EXPECT_EQ(CameraModelNamesList(), "kb4, scaramuzza, pinhole");
}

TEST(CameraModelTypeTest, UnknownNameListsTheValidOnes) {
  ExpectErrorMentions([] { ParseCameraModelType("fisheye"); },
                      {"'fisheye'", "kb4", "scaramuzza", "pinhole"});
}

TEST(CameraTest, DispatchesToTheConcreteModel) {
  const Camera camera(CameraModelType::kKannalaBrandt4, 800, 600, Kb4Params());
  const KannalaBrandt4<double> model(Kb4Params().head<8>());
  EXPECT_EQ(camera.type(), CameraModelType::kKannalaBrandt4);
  EXPECT_EQ(camera.model_name(), "kb4");
  EXPECT_EQ(camera.width(), 800);
  EXPECT_EQ(camera.height(), 600);
  EXPECT_EQ(camera.num_params(), 8);
  EXPECT_STREQ(camera.ParamName(4), "k1");
  EXPECT_EQ(camera.MaxIncidenceAngle(), model.MaxIncidenceAngle());

  const Eigen::Vector3d p(40.0, -25.0, 300.0);
  Eigen::Vector2d uv_camera;
  Eigen::Vector2d uv_model;
  ASSERT_TRUE(camera.Project(p, &uv_camera));
  ASSERT_TRUE(model.Project(p, &uv_model));
  EXPECT_EQ(uv_camera, uv_model);
  Eigen::Vector3d ray;
  ASSERT_TRUE(camera.Unproject(uv_camera, &ray));
  EXPECT_LT((ray - p.normalized()).norm(), 1e-12);

  // Visit hands over the concrete type, for inlined inner loops.
  const bool is_kb4 = camera.Visit([](const auto& m) {
    return std::is_same_v<std::decay_t<decltype(m)>, KannalaBrandt4<double>>;
  });
  EXPECT_TRUE(is_kb4);
  const Eigen::VectorXd params_seen =
      camera.Visit([](const auto& m) { return Eigen::VectorXd(m.params()); });
  EXPECT_EQ(params_seen, Kb4Params());
}

TEST(CameraTest, BuildsFromAConcreteModel) {
  Scaramuzza<double>::Params p;
  p << 880.2, -6.8e-4, 2.6e-7, -8.5e-10, 475.7, 303.8, 1.0, 0.0, 0.0;
  const Camera camera(Scaramuzza<double>(p), 800, 600);
  EXPECT_EQ(camera.type(), CameraModelType::kScaramuzza);
  EXPECT_EQ(camera.params(), Eigen::VectorXd(p));
  EXPECT_THAT(camera.ToString(), HasSubstr("scaramuzza 800x600: a0=880.2"));
}

TEST(CameraTest, ImageBoundsFollowThePixelCentreConvention) {
  const Camera camera(CameraModelType::kKannalaBrandt4, 800, 600, Kb4Params());
  EXPECT_TRUE(camera.IsInImage({0.0, 0.0}));
  EXPECT_TRUE(camera.IsInImage({-0.5, -0.5}));  // the outer edge of the first pixel
  EXPECT_TRUE(camera.IsInImage({799.5, 599.5}));
  EXPECT_FALSE(camera.IsInImage({-0.51, 10.0}));
  EXPECT_FALSE(camera.IsInImage({10.0, 599.51}));
  EXPECT_FALSE(camera.IsInImage({2.0, 300.0}, 3.0));
  EXPECT_TRUE(camera.IsInImage({2.5, 300.0}, 3.0));
  EXPECT_FALSE(camera.IsInImage({797.0, 300.0}, 3.0));
}

TEST(CameraTest, RejectsBadSizesAndParameters) {
  ExpectErrorMentions([] { Camera(CameraModelType::kKannalaBrandt4, 0, 600, Kb4Params()); },
                      {"kb4", "image size", "0x600"});
  ExpectErrorMentions(
      [] { Camera(CameraModelType::kKannalaBrandt4, 800, 600, Eigen::VectorXd::Ones(9)); },
      {"kb4", "needs 8 parameters", "fx, fy, cx, cy, k1, k2, k3, k4", "got 9"});
  Eigen::VectorXd nan_params = Kb4Params();
  nan_params[5] = std::numeric_limits<double>::quiet_NaN();
  ExpectErrorMentions([&] { Camera(CameraModelType::kKannalaBrandt4, 800, 600, nan_params); },
                      {"'k2'", "finite", "nan"});
  Eigen::VectorXd negative_focal = Kb4Params();
  negative_focal[1] = -3.0;
  ExpectErrorMentions([&] { Camera(CameraModelType::kKannalaBrandt4, 800, 600, negative_focal); },
                      {"'fy'", "> 0", "-3"});
  Eigen::VectorXd mirrored(9);
  mirrored << 880.2, -6.8e-4, 2.6e-7, -8.5e-10, 475.7, 303.8, -1.0, 0.0, 0.0;
  ExpectErrorMentions([&] { Camera(CameraModelType::kScaramuzza, 800, 600, mirrored); },
                      {"scaramuzza", "c - d e", "> 0"});
}

// A lens file must stand for a lens over its whole image: the lab-like KB4 lens does; the same
// lens with k1 = 1e6 folds back, a principal point far outside the image misses it.
TEST(CoversImageTest, RefusesLensesThatDoNotCoverTheImage) {
  std::string why;
  EXPECT_TRUE(CoversImage(Camera(CameraModelType::kKannalaBrandt4, 800, 600, Kb4Params()), &why))
      << why;
  Eigen::VectorXd folded = Kb4Params();
  folded[4] = 1e6;
  EXPECT_FALSE(CoversImage(Camera(CameraModelType::kKannalaBrandt4, 800, 600, folded), &why));
  EXPECT_FALSE(why.empty());
  Eigen::VectorXd off_centre = Kb4Params();
  off_centre[2] = 1e308;
  why.clear();
  EXPECT_FALSE(CoversImage(Camera(CameraModelType::kKannalaBrandt4, 800, 600, off_centre), &why));
  EXPECT_THAT(why, HasSubstr("optical axis"));
  why.clear();
  EXPECT_FALSE(CoversImage(
      Camera(CameraModelType::kKannalaBrandt4, kMaxImageSidePx + 1, 600, Kb4Params()), &why));
  EXPECT_THAT(why, HasSubstr("larger than"));
}

}  // namespace
}  // namespace pickplace::camera
