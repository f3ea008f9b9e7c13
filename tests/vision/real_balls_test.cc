// The detector with the built-in colours on the lab's real frames with balls
// (../shared/datasets/real-balls/truth.yaml): every on-board ball found with its colour and its
// centre within kMaxCentreErrorPx of the label, called on the board, and no other ball reported
// on the board (off-board balls never on it). The board region comes from the checkerboard found
// in each frame (the frame's board, see kFrameBoards); a frame whose board is not found has no
// region, so nothing in it may be called on the board. Skips when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/testing/test_support.h"
#include "pickplace/vision/ball_detector.h"
#include "pickplace/vision/color_learning.h"

namespace pickplace::vision {
namespace {

// The labels are good to about 3 px.
constexpr double kMaxCentreErrorPx = 4.0;
// A detection within this fraction of its radius of an off-board ball is that ball.
constexpr double kSameBallFraction = 1.0;
constexpr const char* kLabBoard = "7x10@25mm";
// The terracris plate's board: 4 x 10 squares of about 30 mm, seen turned a quarter (so its rows
// run along the image's columns in the project's board convention).
constexpr const char* kTerracrisBoard = "10x4@30mm";

struct FrameResult {
  bool board_found = false;
  BallDetectionResult detections;
};

FrameResult DetectFrame(const std::filesystem::path& path, const std::string& board_text) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << path;
  FrameResult r;
  if (image.empty()) return r;
  const cell::Board board = cell::Board::Parse(board_text);
  std::optional<BoardRegion> region;
  std::string why;
  if (const calib::CornerDetection c = calib::CheckerboardDetector(board).Detect(image); c.ok()) {
    region = BoardRegion::FromCorners(board, c, &why);
  }
  r.board_found = region.has_value();
  BallDetector detector(LoadColorClasses(""));
  r.detections = detector.Detect(image, region ? &*region : nullptr);
  return r;
}

void CheckFrame(const FrameLabels& frame, const FrameResult& r, const ColorClasses& classes) {
  std::vector<char> matched(r.detections.balls.size(), 0);
  for (const BallLabel& truth : frame.balls) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < r.detections.balls.size(); ++i) {
      const DetectedBall& b = r.detections.balls[i];
      const double d = (b.center_px - truth.center_px).norm();
      if (d < best_d && d < kSameBallFraction * b.radius_px) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    if (truth.region == "on_board") {
      ASSERT_GE(best, 0) << frame.file << ": " << truth.entry << " (" << truth.color
                         << ") not found";
      const DetectedBall& b = r.detections.balls[best];
      matched[best] = 1;
      EXPECT_EQ(classes.Name(b.color), truth.color) << frame.file << ": " << truth.entry;
      EXPECT_LT(best_d, kMaxCentreErrorPx) << frame.file << ": " << truth.entry;
      EXPECT_EQ(b.region, BallRegion::kOnBoard) << frame.file << ": " << truth.entry;
      EXPECT_GT(b.radius_mm, 0.0) << frame.file << ": " << truth.entry;
    } else if (best >= 0) {
      matched[best] = 1;
      EXPECT_NE(r.detections.balls[best].region, BallRegion::kOnBoard)
          << frame.file << ": off-board " << truth.entry << " (" << truth.color
          << ") reported on the board";
    }
  }
  for (size_t i = 0; i < r.detections.balls.size(); ++i) {
    const DetectedBall& b = r.detections.balls[i];
    if (matched[i] || b.region != BallRegion::kOnBoard) continue;
    ADD_FAILURE() << frame.file << ": false " << classes.Name(b.color) << " ball on the board at ("
                  << b.center_px.x() << ", " << b.center_px.y() << ") r " << b.radius_px << " px";
  }
}

TEST(RealBallsTest, EveryOnBoardBallFoundAndClassedNothingElseOnTheBoard) {
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path dir = root / "real-balls";
  if (!std::filesystem::exists(dir / "truth.yaml")) GTEST_SKIP() << dir << " has no truth.yaml";
  const BallLabels labels = ReadBallLabelsFile(dir / "truth.yaml");
  const ColorClasses classes = LoadColorClasses("");
  int on_board = 0, frames_with_board = 0;
  for (const FrameLabels& frame : labels.frames) {
    SCOPED_TRACE(frame.file);
    const FrameResult r = DetectFrame(frame.path, kLabBoard);
    frames_with_board += r.board_found;
    for (const BallLabel& b : frame.balls) on_board += b.region == "on_board";
    CheckFrame(frame, r, classes);
    // Without its board a frame has no region: nothing is on (or off) the board.
    if (!r.board_found) {
      for (const DetectedBall& b : r.detections.balls) EXPECT_EQ(b.region, BallRegion::kUnknown);
    }
  }
  EXPECT_GE(on_board, 7);
  // The lab board is found in the three frames that show it (not on the terracris plate).
  EXPECT_EQ(frames_with_board, 3);
}

// --board names the terracris plate's board: found, and its five balls beside it never on it.
TEST(RealBallsTest, AnotherBoardGivesTheRegion) {
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path dir = root / "real-balls";
  if (!std::filesystem::exists(dir / "truth.yaml")) GTEST_SKIP() << dir << " has no truth.yaml";
  const BallLabels labels = ReadBallLabelsFile(dir / "truth.yaml");
  const FrameLabels* frame = labels.FindFrame("terracris_balls_off_board_1920x1080.png");
  ASSERT_NE(frame, nullptr);
  const FrameResult r = DetectFrame(frame->path, kTerracrisBoard);
  ASSERT_TRUE(r.board_found);
  CheckFrame(*frame, r, LoadColorClasses(""));
  for (const DetectedBall& b : r.detections.balls) {
    EXPECT_EQ(b.region, BallRegion::kOffBoard);
    // Sizes from the plate board's scale: the lab's 10-12.5 mm balls.
    EXPECT_GT(b.radius_mm, 8.0);
    EXPECT_LT(b.radius_mm, 16.0);
  }
}

}  // namespace
}  // namespace pickplace::vision
