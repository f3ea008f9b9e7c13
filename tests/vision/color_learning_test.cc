// Colour classes learned from labelled balls: from half of the twin's balls, the other half is
// detected and classed; on the real frames, a frame's balls are classed by classes learned from
// the other frames; bad labels are named.
#include "pickplace/vision/color_learning.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/detection_scoring.h"
#include "pickplace/testing/test_support.h"
#include "pickplace/vision/ball_detector.h"

namespace pickplace::vision {
namespace {

using ::testing::HasSubstr;

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

struct TwinShot {
  sim::SyntheticImage shot;
  ColorExample example;
};

// Twin scenes with the gains Detect would apply and every fully visible ball as a label.
std::vector<TwinShot> TwinShots(uint64_t seed, int scenes) {
  const BoardRegion region = BoardRegion::FromWorkCell(LabTwin().cell());
  BallDetector balancer(LoadColorClasses(""));
  std::vector<TwinShot> out;
  for (int i = 0; i < scenes; ++i) {
    sim::BallSceneOptions options;
    options.balls = 12;
    const sim::Scene scene = sim::SampleBallScene(LabTwin(), options, seed + i);
    TwinShot t{LabTwin().Render(scene, sim::RenderOptions{}, seed + i), {}};
    t.example.image_bgr = t.shot.image;
    t.example.gains_bgr = balancer.BalanceWhite(t.shot.image, &region).white_gains_bgr;
    t.example.name = "scene " + std::to_string(i);
    for (size_t b = 0; b < t.shot.truth.balls.size(); ++b) {
      const datasets::BallTruth& ball = t.shot.truth.balls[b];
      if (ball.visible_fraction < testing::kCompleteVisibleFraction) continue;
      t.example.balls.push_back(
          {ball.color, "", ball.silhouette_px, "", "balls[" + std::to_string(b) + "]"});
    }
    out.push_back(std::move(t));
  }
  return out;
}

// Learned from the even scenes' balls, the classes find and name every ball of the odd scenes.
TEST(ColorLearningTest, LearnsFromHalfTheTwinsBallsAndClassesTheOtherHalf) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(::testing::Message() << "PICKPLACE_SEED=" << seed);
  constexpr int kScenes = 6;
  const std::vector<TwinShot> shots = TwinShots(seed, kScenes);
  std::vector<ColorExample> training;
  for (int i = 0; i < kScenes; i += 2) training.push_back(shots[i].example);
  ColorLearningSummary summary;
  const ColorClasses learned = LearnColorClasses(training, {}, {}, &summary);
  EXPECT_EQ(summary.termination, ColorLearningTermination::kLearned);
  EXPECT_EQ(learned.size(), 6);
  for (const ColorClass& c : learned.classes()) {
    ASSERT_EQ(c.shades.size(), 1u) << c.name;
    EXPECT_GT(c.shades[0].samples, 100) << c.name;
  }
  // The ball radii found by the rays are the balls' (the twin's are 20-35 px).
  for (double r : summary.ball_radii_px) {
    EXPECT_GT(r, 15.0);
    EXPECT_LT(r, 45.0);
  }
  const BoardRegion region = BoardRegion::FromWorkCell(LabTwin().cell());
  BallDetector detector(learned);
  testing::SceneScore total;
  for (int i = 1; i < kScenes; i += 2) {
    const BallDetectionResult r = detector.Detect(shots[i].shot.image, &region);
    total.Add(testing::ScoreDetections(shots[i].shot.truth, r, learned, "scene"));
  }
  EXPECT_GE(total.required, 20);
  EXPECT_EQ(total.found, total.required);
  EXPECT_EQ(total.wrong_color, 0);
  EXPECT_EQ(total.false_detections, 0);
  for (const std::string& p : total.problems) ADD_FAILURE() << p;
}

// The real frames, each with its white balance; the frames whose labels are in `frames`.
std::vector<ColorExample> RealExamples(const BallLabels& labels) {
  const cell::Board board = cell::Board::Parse("7x10@25mm");
  BallDetector balancer(LoadColorClasses(""));
  std::vector<ColorExample> out;
  for (const FrameLabels& f : labels.frames) {
    ColorExample ex;
    ex.image_bgr = cv::imread(f.path.string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(ex.image_bgr.empty()) << f.path;
    std::optional<BoardRegion> region;
    std::string why;
    if (const calib::CornerDetection c = calib::CheckerboardDetector(board).Detect(ex.image_bgr);
        c.ok()) {
      region = BoardRegion::FromCorners(board, c, &why);
    }
    ex.gains_bgr = balancer.BalanceWhite(ex.image_bgr, region ? &*region : nullptr).white_gains_bgr;
    ex.balls = f.balls;
    ex.name = f.file;
    out.push_back(std::move(ex));
  }
  return out;
}

// Leave one frame out: the mhb frame's three on-board balls (yellow, orange, lime green), which
// team18's frame also has, are named by classes learned from the other frames; and classes
// learned from all frames name every labelled ball's own pixels.
TEST(ColorLearningTest, RealFramesClassedByClassesLearnedFromTheOthers) {
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path truth = root / "real-balls" / "truth.yaml";
  if (!std::filesystem::exists(truth)) GTEST_SKIP() << truth << " absent";
  const BallLabels labels = ReadBallLabelsFile(truth);
  const std::vector<ColorExample> all = RealExamples(labels);
  std::vector<ColorExample> others;
  const ColorExample* held_out = nullptr;
  for (const ColorExample& ex : all) {
    if (ex.name.find("mhb") != std::string::npos) {
      held_out = &ex;
    } else {
      others.push_back(ex);
    }
  }
  ASSERT_NE(held_out, nullptr);
  const ColorClasses learned = LearnColorClasses(others, {});
  const cell::Board board = cell::Board::Parse("7x10@25mm");
  const calib::CornerDetection c = calib::CheckerboardDetector(board).Detect(held_out->image_bgr);
  ASSERT_TRUE(c.ok()) << c.reason;
  std::string why;
  const std::optional<BoardRegion> region = BoardRegion::FromCorners(board, c, &why);
  ASSERT_TRUE(region) << why;
  BallDetector detector(learned);
  const BallDetectionResult r = detector.Detect(held_out->image_bgr, &*region);
  for (const BallLabel& truth_ball : held_out->balls) {
    const auto it = std::find_if(r.balls.begin(), r.balls.end(), [&](const DetectedBall& b) {
      return (b.center_px - truth_ball.center_px).norm() < 4.0;
    });
    ASSERT_NE(it, r.balls.end()) << truth_ball.entry << " " << truth_ball.color;
    EXPECT_EQ(learned.Name(it->color), truth_ball.color) << truth_ball.entry;
  }

  ColorLearningSummary summary;
  const ColorClasses from_all = LearnColorClasses(all, {}, labels.colors, &summary);
  // One class per colour in truth.yaml, two shades of green (lime and the terracris leaf green).
  EXPECT_EQ(from_all.size(), 6);
  ASSERT_GE(from_all.Find("green"), 0);
  EXPECT_EQ(from_all[from_all.Find("green")].shades.size(), 2u);
  EXPECT_LT(summary.time_s, 1.0);
  for (const ColorExample& ex : all) {
    for (const BallLabel& b : ex.balls) {
      // The per-channel median over a 5 x 5 patch at the centre (a single pixel may be the
      // highlight).
      constexpr int kPatch = 2;
      std::array<std::vector<double>, 3> v;
      for (int dy = -kPatch; dy <= kPatch; ++dy) {
        for (int dx = -kPatch; dx <= kPatch; ++dx) {
          const cv::Vec3b p = ex.image_bgr.at<cv::Vec3b>(static_cast<int>(b.center_px.y()) + dy,
                                                         static_cast<int>(b.center_px.x()) + dx);
          for (int k = 0; k < 3; ++k) {
            v[k].push_back(std::min(255.0, std::round(p[k] * ex.gains_bgr[k])) / 200.0);
          }
        }
      }
      for (auto& x : v) std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
      const Lch lch =
          LchFromRgb(v[2][v[2].size() / 2], v[1][v[1].size() / 2], v[0][v[0].size() / 2]);
      const ColorMatch m = from_all.Match(lch);
      EXPECT_EQ(from_all.Name(m.color), b.color)
          << ex.name << " " << b.entry << ": LCh (" << lch.lightness << ", " << lch.chroma << ", "
          << lch.hue_deg << "), distance " << m.distance;
    }
  }
}

ColorExample OneBallExample() {
  cv::Mat image(60, 80, CV_8UC3, cv::Scalar(200, 200, 200));
  cv::circle(image, {40, 30}, 12, cv::Scalar(30, 40, 190), cv::FILLED);
  ColorExample ex;
  ex.image_bgr = image;
  ex.name = "disc.png";
  ex.balls.push_back({"red", "", Eigen::Vector2d(40, 30), "", "frames[0].balls[0]"});
  return ex;
}

TEST(ColorLearningTest, LearnsADrawnDisc) {
  ColorLearningSummary summary;
  const ColorClasses c = LearnColorClasses({OneBallExample()}, {}, {}, &summary);
  ASSERT_EQ(c.size(), 1);
  ASSERT_EQ(summary.ball_radii_px.size(), 1u);
  EXPECT_NEAR(summary.ball_radii_px[0], 12.0, 1.0);
  // BGR (30, 40, 190) relative to a white of 200.
  const Lch expected = LchFromRgb(190 / 200.0, 40 / 200.0, 30 / 200.0);
  EXPECT_NEAR(c[0].shades[0].center.hue_deg, expected.hue_deg, 0.5);
  EXPECT_NEAR(c[0].shades[0].center.chroma, expected.chroma, 0.5);
  // A uniform disc has no spread: the floors apply.
  EXPECT_DOUBLE_EQ(c[0].shades[0].sigma.hue_deg, ColorLearningOptions{}.min_hue_sigma_deg);
}

TEST(ColorLearningTest, BadLabelsAreNamed) {
  ColorExample outside = OneBallExample();
  outside.balls[0].center_px = Eigen::Vector2d(90, 30);
  try {
    LearnColorClasses({outside}, {});
    FAIL() << "a centre outside the image was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("disc.png"));
    EXPECT_THAT(e.what(), HasSubstr("frames[0].balls[0]"));
    EXPECT_THAT(e.what(), HasSubstr("outside"));
  }
  ColorExample grey = OneBallExample();
  grey.balls[0].center_px = Eigen::Vector2d(5, 5);
  EXPECT_THROW(LearnColorClasses({grey}, {}), Error);
  EXPECT_THROW(LearnColorClasses({}, {}), Error);
  // A declared colour with no ball, a ball of an undeclared colour, a negative pixel.
  const std::string head = "format: pickplace-real-balls\nversion: 1\n";
  auto read = [](const std::string& text) {
    return ReadBallLabels(YamlNode::LoadString(text, "labels.yaml"), ".");
  };
  try {
    read(head +
         "colors: [{name: red}, {name: blue}]\nframes:\n  - {file: a.png, balls: [{color: "
         "red, center_px: [1, 2]}]}\n");
    FAIL() << "a colour with no ball was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("labels.yaml"));
    EXPECT_THAT(e.what(), HasSubstr("colors[1]"));
    EXPECT_THAT(e.what(), HasSubstr("'blue' has no ball"));
  }
  try {
    read(head +
         "colors: [{name: red}]\nframes:\n  - {file: a.png, balls: [{color: green, "
         "center_px: [1, 2]}]}\n");
    FAIL() << "an undeclared colour was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("frames[0].balls[0].color"));
  }
  try {
    read(head + "frames:\n  - {file: a.png, balls: [{color: red, center_px: [-1, 2]}]}\n");
    FAIL() << "a negative pixel was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("frames[0].balls[0].center_px"));
  }
  const BallLabels ok = read(head +
                             "frames:\n  - {file: sub/a.png, balls: [{color: red, center_px: "
                             "[3, 4], shade: dull, region: on_board}]}\n");
  ASSERT_EQ(ok.frames.size(), 1u);
  EXPECT_EQ(ok.frames[0].balls[0].shade, "dull");
  EXPECT_NE(ok.FindFrame("a.png"), nullptr);
  EXPECT_EQ(ok.FindFrame("b.png"), nullptr);
}

}  // namespace
}  // namespace pickplace::vision
