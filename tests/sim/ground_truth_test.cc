#include "pickplace/sim/ground_truth.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"
#include "sim_test_support.h"

namespace pickplace::sim {
namespace {

using testing::LabTwin;
using testing::Scaled;

double SrgbToLinear(double v8) {
  const double s = v8 / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

// A flat-lit scene: a uniform grey world so a ball's coverage of each pixel can be read back
// from the image, alpha = 1 - green / green_background (the ball has no green).
Scene FlatScene(const Twin& twin) {
  Scene scene(twin.cell());
  scene.lighting = Lighting();
  scene.lighting.directional = 0.0;
  scene.lighting.lamp = 0.0;
  scene.lighting.specular = 0.0;
  scene.lighting.ambient = 1.0;
  scene.lighting.tint_rgb = Eigen::Vector3d::Ones();
  scene.lighting.ball_shadows = 0.0;
  const Eigen::Vector3d grey = Eigen::Vector3d::Constant(0.5);
  scene.appearance.paper = scene.appearance.ink = scene.appearance.plate = grey;
  scene.appearance.wood_light = scene.appearance.wood_dark = grey;
  scene.appearance.bin = scene.appearance.obstacle = grey;
  scene.cell.bins.clear();
  scene.cell.obstacles.clear();
  scene.appearance.balls["red"] = {0.9, 0.0, 0.0};
  return scene;
}

TEST(GroundTruthTest, CornersAreTheLensProjectionsAndTheArmHidesTheTopRows) {
  const Twin& twin = LabTwin();
  const Scene scene = twin.EmptyScene();
  const datasets::ImageTruth truth = ComputeTruth(scene, twin.lens());
  const cell::Board& board = twin.cell().board;
  ASSERT_EQ(static_cast<int>(truth.corners.size()), board.NumInnerCorners());
  int hidden = 0;
  for (int k = 0; k < board.NumInnerCorners(); ++k) {
    Eigen::Vector2d px;
    ASSERT_TRUE(twin.lens().Project(truth.camera_T_board * board.CornerPoint(k), &px));
    EXPECT_EQ(px, truth.corners[k].pixel);
    EXPECT_TRUE(truth.corners[k].in_image) << k;
    if (!truth.corners[k].visible) {
      ++hidden;
      // As in the real photos, only the two rows nearest the arm are hidden.
      EXPECT_LE(board.CornerRow(k), 1) << "corner " << k;
    }
  }
  EXPECT_GT(hidden, 2);
  // Without the arm every corner is visible.
  Scene no_arm = scene;
  no_arm.arm.reset();
  EXPECT_EQ(ComputeTruth(no_arm, twin.lens()).NumVisibleCorners(), board.NumInnerCorners());
}

TEST(GroundTruthTest, HiddenCornersAreCoveredInTheImageAndVisibleOnesAreSaddles) {
  const Twin& twin = LabTwin();
  const Scene scene = twin.EmptyScene();
  Scene no_arm = scene;
  no_arm.arm.reset();
  const SyntheticImage shot = twin.Render(scene, RenderOptions::Sharp(), 1);
  const SyntheticImage bare = twin.Render(no_arm, RenderOptions::Sharp(), 1);
  cv::Mat gray, bare_gray;
  cv::cvtColor(shot.image, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bare.image, bare_gray, cv::COLOR_BGR2GRAY);
  // Pixels the arm changes by more than this many grey levels are covered by it.
  constexpr int kCoveredGreyLevels = 30;
  // A hidden corner's clearance ring is at least this much covered by the arm.
  constexpr double kMinCoveredFraction = 0.01;
  const cell::Board& board = twin.cell().board;
  const TruthOptions options;
  int hidden = 0;
  for (int k = 0; k < board.NumInnerCorners(); ++k) {
    const datasets::CornerTruth& c = shot.truth.corners[k];
    // The clearance ring's radius in pixels, from the distance to the next corner.
    const int col = board.CornerCol(k) < board.InnerCols() - 1 ? board.CornerCol(k) + 1
                                                               : board.CornerCol(k) - 1;
    const double square_px =
        (shot.truth.corners[board.CornerIndex(col, board.CornerRow(k))].pixel - c.pixel).norm();
    const int r = static_cast<int>(options.corner_clearance_squares * square_px);
    const cv::Point p(static_cast<int>(std::lround(c.pixel.x())),
                      static_cast<int>(std::lround(c.pixel.y())));
    const cv::Rect rect =
        cv::Rect(p.x - r, p.y - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, gray.cols, gray.rows);
    const double area = static_cast<double>(rect.area());
    const double dark = cv::countNonZero(gray(rect) < 60) / area;
    cv::Mat change;
    cv::absdiff(gray(rect), bare_gray(rect), change);
    const double covered = cv::countNonZero(change > kCoveredGreyLevels) / area;
    if (c.visible) {
      EXPECT_NEAR(dark, 0.5, 0.15) << "visible corner " << k;  // a clean saddle
      EXPECT_EQ(covered, 0.0) << "visible corner " << k;       // the arm is not near it
    } else {
      ++hidden;
      EXPECT_GT(covered, kMinCoveredFraction) << "hidden corner " << k;  // the arm is over it
    }
  }
  EXPECT_GT(hidden, 0);  // the rest pose's gripper hangs over the top rows
}

TEST(GroundTruthTest, BallOnACornerHidesItButNotItsNeighbours) {
  const Twin& twin = LabTwin();
  Scene scene = twin.EmptyScene();
  scene.arm.reset();
  const cell::Board& board = twin.cell().board;
  const int col = 4, row = 3;
  scene.balls.push_back({"red", 10.0, twin.cell().BallOnBoard(col * 25.0, row * 25.0, 10.0)});
  const datasets::ImageTruth truth = ComputeTruth(scene, twin.lens());
  EXPECT_FALSE(truth.corners[board.CornerIndex(col, row)].visible);
  EXPECT_TRUE(truth.corners[board.CornerIndex(col, row)].in_image);
  EXPECT_TRUE(truth.corners[board.CornerIndex(col - 2, row)].visible);
  ASSERT_EQ(truth.balls.size(), 1u);
  EXPECT_TRUE(truth.balls[0].on_board);
  EXPECT_NEAR(truth.balls[0].visible_fraction, 1.0, 1e-12);
}

// The silhouette centroid is the centroid of what the ball covers in the image: measured on a
// flat-lit render, it agrees to a few hundredths of a pixel, and near the image border it differs
// clearly from the projection of the ball's centre (the fisheye stretches the outer side).
TEST(GroundTruthTest, SilhouetteCentroidMatchesTheRenderedBall) {
  const Twin& twin = LabTwin();
  const cell::WorkCell& cell = twin.cell();
  // The first ball is near the image border, where the fisheye separates the two centres.
  std::vector<Eigen::Vector2d> board_xy = {{-20, 140}, {100, 60}, {210, 0}, {200, 115}};
  board_xy.resize(Scaled(static_cast<int>(board_xy.size())));
  double worst_bias = 0.0;
  for (const Eigen::Vector2d& xy : board_xy) {
    Scene scene = FlatScene(twin);
    scene.balls.push_back({"red", 12.0, cell.BallOnBoard(xy.x(), xy.y(), 12.0)});
    const SyntheticImage shot = twin.Render(scene, RenderOptions::Sharp(), 1);
    const datasets::BallTruth& ball = shot.truth.balls[0];
    ASSERT_GT(ball.visible_fraction, 0.999);
    const double background = SrgbToLinear(shot.image.at<cv::Vec3b>(5, 400)[1]);
    double sum = 0.0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    const int r = 60;
    for (int y = std::max(0, int(ball.center_px.y()) - r);
         y < std::min(600, int(ball.center_px.y()) + r); ++y) {
      for (int x = std::max(0, int(ball.center_px.x()) - r);
           x < std::min(800, int(ball.center_px.x()) + r); ++x) {
        const double alpha = std::clamp(
            1.0 - SrgbToLinear(shot.image.at<cv::Vec3b>(y, x)[1]) / background, 0.0, 1.0);
        sum += alpha;
        moment += alpha * Eigen::Vector2d(x, y);
      }
    }
    const Eigen::Vector2d measured = moment / sum;
    EXPECT_LT((measured - ball.silhouette_px).norm(), 0.05) << xy.transpose();
    worst_bias = std::max(worst_bias, (ball.silhouette_px - ball.center_px).norm());
  }
  EXPECT_GT(worst_bias, 0.2);
}

TEST(GroundTruthTest, BallCutByTheBorderOrUnderTheGripperIsPartlyVisible) {
  const Twin& twin = LabTwin();
  Scene scene = twin.EmptyScene();
  scene.arm.reset();
  // A ball whose centre projects onto the image's left edge: about half of it is in the image.
  Eigen::Vector3d ray;
  ASSERT_TRUE(twin.lens().Unproject({-0.5, 300.0}, &ray));
  const Eigen::Vector3d p_camera = ray * 300.0;
  scene.balls.push_back({"green", 10.0, twin.cell().base_T_camera * p_camera});
  datasets::ImageTruth truth = ComputeTruth(scene, twin.lens());
  EXPECT_NEAR(truth.balls[0].visible_fraction, 0.5, 0.03);
  // The gripper's jaws straddle a ball right under the tool point.
  Scene held = twin.EmptyScene();
  const Eigen::Vector3d q = held.joint_angles.value();
  held.balls.push_back({"orange", 10.0, twin.HeldBallCenter(q), true});
  truth = ComputeTruth(held, twin.lens());
  EXPECT_TRUE(truth.balls[0].in_gripper);
  EXPECT_FALSE(truth.balls[0].on_board);
  EXPECT_LT(truth.balls[0].visible_fraction, 1.0);
}

}  // namespace
}  // namespace pickplace::sim
