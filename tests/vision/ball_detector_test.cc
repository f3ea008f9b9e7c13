// The ball detector on the digital twin's images, against exact truth: each hard case
// (lighting, tint, touching balls of one and of different colours, the gripper hiding part of a
// ball, balls off the board), seeded random scenes, and bad input.
#include "pickplace/vision/ball_detector.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/inverse_kinematics.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/detection_scoring.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::vision {
namespace {

using testing::Percentile;
using testing::SceneScore;
using testing::ScoreDetections;

// Centre accuracy asserted per test: the goal is a 0.3 px median. Single balls are worse where a
// ball's dark side meets a black square or its own cast shadow (up to ~3.5 px measured over 30
// scenes); kMaxErrorPx catches gross failures (a wrong blob, a bad split).
constexpr double kMedianErrorPx = 0.3;
constexpr double kMaxErrorPx = 4.0;

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

const ColorClasses& Classes() {
  static const ColorClasses classes = LoadColorClasses("");
  return classes;
}

const BoardRegion& CellRegion() {
  static const BoardRegion region = BoardRegion::FromWorkCell(LabTwin().cell());
  return region;
}

struct Shot {
  sim::SyntheticImage image;
  BallDetectionResult result;
  SceneScore score;
};

Shot DetectIn(const sim::Scene& scene, uint64_t seed, const BoardRegion* region = &CellRegion(),
              const sim::Twin& twin = LabTwin()) {
  Shot shot{twin.Render(scene, sim::RenderOptions{}, seed), {}, {}};
  BallDetector detector(Classes());
  shot.result = detector.Detect(shot.image.image, region);
  shot.score = ScoreDetections(shot.image.truth, shot.result, Classes(), "scene");
  return shot;
}

// All required balls found with the right colour and region, nothing false, centres accurate.
void ExpectPerfect(const SceneScore& s, double max_error_px = kMaxErrorPx) {
  EXPECT_EQ(s.found, s.required);
  EXPECT_EQ(s.false_detections, 0);
  EXPECT_EQ(s.wrong_color, 0);
  EXPECT_EQ(s.wrong_region, 0);
  for (const std::string& p : s.problems) ADD_FAILURE() << p;
  for (double e : s.errors_px) EXPECT_LT(e, max_error_px);
}

// A ball of `color` resting on the board at board (x, y) [mm].
sim::Ball OnBoard(const std::string& color, double x_mm, double y_mm) {
  const cell::WorkCell& cell = LabTwin().cell();
  const double r = cell.BallRadius(color);
  return {color, r, cell.BallOnBoard(x_mm, y_mm, r), false};
}

// One ball of each colour class in the colour file, spread over the board away from the arm at
// rest: six to a row 40 mm apart, rows 45 mm apart toward the arm.
sim::Scene EveryColour() {
  constexpr int kPerRow = 6;
  sim::Scene scene = LabTwin().EmptyScene();
  const std::vector<ColorClass>& classes = Classes().classes();
  for (size_t i = 0; i < classes.size(); ++i) {
    const double col = static_cast<double>(i % kPerRow), row = static_cast<double>(i / kPerRow);
    scene.balls.push_back(
        OnBoard(classes[i].name, 20.0 + 40.0 * col, 120.0 - 15.0 * (i % 2) - 45.0 * row));
  }
  return scene;
}

class LightingTest : public ::testing::TestWithParam<std::tuple<double, double>> {};

// Light from 50% to 150%, warm and cool tints: every colour found and named.
TEST_P(LightingTest, EveryColourFoundAndNamed) {
  const auto [level, tint] = GetParam();
  sim::Scene scene = EveryColour();
  scene.lighting.level = level;
  scene.lighting.tint_rgb =
      scene.lighting.tint_rgb.cwiseProduct(Eigen::Vector3d(1.0 + tint, 1.0, 1.0 - tint));
  const Shot shot = DetectIn(scene, 11);
  EXPECT_EQ(shot.score.required, static_cast<int>(scene.balls.size()));
  ExpectPerfect(shot.score);
  EXPECT_LE(Percentile(shot.score.errors_px, 0.5), kMedianErrorPx);
  // The white balance found the paper.
  EXPECT_GE(shot.result.summary.white_samples, 10);
}

INSTANTIATE_TEST_SUITE_P(LightAndTint, LightingTest,
                         ::testing::Values(std::make_tuple(0.5, 0.0), std::make_tuple(1.5, 0.0),
                                           std::make_tuple(1.0, 0.15), std::make_tuple(1.0, -0.15),
                                           std::make_tuple(0.5, 0.15),
                                           std::make_tuple(1.5, -0.15)));

TEST(WhiteBalanceTest, GainsUndoTheTint) {
  sim::Scene warm = EveryColour();
  sim::Scene cool = EveryColour();
  const double tint = 0.15;
  warm.lighting.tint_rgb = Eigen::Vector3d(1.0 + tint, 1.0, 1.0 - tint);
  cool.lighting.tint_rgb = Eigen::Vector3d(1.0 - tint, 1.0, 1.0 + tint);
  const auto& w = DetectIn(warm, 3).result.summary.white_gains_bgr;
  const auto& c = DetectIn(cool, 3).result.summary.white_gains_bgr;
  // A warm light needs more blue gain than red gain, a cool one the opposite.
  EXPECT_GT(w[0] / w[2], 1.1);
  EXPECT_LT(c[0] / c[2], 1.0 / 1.1);
}

TEST(BallDetectorTest, TouchingBallsOfOneColourAreSplit) {
  sim::Scene scene = LabTwin().EmptyScene();
  const double gap = 20.2;  // two radii and the twin's 0.2 mm touching gap
  scene.balls = {OnBoard("green", 60.0, 100.0), OnBoard("green", 60.0 + gap, 100.0),
                 OnBoard("blue", 150.0, 60.0), OnBoard("blue", 150.0, 60.0 + gap),
                 OnBoard("blue", 150.0 + gap, 60.0)};
  const Shot shot = DetectIn(scene, 5);
  EXPECT_EQ(shot.score.required, 5);
  ExpectPerfect(shot.score);
  // The three blue balls touch in the image and are split; the green pair may separate already in
  // the mask (the dark contact between them is too dark to classify).
  int split = 0;
  for (const DetectedBall& b : shot.result.balls) split += b.split;
  EXPECT_GE(split, 3);
}

TEST(BallDetectorTest, TouchingBallsOfDifferentColoursSeparate) {
  sim::Scene scene = LabTwin().EmptyScene();
  const double gap = 20.2;
  scene.balls = {OnBoard("red", 60.0, 100.0), OnBoard("orange", 60.0 + gap, 100.0),
                 OnBoard("yellow", 60.0 + 2 * gap, 100.0), OnBoard("blue", 170.0, 80.0),
                 OnBoard("purple", 170.0 + gap, 80.0)};
  const Shot shot = DetectIn(scene, 6);
  EXPECT_EQ(shot.score.required, 5);
  ExpectPerfect(shot.score);
}

TEST(BallDetectorTest, BallPartlyHiddenByTheGripper) {
  // The gripper hovering low and to one side over a ball, as the twin's scenes place it.
  const sim::Twin& twin = LabTwin();
  sim::Scene scene = twin.EmptyScene();
  scene.balls = {OnBoard("orange", 100.0, 60.0), OnBoard("purple", 200.0, 130.0)};
  const sim::Ball& target = scene.balls[0];
  const Eigen::Vector3d tool = target.p_base + Eigen::Vector3d(8.0, 6.0, target.radius_mm + 14.0);
  const motion::IkSummary ik = motion::SolveIk(twin.robot(), tool, twin.RestJointAngles());
  ASSERT_NE(ik.Best(), nullptr);
  twin.PoseArm(&scene, ik.Best()->q);
  const Shot shot = DetectIn(scene, 7);
  const double visible = shot.image.truth.balls[0].visible_fraction;
  ASSERT_LT(visible, 0.999) << "the gripper should hide part of the ball";
  // The truth's visible-part centroid: the whole silhouette's centre for the free ball, moved
  // away from it for the hidden one.
  const datasets::BallTruth& free_ball = shot.image.truth.balls[1];
  EXPECT_LT((free_ball.visible_silhouette_px - free_ball.silhouette_px).norm(), 0.05);
  const datasets::BallTruth& hidden = shot.image.truth.balls[0];
  if (visible > 0.0) {
    EXPECT_GT((hidden.visible_silhouette_px - hidden.silhouette_px).norm(), 0.1);
  }
  if (visible >= testing::kRequiredVisibleFraction) {
    EXPECT_EQ(shot.score.required, 2);
  }
  ExpectPerfect(shot.score);
}

// The lab cell with its red bin where the camera sees into it (the lab cell's bins stand just
// beyond the image's edges). Bins are neutral plastic with a label strip of their colour.
cell::WorkCell CellWithBinInView() {
  cell::WorkCell cell = cell::LoadWorkCell("");
  constexpr double kBinSizeMm = 55.0, kBinHeightMm = 30.0, kWallMm = 3.0;
  cell.bins = {{"red", Eigen::Vector2d(-70.0, -130.0),
                Eigen::Vector3d(kBinSizeMm, kBinSizeMm, kBinHeightMm), kWallMm}};
  return cell;
}

// Sorted balls in a bin, one of the bin's own colour, are found and reported off the board; the
// bin's red label strip (not round, not ball-sized) is no ball. Then sorted balls set aside in
// view in the lab cell.
TEST(BallDetectorTest, BallsOffTheBoardAreReportedSeparately) {
  static const sim::Twin twin(CellWithBinInView(), motion::RobotModel::Load());
  const cell::WorkCell& cell = twin.cell();
  sim::Scene scene = twin.EmptyScene();
  scene.balls = {OnBoard("green", 100.0, 100.0), OnBoard("yellow", 0.0, 0.0)};
  const cell::Bin* bin = cell.FindBin("red");
  ASSERT_NE(bin, nullptr);
  const double r = cell.BallRadius("red");
  // Side by side against the far wall (the camera looks in over the wall at base +x).
  const double far_x = bin->center_mm.x() - (0.5 * bin->size_mm.x() - bin->wall_mm - r);
  for (const auto& [colour, dy] :
       {std::pair<std::string, double>{"red", r + 1.0}, {"blue", -r - 1.0}}) {
    scene.balls.push_back(
        {colour, r,
         Eigen::Vector3d(far_x, bin->center_mm.y() + dy, cell.table_z_mm + bin->wall_mm + r),
         false});
  }
  const Shot shot = DetectIn(scene, 8, &CellRegion(), twin);
  int off_board_required = 0;
  for (const datasets::BallTruth& b : shot.image.truth.balls) {
    off_board_required += !b.on_board && b.visible_fraction >= testing::kRequiredVisibleFraction;
  }
  // The red ball (the bin's colour) is the one the near wall leaves in view.
  ASSERT_TRUE(shot.image.truth.balls[2].color == "red" &&
              shot.image.truth.balls[2].visible_fraction >= testing::kRequiredVisibleFraction)
      << "the bin's near wall hides the red ball: " << shot.image.truth.balls[2].visible_fraction
      << " visible, at " << shot.image.truth.balls[2].center_px.transpose();
  ExpectPerfect(shot.score);
  int off = 0;
  for (const DetectedBall& b : shot.result.balls) off += b.region == BallRegion::kOffBoard;
  EXPECT_EQ(off, off_board_required);

  // In the lab cell, sorted balls set aside in view beside the printed sheet (on the plate's
  // margin and the table), many within a few mm of its edge: all found and called off the board.
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  sim::BallSceneOptions options;
  options.balls = 12;
  options.off_board_fraction = 0.5;
  options.set_aside_fraction = 1.0;
  options.gripper_probability = 0.0;
  const Shot aside = DetectIn(sim::SampleBallScene(LabTwin(), options, seed), seed);
  EXPECT_GE(aside.score.off_board_required, 2);
  EXPECT_EQ(aside.score.off_board_found, aside.score.off_board_required);
  ExpectPerfect(aside.score);
}

// The board region from the checkerboard detected in the same image gives the same on/off calls
// and a similar expected radius as the work cell's exact geometry.
TEST(BoardRegionTest, FromCornersAgreesWithTheWorkCell) {
  sim::Scene scene = EveryColour();
  const sim::SyntheticImage shot = LabTwin().Render(scene, sim::RenderOptions{}, 9);
  const calib::CornerDetection corners =
      calib::CheckerboardDetector(LabTwin().cell().board).Detect(shot.image);
  ASSERT_TRUE(corners.ok()) << corners.reason;
  std::string why;
  const std::optional<BoardRegion> region =
      BoardRegion::FromCorners(LabTwin().cell().board, corners, &why);
  ASSERT_TRUE(region) << why;
  EXPECT_GE(region->white_square_centers_px().size(), 20u);
  for (const datasets::BallTruth& b : shot.truth.balls) {
    const std::optional<double> exact = CellRegion().ExpectedRadiusPx(b.center_px, b.radius_mm);
    const std::optional<double> approx = region->ExpectedRadiusPx(b.center_px, b.radius_mm);
    ASSERT_TRUE(exact && approx);
    EXPECT_NEAR(*approx / *exact, 1.0, 0.2);
  }
  BallDetector detector(Classes());
  const BallDetectionResult result = detector.Detect(shot.image, &*region);
  ExpectPerfect(ScoreDetections(shot.truth, result, Classes(), "corners"));
}

// The expected radius from the work cell matches the truth's silhouettes: the radius measured
// through it is the ball's, and its inverse (RadiusMm) round-trips.
TEST(BoardRegionTest, ExpectedRadiusMatchesDetectedBalls) {
  const sim::Scene scene = EveryColour();
  const Shot shot = DetectIn(scene, 10);
  ASSERT_EQ(shot.result.balls.size(), scene.balls.size());
  for (const DetectedBall& b : shot.result.balls) {
    const std::optional<double> expected = CellRegion().ExpectedRadiusPx(b.center_px, 10.0);
    ASSERT_TRUE(expected);
    EXPECT_NEAR(b.radius_px / *expected, 1.0, 0.05);
    EXPECT_NEAR(b.radius_mm, 10.0, 0.5);
    const std::optional<double> back = CellRegion().RadiusMm(b.center_px, *expected);
    ASSERT_TRUE(back);
    EXPECT_NEAR(*back, 10.0, 1e-3);
  }
}

// Scenes of the 200-scene evaluations that once failed: touching pairs of one colour where the
// gripper hides most of one ball (seeds 20261213 + 15 and + 195: the fit to the merged outline
// drifted off the visible ball), a touching pair overlapping in the image (+ 74: the split's
// second cores looked like noise), and a red ball 81% visible beside the arm's column, merged
// with a mostly hidden red neighbour (seed 73: the inscribed circle was too small; now a
// known-radius centre vote seeds the fit), and a red ball 77% visible behind the column in a blob
// too large for one ball but without two split cores (seed 25: now the blob's rest is tried).
TEST(BallDetectorTest, EvaluationScenesThatFailedBefore) {
  constexpr uint64_t kEvaluationSeed = 20261213;
  constexpr int kMinBalls = 4, kBallRange = 13;  // the evaluation's 4-16 balls
  SceneScore total;
  for (const uint64_t seed : {kEvaluationSeed + 15, kEvaluationSeed + 74, kEvaluationSeed + 195,
                              uint64_t{73}, uint64_t{25}}) {
    sim::BallSceneOptions options;
    options.balls = kMinBalls + static_cast<int>(seed % kBallRange);
    const sim::Scene scene = sim::SampleBallScene(LabTwin(), options, seed);
    const Shot shot = DetectIn(scene, seed);
    total.Add(shot.score);
    // The truth's visible-part centroid moves away from the hidden part of a partly hidden ball.
    for (const datasets::BallTruth& b : shot.image.truth.balls) {
      if (b.visible_fraction > 0.0 && b.visible_fraction < testing::kCompleteVisibleFraction) {
        EXPECT_GT((b.visible_silhouette_px - b.silhouette_px).norm(), 0.01);
      } else if (b.visible_fraction >= testing::kCompleteVisibleFraction) {
        EXPECT_LT((b.visible_silhouette_px - b.silhouette_px).norm(), 0.05);
      }
    }
  }
  EXPECT_GE(total.required, 15);
  ExpectPerfect(total, 2 * kMaxErrorPx);
}

// Seeded random scenes (the default draws; detection_evaluation scores the lab's variety over 200
// scenes): 100% recall and precision, right colours.
TEST(BallDetectorTest, RandomScenes) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  constexpr int kScenes = 4;
  SceneScore total;
  for (int i = 0; i < kScenes; ++i) {
    sim::BallSceneOptions options;
    options.balls = 10;
    const sim::Scene scene = sim::SampleBallScene(LabTwin(), options, seed + i);
    total.Add(DetectIn(scene, seed + i).score);
  }
  ExpectPerfect(total);
  // The goal's 0.3 px median is measured over ~1400 balls (detection_evaluation: 0.22 px). The
  // median of these ~40 balls scatters: one sigma of a 40-sample median spans the error
  // distribution's 42nd-58th percentiles, and seeds 23 and 24 give 0.311 px. So the bound is the
  // goal plus that scatter: it catches a regression, not a seed's luck.
  constexpr double kSmallSampleMedianErrorPx = kMedianErrorPx + 0.08;
  EXPECT_LE(Percentile(total.errors_px, 0.5), kSmallSampleMedianErrorPx);
}

// The real calibration images (board, arm, clamp, no balls): no ball anywhere, with the board
// region from the corners detected in each image (the board moved between shots) or, when too
// few are found, from the lab cell. The black squares read as dark blue-violet after white
// balance, brownish wood and cables as dull red or orange. Every kImageStride-th image (sorted by
// name) keeps the test fast; the detector sees each image independently, so a subset checks the
// same thing on fewer views.
TEST(RealImagesTest, CalibrationImagesHaveNoBalls) {
  constexpr size_t kImageStride = 3;
  constexpr int kImagesInSet = 60;
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path dir = root / "rbe3001-2021-a" / "images";
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".png") paths.push_back(entry.path());
  }
  ASSERT_EQ(paths.size(), static_cast<size_t>(kImagesInSet)) << dir;
  std::sort(paths.begin(), paths.end());
  const cell::WorkCell cell = cell::LoadWorkCell("");
  const BoardRegion cell_region = BoardRegion::FromWorkCell(cell);
  const calib::CheckerboardDetector corners(cell.board);
  BallDetector detector(Classes());
  int images = 0, from_corners = 0;
  for (size_t i = 0; i < paths.size(); i += kImageStride) {
    const cv::Mat image = cv::imread(paths[i].string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << paths[i];
    ++images;
    std::string why;
    std::optional<BoardRegion> region;
    if (const calib::CornerDetection c = corners.Detect(image); c.ok()) {
      region = BoardRegion::FromCorners(cell.board, c, &why);
    }
    from_corners += region.has_value();
    const BallDetectionResult r = detector.Detect(image, region ? &*region : &cell_region);
    for (const DetectedBall& b : r.balls) {
      ADD_FAILURE() << fmt::format(
          "{}: {} ball {} at ({:.1f}, {:.1f}) r {:.1f} px ({:.1f} mm), fill {:.2f}, outline "
          "{:.2f}, "
          "edges {:.2f}, LCh ({:.1f}, {:.1f}, {:.1f}), distance {:.2f}, confidence {:.2f}",
          paths[i].filename().string(), Classes().Name(b.color), BallRegionName(b.region),
          b.center_px.x(), b.center_px.y(), b.radius_px, b.radius_mm, testing::FillRatio(b),
          b.outline_fraction, b.edge_fraction, b.lch.lightness, b.lch.chroma, b.lch.hue_deg,
          b.color_distance, b.confidence);
    }
  }
  EXPECT_GE(from_corners, images / 2);
}

// Without a board region (white balance from the brightest neutral pixels, sizes from the
// image's size) every ball is still found. A ball whose colour no class has is reported as
// unknown, never forced into the nearest class.
TEST(BallDetectorTest, NoRegionStillFindsBallsAndUnknownColoursAreUnknown) {
  const sim::Scene scene = EveryColour();
  const Shot shot = DetectIn(scene, 12, nullptr);
  ExpectPerfect(shot.score);
  EXPECT_EQ(shot.result.summary.white_source, WhiteSource::kBrightNeutral);
  for (const DetectedBall& b : shot.result.balls) {
    EXPECT_EQ(b.region, BallRegion::kUnknown);
    EXPECT_EQ(b.radius_mm, 0.0);
  }

  // Without the first class its ball is the one unknown.
  std::vector<ColorClass> c = Classes().classes();
  const std::string removed = c.front().name;
  c.erase(c.begin());
  const ColorClasses classes(std::move(c), Classes().thresholds(), "test");
  BallDetector detector(classes);
  const BallDetectionResult result = detector.Detect(shot.image.image, &CellRegion());
  ASSERT_EQ(result.balls.size(), scene.balls.size());
  int unknown = 0;
  for (const DetectedBall& b : result.balls) {
    if (b.color != kUnknownColor) continue;
    ++unknown;
    const datasets::BallTruth& removed_ball = shot.image.truth.balls[0];
    ASSERT_EQ(removed_ball.color, removed);
    EXPECT_LT((b.center_px - removed_ball.silhouette_px).norm(), 1.0);
    EXPECT_GT(b.color_distance, classes.thresholds().max_distance);
  }
  EXPECT_EQ(unknown, 1);
}

TEST(BallDetectorTest, EmptyBoardHasNoBalls) {
  sim::Scene scene = LabTwin().EmptyScene();
  const Shot shot = DetectIn(scene, 13);
  EXPECT_TRUE(shot.result.balls.empty());
}

TEST(BallDetectorTest, RejectsBadImages) {
  BallDetector detector(Classes());
  EXPECT_THROW(detector.Detect(cv::Mat()), Error);
  try {
    detector.Detect(cv::Mat(60, 80, CV_8UC1, cv::Scalar(128)));
    FAIL() << "grayscale accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("grayscale"));
  }
  EXPECT_THROW(detector.Detect(cv::Mat(60, 80, CV_16UC3, cv::Scalar(0, 0, 0))), Error);
  EXPECT_THROW(detector.ClassifyPixels(cv::Mat(60, 80, CV_8UC1)), Error);
}

TEST(BallDetectorTest, RejectsBadOptions) {
  BallDetectorOptions options;
  options.coarse_step_px = 0;
  EXPECT_THROW(BallDetector(Classes(), options), Error);
  options = {};
  options.min_radius_px = 20.0;
  options.max_radius_px = 10.0;
  EXPECT_THROW(BallDetector(Classes(), options), Error);
  std::string why;
  options = {};
  options.lut_bits = 9;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("lut_bits"));
}

// The full-resolution class image agrees with the colour classes' pixel rule on every pixel,
// evaluated at the centre of the pixel's quantisation bin (the default 6 bits per channel), with
// no white balance yet (unit gains).
TEST(BallDetectorTest, LookupTableMatchesThePixelRule) {
  BallDetector detector(Classes());
  const int shift = 8 - detector.options().lut_bits;
  const double bin = 1 << shift;
  const double white = detector.options().white_level;
  cv::Mat image(64, 64, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  const cv::Mat labels = detector.ClassifyPixels(image);
  auto centre = [&](uint8_t v) { return ((v >> shift) + 0.5) * bin / white; };
  constexpr int kUnknownLabel = 255;
  int coloured = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      const int k = Classes().PixelClass(LchFromRgb(centre(p[2]), centre(p[1]), centre(p[0])));
      const int expected = k == kUnknownColor ? kUnknownLabel : k == kNoColor ? 0 : k + 1;
      EXPECT_EQ(labels.at<uint8_t>(y, x), expected);
      coloured += expected != 0;
    }
  }
  EXPECT_GT(coloured, 100);
}

// Balls of the lab's three sizes (10, 11.5 and 12.5 mm): each found, its radius measured from the
// board's scale; a colours file that fixes the radius makes it the reported one.
TEST(BallDetectorTest, MeasuresBallSizes) {
  sim::Scene scene = LabTwin().EmptyScene();
  const cell::WorkCell& cell = LabTwin().cell();
  const std::vector<std::pair<std::string, double>> balls{
      {"red", 10.0}, {"yellow", 11.5}, {"green", 12.5}, {"blue", 12.5}, {"orange", 11.5}};
  for (size_t i = 0; i < balls.size(); ++i) {
    const auto& [colour, r] = balls[i];
    scene.balls.push_back(
        {colour, r, cell.BallOnBoard(30.0 + 45.0 * i, 110.0 - 20.0 * (i % 2), r), false});
  }
  const Shot shot = DetectIn(scene, 14);
  ExpectPerfect(shot.score);
  ASSERT_EQ(shot.score.radius_mm_ratios.size(), balls.size());
  for (double ratio : shot.score.radius_mm_ratios) EXPECT_NEAR(ratio, 1.0, 0.06);

  std::vector<ColorClass> c = Classes().classes();
  for (ColorClass& k : c) k.radius_mm = 11.5;
  BallDetector fixed(ColorClasses(std::move(c), Classes().thresholds(), "test"));
  const BallDetectionResult r = fixed.Detect(shot.image.image, &CellRegion());
  for (const DetectedBall& b : r.balls) {
    EXPECT_TRUE(b.radius_fixed);
    EXPECT_DOUBLE_EQ(b.radius_mm, 11.5);
    EXPECT_GT(b.expected_radius_px, 0.0);
  }
  // A range that excludes the 12.5 mm balls drops them.
  BallDetectorOptions options;
  options.max_radius_mm = 11.0;
  BallDetector small(Classes(), options);
  const BallDetectionResult s = small.Detect(shot.image.image, &CellRegion());
  EXPECT_EQ(s.balls.size(), 1u);
}

}  // namespace
}  // namespace pickplace::vision
