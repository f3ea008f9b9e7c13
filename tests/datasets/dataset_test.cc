#include "pickplace/datasets/dataset.h"

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "pickplace/camera/camera_io.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::datasets {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pickplace_dataset_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void WriteImage(const std::string& name, int w = 64, int h = 48) {
    cv::Mat image(h, w, CV_8UC3, cv::Scalar(10, 20, 30));
    ASSERT_TRUE(cv::imwrite((dir_ / name).string(), image));
  }
  void WriteText(const std::string& name, const std::string& text) {
    WriteFileAtomically(dir_ / name, text);
  }

  // A dataset with full truth for a 64x48 camera.
  Dataset MakeTruthDataset() {
    // The lab lens scaled to 64x48 (pixels by s: a0 by s, a_i by s^(1-i), the centre by s), so
    // that it still covers its image.
    const camera::Camera camera = camera::LoadCamera("", "lab_camera.yaml");
    constexpr double s = 64.0 / 800.0;
    Eigen::VectorXd params = camera.params();
    params[0] *= s;
    params[1] /= s;
    params[2] /= s * s;
    params[3] /= s * s * s;
    params[4] *= s;
    params[5] *= s;
    const camera::Camera small(camera.type(), 64, 48, params);
    Dataset d;
    d.dir = dir_;
    d.board = cell::Board::Parse("4x5@20mm");
    d.generator = "test";
    d.description = "two images";
    d.truth.emplace(TrueLens(small, LensResidual::Centered(64, 48, 0.3, 40.0)));
    d.truth->base_T_camera.translation() << 1, 2, 300;
    d.truth->base_T_camera.linear() =
        Eigen::AngleAxisd(3.0, Eigen::Vector3d(0.1, 1, 0).normalized()).toRotationMatrix();
    d.truth->base_T_board.translation() << 0, -100, 0;
    d.truth->cell_file = "cell.yaml";
    std::mt19937_64 rng(testing::TestSeed());
    std::uniform_real_distribution<double> u(-50, 50);
    for (int i = 0; i < 2; ++i) {
      ImageTruth t;
      t.base_T_board.translation() << u(rng), u(rng), u(rng);
      t.base_T_board.linear() =
          Eigen::AngleAxisd(u(rng) / 50, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      t.camera_T_board = d.truth->base_T_camera.inverse() * t.base_T_board;
      for (int k = 0; k < d.board.NumInnerCorners(); ++k) {
        CornerTruth c;
        c.pixel << u(rng) + 32, u(rng) / 3 + 24;
        c.in_image = k % 3 != 0;
        c.visible = c.in_image && k % 2 == 0;
        t.corners.push_back(c);
      }
      BallTruth b;
      b.color = "red";
      b.radius_mm = 10;
      b.p_base << u(rng), u(rng), 10;
      b.center_px << 1.0 / 3.0, u(rng);
      b.silhouette_px << 0.1 + 1e-12, u(rng);
      b.visible_fraction = 0.75;
      b.on_board = true;
      t.balls.push_back(b);
      t.joint_angles = Eigen::Vector3d(0.1, -0.2, 0.3);
      t.light_level = 0.7;
      t.tint_rgb << 1.1, 1.0, 0.9;
      d.images.push_back({"img_" + std::to_string(i) + ".png", t});
      WriteImage(d.images.back().file);
    }
    d.image_size = Eigen::Vector2i(64, 48);
    return d;
  }

  fs::path dir_;
};

TEST_F(DatasetTest, ManifestRoundTripIsExact) {
  const Dataset d = MakeTruthDataset();
  WriteManifest(d);
  const Dataset r = OpenDataset(dir_);
  EXPECT_EQ(r.board.ToString(), d.board.ToString());
  EXPECT_EQ(r.generator, "test");
  ASSERT_TRUE(r.truth);
  EXPECT_EQ(r.truth->lens.camera().params(), d.truth->lens.camera().params());
  EXPECT_EQ(r.truth->lens.residual().amplitude_px, 0.3);
  EXPECT_TRUE(r.truth->base_T_camera.isApprox(d.truth->base_T_camera, 1e-15));
  ASSERT_EQ(r.images.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const ImageTruth& a = *d.images[i].truth;
    const ImageTruth& b = *r.images[i].truth;
    EXPECT_TRUE(a.camera_T_board.isApprox(b.camera_T_board, 1e-15));
    ASSERT_EQ(a.corners.size(), b.corners.size());
    for (size_t k = 0; k < a.corners.size(); ++k) {
      EXPECT_EQ(a.corners[k].pixel, b.corners[k].pixel);  // bit-exact through the text
      EXPECT_EQ(a.corners[k].in_image, b.corners[k].in_image);
      EXPECT_EQ(a.corners[k].visible, b.corners[k].visible);
    }
    ASSERT_EQ(b.balls.size(), 1u);
    EXPECT_EQ(a.balls[0].center_px, b.balls[0].center_px);
    EXPECT_EQ(a.balls[0].silhouette_px, b.balls[0].silhouette_px);
    EXPECT_EQ(b.balls[0].color, "red");
    EXPECT_NEAR((*b.joint_angles - *a.joint_angles).norm(), 0.0, 1e-15);
  }
  const LoadedImages images = LoadImages(r);
  EXPECT_EQ(images.images.size(), 2u);
  EXPECT_TRUE(images.problems.empty());
}

TEST_F(DatasetTest, MalformedManifestsNameTheField) {
  const Dataset d = MakeTruthDataset();
  WriteManifest(d);
  const std::string good = ReadFileToString(dir_ / kManifestName);
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& what) {
    std::string text = good;
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    WriteText(kManifestName, text);
    try {
      OpenDataset(dir_);
      ADD_FAILURE() << "no error for " << to;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
      EXPECT_THAT(e.what(), HasSubstr("dataset.yaml"));
    }
  };
  expect_error("format: pickplace-dataset", "format: other", "format");
  expect_error("version: 1", "version: 7", "version");
  expect_error("squares_rows: 4", "squares_rows: 2", "board");
  expect_error("visible_fraction: 0.75", "visible_fraction: 1.5", "visible_fraction");
  expect_error("file: img_1.png", "file: img_0.png", "listed twice");
  expect_error("file: img_1.png", "file: ../img_1.png", "inside the dataset folder");
  expect_error("radius_mm: 10", "radius_mm: .nan", "radius_mm");
  expect_error("description:", "colour:", "unknown key 'colour'");
}

TEST_F(DatasetTest, CornerCountAndPoseConsistencyAreChecked) {
  Dataset d = MakeTruthDataset();
  d.images[0].truth->corners.pop_back();
  WriteManifest(d);
  EXPECT_THAT([&] { OpenDataset(dir_); },
              ::testing::ThrowsMessage<Error>(HasSubstr("inner corners")));
  d = MakeTruthDataset();
  d.images[1].truth->camera_T_board.translation().x() += 0.01;
  WriteManifest(d);
  EXPECT_THAT([&] { OpenDataset(dir_); },
              ::testing::ThrowsMessage<Error>(HasSubstr("images[1].truth.camera_T_board")));
}

TEST_F(DatasetTest, PlainFolderNeedsABoardAndListsImagesInNaturalOrder) {
  for (const char* name : {"Image100.png", "Image81.png", "Image9.jpg", "notes.txt"}) {
    if (std::string(name).ends_with(".txt")) {
      WriteText(name, "not an image");
    } else {
      WriteImage(name);
    }
  }
  EXPECT_THAT([&] { OpenDataset(dir_); }, ::testing::ThrowsMessage<Error>(HasSubstr("--board")));
  const Dataset d = OpenDataset(dir_, cell::Board::Parse("7x10@25mm"));
  ASSERT_EQ(d.images.size(), 3u);
  EXPECT_EQ(d.images[0].file, "Image9.jpg");
  EXPECT_EQ(d.images[1].file, "Image81.png");
  EXPECT_EQ(d.images[2].file, "Image100.png");
  EXPECT_FALSE(d.HasTruth());
}

TEST_F(DatasetTest, UnreadableImagesAreReportedByNameAndNoneUsableIsAnError) {
  WriteImage("good.png");
  WriteText("broken.png", "this is not a PNG");
  WriteImage("small.png", 32, 24);
  Dataset d = OpenDataset(dir_, cell::Board());
  d.image_size = Eigen::Vector2i(64, 48);
  d.images.push_back({"missing.png", std::nullopt});
  const LoadedImages loaded = LoadImages(d);
  ASSERT_EQ(loaded.images.size(), 1u);
  EXPECT_EQ(d.images[loaded.images[0].index].file, "good.png");
  ASSERT_EQ(loaded.problems.size(), 3u);
  std::string all;
  for (const ImageProblem& p : loaded.problems) all += p.file + ": " + p.reason + "\n";
  EXPECT_THAT(all, HasSubstr("broken.png: not an image"));
  EXPECT_THAT(all, HasSubstr("small.png: is 32x24"));
  // Without a known size, the size most readable images have sets it (a tie: the first).
  const LoadedImages plain = LoadImages(OpenDataset(dir_, cell::Board()));
  ASSERT_EQ(plain.images.size(), 1u);
  ASSERT_EQ(plain.problems.size(), 2u);
  EXPECT_EQ(plain.problems[1].file, "small.png");
  EXPECT_THAT(all, HasSubstr("missing.png: file not found"));

  fs::remove(dir_ / "good.png");
  fs::remove(dir_ / "small.png");
  const Dataset none = OpenDataset(dir_, cell::Board());
  EXPECT_THAT([&] { LoadImages(none); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no usable image")));
}

TEST_F(DatasetTest, MissingFolderAndEmptyFolderAreErrors) {
  EXPECT_THAT([&] { OpenDataset(dir_ / "nope", cell::Board()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("not found")));
  EXPECT_THAT([&] { OpenDataset(dir_, cell::Board()); },
              ::testing::ThrowsMessage<Error>(HasSubstr("no images")));
}

TEST_F(DatasetTest, BoardGivenOnTheCommandLineMustMatchTheManifest) {
  WriteManifest(MakeTruthDataset());
  EXPECT_NO_THROW(OpenDataset(dir_, cell::Board::Parse("4x5@20mm")));
  EXPECT_THAT([&] { OpenDataset(dir_, cell::Board::Parse("7x10@25mm")); },
              ::testing::ThrowsMessage<Error>(HasSubstr("manifest says")));
}

}  // namespace
}  // namespace pickplace::datasets
