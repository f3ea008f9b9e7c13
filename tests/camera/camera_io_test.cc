// Camera files: the project's YAML and OpenCV FileStorage, round trips and error messages; the
// lab camera config against MATLAB's session.
#include "pickplace/camera/camera_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::camera {
namespace {

namespace fs = std::filesystem;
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

// One camera of each model, with digits that only survive a full-precision round trip.
std::vector<Camera> ExampleCameras() {
  Eigen::VectorXd kb4(8);
  kb4 << 568.2000000000001, 569.1, 401.3, 302.6, -0.052, 0.011, -0.0031, 0.00042;
  Eigen::VectorXd scaramuzza(9);
  scaramuzza << 880.2157293357864, -0.0006773908341204888, 2.6109319807089123e-07,
      -8.466936624575033e-10, 475.7495399809116, 303.84101743762136, 1.0002, -0.001, 0.0005;
  Eigen::VectorXd pinhole(9);
  pinhole << 512.4, 513.0, 398.7, 301.1, -0.31, 0.12, 0.0011, -0.00052, -0.021 / 3.0;
  return {Camera(CameraModelType::kKannalaBrandt4, 800, 600, kb4),
          Camera(CameraModelType::kScaramuzza, 800, 600, scaramuzza),
          Camera(CameraModelType::kPinholeRadtan, 640, 480, pinhole)};
}

void ExpectSameCamera(const Camera& a, const Camera& b) {
  EXPECT_EQ(a.type(), b.type());
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_EQ(a.params(), b.params());  // bit for bit
}

class CameraIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pickplace_camera_io_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

YamlNode Parse(const std::string& text) { return YamlNode::LoadString(text, "cam.yaml"); }

TEST_F(CameraIoTest, ProjectFileRoundTripsExactly) {
  for (const Camera& camera : ExampleCameras()) {
    const fs::path path = dir_ / (std::string(camera.model_name()) + ".yaml");
    WriteCameraFile(path, camera, "a test camera\nsecond line");
    ExpectSameCamera(ReadCameraFile(path), camera);
    const std::string text = ReadFileToString(path);
    EXPECT_THAT(text, HasSubstr("# a test camera\n# second line\n"));
    EXPECT_THAT(text, HasSubstr("model: " + std::string(camera.model_name())));
  }
}

TEST_F(CameraIoTest, EmbedsInAnotherFile) {
  const Camera camera = ExampleCameras()[1];
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << "cell";
  out << YAML::Key << "camera" << YAML::Value;
  EmitCamera(out, camera);
  out << YAML::EndMap;
  const YamlNode root = YamlNode::LoadString(out.c_str(), "cell.yaml");
  ExpectSameCamera(ReadCamera(root["camera"]), camera);
  // Errors inside the embedded map name their full path.
  const YamlNode bad = Parse(
      "camera: {model: kb4, image_width_px: 800, image_height_px: 600, "
      "params: {fx: 1, fy: 1, cx: 1, cy: 1, k1: 0, k2: 0, k3: 0}}");
  ExpectErrorMentions([&] { ReadCamera(bad["camera"]); },
                      {"cam.yaml", "'camera.params'", "missing parameter 'k4'"});
}

TEST_F(CameraIoTest, ProjectFileErrorsNameTheField) {
  const std::string size = "image_width_px: 800\nimage_height_px: 600\n";
  const std::string kb4 =
      "params: {fx: 500, fy: 500, cx: 400, cy: 300, k1: 0, k2: 0, k3: 0, k4: 0}\n";
  // A wrong model name.
  ExpectErrorMentions([&] { ReadCamera(Parse("model: fisheye\n" + size + kb4)); },
                      {"cam.yaml", "field 'model'", "'fisheye'", "kb4, scaramuzza, pinhole"});
  // A missing field.
  ExpectErrorMentions([&] { ReadCamera(Parse("model: kb4\nimage_width_px: 800\n" + kb4)); },
                      {"cam.yaml", "image_height_px", "missing"});
  ExpectErrorMentions([&] { ReadCamera(Parse("model: kb4\n" + size)); }, {"'params'", "missing"});
  // Wrong parameter counts: one too few, one unknown.
  ExpectErrorMentions(
      [&] {
        ReadCamera(Parse("model: kb4\n" + size +
                         "params: {fx: 500, fy: 500, cx: 400, cy: 300, k1: 0, k2: 0, k3: 0}"));
      },
      {"'params'", "missing parameter 'k4'", "kb4 has 8 parameters",
       "fx, fy, cx, cy, k1, k2, k3, k4"});
  ExpectErrorMentions(
      [&] {
        ReadCamera(Parse("model: kb4\n" + size +
                         "params: {fx: 500, fy: 500, cx: 400, cy: 300, k1: 0, k2: 0, k3: 0, "
                         "k4: 0, k5: 0}"));
      },
      {"'params'", "unknown parameter 'k5'", "kb4"});
  // NaN, text, a bad size, parameters the model rejects.
  ExpectErrorMentions(
      [&] {
        ReadCamera(
            Parse("model: kb4\n" + size +
                  "params: {fx: .nan, fy: 500, cx: 400, cy: 300, k1: 0, k2: 0, k3: 0, k4: 0}"));
      },
      {"'params.fx'", "finite", "nan"});
  ExpectErrorMentions(
      [&] { ReadCamera(Parse("model: kb4\nimage_width_px: wide\nimage_height_px: 600\n" + kb4)); },
      {"'image_width_px'", "integer", "wide"});
  ExpectErrorMentions(
      [&] { ReadCamera(Parse("model: kb4\nimage_width_px: -8\nimage_height_px: 600\n" + kb4)); },
      {"'image_width_px'", "positive", "-8"});
  ExpectErrorMentions(
      [&] {
        ReadCamera(
            Parse("model: kb4\n" + size +
                  "params: {fx: -500, fy: 500, cx: 400, cy: 300, k1: 0, k2: 0, k3: 0, k4: 0}"));
      },
      {"'params'", "'fx'", "> 0", "-500"});
  ExpectErrorMentions([&] { ReadCameraFile(dir_ / "absent.yaml"); }, {"absent.yaml"});
}

TEST_F(CameraIoTest, OpenCvFileRoundTripsAndOpenCvReadsIt) {
  for (const Camera& camera : ExampleCameras()) {
    if (camera.type() == CameraModelType::kScaramuzza) continue;
    const fs::path path = dir_ / (std::string(camera.model_name()) + "_opencv.yaml");
    WriteOpenCvCameraFile(path, camera);
    ExpectSameCamera(ReadOpenCvCameraFile(path), camera);

    // OpenCV itself reads what we write.
    cv::FileStorage storage(path.string(), cv::FileStorage::READ);
    ASSERT_TRUE(storage.isOpened());
    cv::Mat K;
    cv::Mat D;
    storage["camera_matrix"] >> K;
    storage["distortion_coefficients"] >> D;
    EXPECT_EQ(static_cast<int>(storage["image_width"]), camera.width());
    EXPECT_EQ(static_cast<int>(storage["image_height"]), camera.height());
    const Eigen::VectorXd& p = camera.params();
    EXPECT_EQ(K.at<double>(0, 0), p[0]);
    EXPECT_EQ(K.at<double>(1, 1), p[1]);
    EXPECT_EQ(K.at<double>(0, 2), p[2]);
    EXPECT_EQ(K.at<double>(1, 2), p[3]);
    EXPECT_EQ(K.at<double>(0, 1), 0.0);
    ASSERT_EQ(static_cast<int>(D.total()), camera.num_params() - 4);
    for (int i = 0; i < static_cast<int>(D.total()); ++i) EXPECT_EQ(D.at<double>(i), p[4 + i]);
    const std::string model = static_cast<std::string>(storage["distortion_model"]);
    EXPECT_EQ(model,
              camera.type() == CameraModelType::kKannalaBrandt4 ? "equidistant" : "plumb_bob");
  }
  ExpectErrorMentions([] { CameraToOpenCvYaml(ExampleCameras()[1]); },
                      {"OpenCV has no scaramuzza", "kb4"});
}

TEST_F(CameraIoTest, ReadsOpenCvSampleAndRosLayouts) {
  // OpenCV's calibration sample: no distortion_model, 5 coefficients as a column.
  const std::string opencv_sample = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320.5, 0., 501., 240.25, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.2, 0.05, 0.001, -0.002, 0.0 ]
)";
  const Camera pinhole = ReadOpenCvCamera(opencv_sample, "sample.yaml");
  EXPECT_EQ(pinhole.type(), CameraModelType::kPinholeRadtan);
  EXPECT_EQ(pinhole.params()[2], 320.5);
  EXPECT_EQ(pinhole.params()[7], -0.002);

  // ROS camera_info: matrices as rows / cols / data maps, "equidistant" for fisheye.
  const std::string ros = R"(%YAML:1.0
---
image_width: 800
image_height: 600
camera_model: fisheye_cam
distortion_model: equidistant
camera_matrix:
  rows: 3
  cols: 3
  data: [270.5, 0, 399.5, 0, 271.0, 299.5, 0, 0, 1]
distortion_coefficients:
  rows: 1
  cols: 4
  data: [0.01, -0.002, 0.0003, -0.00004]
)";
  const Camera kb4 = ReadOpenCvCamera(ros, "ros.yaml");
  EXPECT_EQ(kb4.type(), CameraModelType::kKannalaBrandt4);
  EXPECT_EQ(kb4.params()[1], 271.0);
  EXPECT_EQ(kb4.params()[7], -0.00004);
}

std::string OpenCvFile(const std::string& k, const std::string& d, const std::string& extra) {
  return "%YAML:1.0\n---\nimage_width: 800\nimage_height: 600\ncamera_matrix: !!opencv-matrix\n"
         "   rows: 3\n   cols: 3\n   dt: d\n   data: [" +
         k + "]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: " +
         std::to_string(std::count(d.begin(), d.end(), ',') + 1) + "\n   dt: d\n   data: [" + d +
         "]\n" + extra;
}

TEST_F(CameraIoTest, OpenCvErrorsNameTheField) {
  const std::string k = "500, 0, 400, 0, 500, 300, 0, 0, 1";
  ExpectErrorMentions(
      [&] { ReadOpenCvCamera("%YAML:1.0\n---\nimage_width: 800\nimage_height: 600\n", "a.yaml"); },
      {"a.yaml", "'camera_matrix'", "missing"});
  ExpectErrorMentions(
      [&] { ReadOpenCvCamera(OpenCvFile(k, "0.1, 0.01, 0.001, 0.0001", ""), "b.yaml"); },
      {"b.yaml", "'distortion_model'", "4 distortion coefficients"});
  ExpectErrorMentions(
      [&] {
        ReadOpenCvCamera(OpenCvFile(k, "0.1, 0.01, 0.001, 0.0001", "distortion_model: tps\n"),
                         "c.yaml");
      },
      {"'distortion_model'", "'tps'", "equidistant"});
  ExpectErrorMentions(
      [&] {
        ReadOpenCvCamera(OpenCvFile(k, "0.1, 0.01, 0.001", "distortion_model: equidistant\n"),
                         "d.yaml");
      },
      {"'distortion_coefficients'", "4 coefficients", "got 3"});
  ExpectErrorMentions(
      [&] { ReadOpenCvCamera(OpenCvFile(k, "0.1, .nan, 0.001, 0.0001, 0", ""), "e.yaml"); },
      {"'distortion_coefficients[1]'", "finite"});
  ExpectErrorMentions(
      [&] {
        ReadOpenCvCamera(OpenCvFile(k, "0.1, 0.01, 0.001, 0.0001, 0, 0.3, 0, 0", ""), "f.yaml");
      },
      {"'distortion_coefficients[5]'", "first 5"});
  ExpectErrorMentions(
      [&] {
        ReadOpenCvCamera(OpenCvFile("500, 2, 400, 0, 500, 300, 0, 0, 1", "0, 0, 0, 0, 0", ""),
                         "g.yaml");
      },
      {"'camera_matrix'", "no skew"});
  ExpectErrorMentions(
      [&] {
        ReadOpenCvCamera(OpenCvFile("-500, 0, 400, 0, 500, 300, 0, 0, 1", "0, 0, 0, 0, 0", ""),
                         "h.yaml");
      },
      {"h.yaml", "'fx'", "> 0"});
  ExpectErrorMentions([&] { ReadOpenCvCamera("not: [valid", "i.yaml"); }, {"i.yaml"});
}

TEST(LabCameraConfigTest, LoadsFromTheRepositoryAndBuiltIn) {
  const Camera from_file =
      ReadCameraFile(fs::path(PICKPLACE_SOURCE_DIR) / "config" / "lab_camera.yaml");
  EXPECT_EQ(from_file.type(), CameraModelType::kScaramuzza);
  EXPECT_EQ(from_file.width(), 800);
  EXPECT_EQ(from_file.height(), 600);
  ExpectSameCamera(LoadCamera("", "lab_camera.yaml"), from_file);
  // The lens sees the whole image.
  for (const Eigen::Vector2d& corner :
       {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(799.5, 599.5)}) {
    Eigen::Vector3d ray;
    EXPECT_TRUE(from_file.Unproject(corner, &ray));
  }
}

TEST(LabCameraConfigTest, IsMatlabsCalibrationInZeroBasedPixels) {
  PICKPLACE_REQUIRE_REAL_DATA(data_dir);
  const fs::path path = data_dir / "rbe3001-2021-a" / "matlab_session.json";
  if (!fs::exists(path)) GTEST_SKIP() << path << " absent";
  std::ifstream in(path);
  const nlohmann::json session = nlohmann::json::parse(in);
  const Camera camera =
      ReadCameraFile(fs::path(PICKPLACE_SOURCE_DIR) / "config" / "lab_camera.yaml");
  const Eigen::VectorXd& p = camera.params();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p[i], session["mapping_coefficients"][i].get<double>());
  EXPECT_EQ(p[4], session["distortion_center"][0].get<double>() - 1.0);
  EXPECT_EQ(p[5], session["distortion_center"][1].get<double>() - 1.0);
  EXPECT_EQ(p[6], session["stretch_matrix"][0][0].get<double>());
  EXPECT_EQ(p[7], session["stretch_matrix"][0][1].get<double>());
  EXPECT_EQ(p[8], session["stretch_matrix"][1][0].get<double>());
  EXPECT_EQ(session["stretch_matrix"][1][1].get<double>(), 1.0);
  EXPECT_EQ(camera.width(), session["image_size"][0].get<int>());
  EXPECT_EQ(camera.height(), session["image_size"][1].get<int>());
}

}  // namespace
}  // namespace pickplace::camera
