#include "pickplace/sim/synthetic_dataset.h"

#include <gtest/gtest.h>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/motion/forward_kinematics.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/testing/test_support.h"
#include "sim_test_support.h"

namespace pickplace::sim {
namespace {

namespace fs = std::filesystem;

using testing::LabTwin;
using testing::Scaled;

class SyntheticDatasetTest : public ::testing::Test {
 protected:
  fs::path Dir(const std::string& name) {
    const fs::path d =
        fs::temp_directory_path() / ("pickplace_synth_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(d);
    made_.push_back(d);
    return d;
  }
  void TearDown() override {
    for (const fs::path& d : made_) fs::remove_all(d);
  }
  std::vector<fs::path> made_;
};

TEST_F(SyntheticDatasetTest, SameSeedGivesByteIdenticalDatasets) {
  SyntheticDatasetOptions options;
  options.kind = SyntheticKind::kCalibration;
  options.images = Scaled(2);
  options.seed = ::pickplace::testing::TestSeed();
  const fs::path a = Dir("a"), b = Dir("b"), c = Dir("c");
  WriteSyntheticDataset(LabTwin(), options, a);
  WriteSyntheticDataset(LabTwin(), options, b);
  options.seed += 1;
  WriteSyntheticDataset(LabTwin(), options, c);
  int files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(a)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(ReadFileToString(e.path()), ReadFileToString(b / name)) << name;
    if (name.ends_with(".png")) {
      EXPECT_NE(ReadFileToString(e.path()), ReadFileToString(c / name)) << name;
    }
    ++files;
  }
  EXPECT_EQ(files, options.images + 2);  // the images, dataset.yaml, cell.yaml
}

TEST_F(SyntheticDatasetTest, CalibrationDatasetReadsBackWithConsistentTruth) {
  SyntheticDatasetOptions options;
  options.kind = SyntheticKind::kCalibration;
  options.images = Scaled(3);
  options.seed = ::pickplace::testing::TestSeed() + 1;
  const fs::path dir = Dir("calib");
  const SyntheticDatasetSummary summary = WriteSyntheticDataset(LabTwin(), options, dir);
  EXPECT_EQ(summary.images, options.images);
  const datasets::Dataset d = datasets::OpenDataset(dir);  // validates the truth's consistency
  ASSERT_TRUE(d.HasTruth());
  EXPECT_EQ(static_cast<int>(d.images.size()), options.images);
  EXPECT_EQ(d.truth->lens.camera().params(), LabTwin().lens().camera().params());
  const datasets::LoadedImages images = datasets::LoadImages(d);
  EXPECT_EQ(static_cast<int>(images.images.size()), options.images);
  for (const datasets::DatasetImage& image : d.images) {
    ASSERT_TRUE(image.truth);
    EXPECT_GE(image.truth->NumVisibleCorners(), options.calibration.min_visible_corners);
    // Each visible corner is the true lens's projection of the board corner.
    for (int k = 0; k < d.board.NumInnerCorners(); ++k) {
      Eigen::Vector2d px;
      ASSERT_TRUE(
          d.truth->lens.Project(image.truth->camera_T_board * d.board.CornerPoint(k), &px) ||
          !image.truth->corners[k].in_image);
      if (image.truth->corners[k].in_image) {
        EXPECT_NEAR((px - image.truth->corners[k].pixel).norm(), 0.0, 1e-9);
      }
    }
  }
  const cell::WorkCell cell = cell::ReadWorkCellFile(dir / d.truth->cell_file);
  EXPECT_TRUE(cell.base_T_camera.isApprox(d.truth->base_T_camera, 1e-12));
}

TEST_F(SyntheticDatasetTest, GridSceneHasABallOnEveryInnerCorner) {
  SyntheticDatasetOptions options;
  options.kind = SyntheticKind::kBallScene;
  options.images = 1;
  options.balls.grid = true;
  const fs::path dir = Dir("grid");
  WriteSyntheticDataset(LabTwin(), options, dir);
  const datasets::Dataset d = datasets::OpenDataset(dir);
  const datasets::ImageTruth& t = *d.images[0].truth;
  ASSERT_EQ(static_cast<int>(t.balls.size()), d.board.NumInnerCorners());
  for (int k = 0; k < d.board.NumInnerCorners(); ++k) {
    const datasets::BallTruth& b = t.balls[k];
    EXPECT_TRUE(b.on_board);
    const Eigen::Vector3d p_board = t.base_T_board.inverse() * b.p_base;
    EXPECT_NEAR((p_board.head<2>() - d.board.CornerPoint(k).head<2>()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(p_board.z(), -b.radius_mm, 1e-9);  // resting on the board
    EXPECT_FALSE(t.corners[k].visible);            // the ball hides its corner
  }
}

TEST_F(SyntheticDatasetTest, RandomScenesVaryLightAndHaveSortedAndTouchingBalls) {
  const Twin& twin = LabTwin();
  BallSceneOptions options;
  options.balls = 14;
  options.off_board_fraction = 0.3;
  options.touching_fraction = 0.5;
  int off_board = 0, touching = 0, in_bins = 0, set_aside = 0, near_edge = 0;
  double min_light = 10, max_light = 0;
  const cell::WorkCell& cell = twin.cell();
  const cell::Board& board = cell.board;
  // The printed sheet: the squares and their white margin, in the board frame [mm].
  const double sheet_lo = -board.square_mm - board.margin_mm;
  const Eigen::Vector2d sheet_hi(board.InnerCols() * board.square_mm + board.margin_mm,
                                 board.InnerRows() * board.square_mm + board.margin_mm);
  const Eigen::Isometry3d camera_T_base = cell.base_T_camera.inverse();
  for (int s = 0; s < 20; ++s) {
    const Scene scene = SampleBallScene(twin, options, ::pickplace::testing::TestSeed() + s);
    min_light = std::min(min_light, scene.lighting.level);
    max_light = std::max(max_light, scene.lighting.level);
    for (size_t i = 0; i < scene.balls.size(); ++i) {
      const Ball& ball = scene.balls[i];
      if (!cell.IsOverBoard(ball.p_base)) {
        ++off_board;
        const cell::Bin* bin = cell.FindBin(ball.color);
        if (bin != nullptr && (ball.p_base.head<2>() - bin->center_mm).cwiseAbs().maxCoeff() <
                                  0.5 * bin->size_mm.x()) {
          ++in_bins;
        } else {
          // Set aside in view: off the sheet (centre at least 1 mm beyond its edge), in the
          // image, resting on the plate (board z = -r) or on the table, in no bin.
          ++set_aside;
          const Eigen::Vector3d p_board = scene.base_T_board.inverse() * ball.p_base;
          const double beyond = std::max({sheet_lo - p_board.x(), sheet_lo - p_board.y(),
                                          p_board.x() - sheet_hi.x(), p_board.y() - sheet_hi.y()});
          EXPECT_GE(beyond, 1.0) << "on the sheet: " << p_board.transpose();
          near_edge += beyond < 10.0;
          Eigen::Vector2d uv;
          EXPECT_TRUE(twin.lens().Project(camera_T_base * ball.p_base, &uv) &&
                      twin.lens().IsInImage(uv, ball.radius_mm))
              << "out of view: " << ball.p_base.transpose();
          const bool on_plate = std::abs(p_board.z() + ball.radius_mm) < 1e-9;
          const bool on_table = std::abs(ball.p_base.z() - cell.table_z_mm - ball.radius_mm) < 1e-9;
          EXPECT_TRUE(on_plate || on_table) << "floating: " << ball.p_base.transpose();
          for (const cell::Bin& b : cell.bins) {
            const Eigen::Vector2d from_footprint =
                (ball.p_base.head<2>() - b.center_mm).cwiseAbs() - 0.5 * b.size_mm.head<2>();
            EXPECT_GE(from_footprint.cwiseMax(0.0).norm(), ball.radius_mm)
                << "in the " << b.color << " bin";
          }
        }
      }
      for (size_t j = i + 1; j < scene.balls.size(); ++j) {
        const double gap = (scene.balls[i].p_base - scene.balls[j].p_base).norm() -
                           scene.balls[i].radius_mm - scene.balls[j].radius_mm;
        EXPECT_GE(gap, 0.0) << "balls overlap";
        if (gap < 0.5) ++touching;
      }
    }
  }
  EXPECT_GT(off_board, 20);
  // Every colour of the lab cell has a bin; set_aside_fraction of the sorted balls stay in view.
  EXPECT_GT(in_bins, 0);
  EXPECT_GT(set_aside, 0.2 * off_board);
  EXPECT_GT(near_edge, 0);
  EXPECT_GT(touching, 10);
  EXPECT_LT(min_light, 0.8);
  EXPECT_GT(max_light, 1.2);
}

TEST_F(SyntheticDatasetTest, GripperSequenceHoldsTheBallAtTheToolPoint) {
  const Twin& twin = LabTwin();
  GripperSequenceOptions options;
  int made = 0;
  const int poses = testing::kSanitized ? 2 : 6;
  for (int s = 0; s < poses; ++s) {
    const std::optional<Scene> scene =
        SampleGripperScene(twin, options, ::pickplace::testing::TestSeed() + s);
    if (!scene) continue;
    ++made;
    ASSERT_EQ(scene->balls.size(), 1u);
    const Eigen::Vector3d tool = motion::ToolPosition<double>(twin.robot(), *scene->joint_angles);
    EXPECT_NEAR((scene->balls[0].p_base - tool).norm(), 0.0, 1e-9);
    const datasets::ImageTruth t = ComputeTruth(*scene, twin.lens());
    EXPECT_TRUE(t.balls[0].in_gripper);
    EXPECT_GE(t.balls[0].visible_fraction, options.min_visible_fraction);
    ASSERT_TRUE(t.joint_angles);
    EXPECT_TRUE(twin.robot().WithinLimits(*t.joint_angles));
  }
  EXPECT_GE(made, poses - 1);
}

TEST_F(SyntheticDatasetTest, InvalidOptionsAreErrors) {
  SyntheticDatasetOptions options;
  options.images = 0;
  EXPECT_THROW(WriteSyntheticDataset(LabTwin(), options, Dir("bad")), Error);
  options.images = 1;
  options.calibration.max_tilt_deg = 95;
  EXPECT_THROW(WriteSyntheticDataset(LabTwin(), options, Dir("bad2")), Error);
  BallSceneOptions balls;
  balls.colors = {"black"};
  EXPECT_THROW(LabTwin().Render(SampleBallScene(LabTwin(), balls, 1), RenderOptions(), 1), Error);
}

}  // namespace
}  // namespace pickplace::sim
