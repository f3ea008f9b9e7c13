// The checkerboard detector on twin images with exact truth (full, partly hidden and cut boards,
// the lab view with the arm over the top rows), on bad input, and on the real lab images.
#include "pickplace/calib/checkerboard_detector.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

constexpr int kViews = 6;                  // random calibration views rendered per test
constexpr double kMatchPx = 0.5;           // a detection within this of a true corner is that one
constexpr double kNoisyRmsPx = 0.05;       // the goals for default noise and blur ...
constexpr double kSharpRmsPx = 0.02;       // ... and for sharp, noise-free images
constexpr double kMinFoundFraction = 0.9;  // of the truly visible corners, over all views

const sim::Twin& LabTwin() {
  static const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  return twin;
}

struct Score {
  int images_found = 0;
  int visible = 0;  // truly visible corners in the found images
  int found_visible = 0;
  int matched = 0;
  double sum_sq = 0.0;
  int mislabelled = 0;  // absolute labels off their true corner
  int non_rigid = 0;    // relative labels that are no rigid placement of the board
  double Rms() const { return matched > 0 ? std::sqrt(sum_sq / matched) : 1e9; }
};

int Nearest(const datasets::ImageTruth& truth, const Eigen::Vector2d& p, double* dist) {
  int best = -1;
  *dist = std::numeric_limits<double>::infinity();
  for (int k = 0; k < static_cast<int>(truth.corners.size()); ++k) {
    if (!truth.corners[k].in_image) continue;
    const double d = (truth.corners[k].pixel - p).norm();
    if (d < *dist) {
      *dist = d;
      best = k;
    }
  }
  return best;
}

// Relative labels must map onto the true ones by one of the four grid rotations and an offset.
bool IsRigidPlacement(const cell::Board& board, const CornerDetection& d,
                      const datasets::ImageTruth& truth) {
  const int r[4][4] = {{1, 0, 0, 1}, {0, -1, 1, 0}, {-1, 0, 0, -1}, {0, 1, -1, 0}};
  for (const auto& m : r) {
    std::set<std::pair<int, int>> offsets;
    for (const CornerObservation& c : d.corners) {
      double dist;
      const int t = Nearest(truth, c.pixel, &dist);
      const int x = board.CornerCol(c.id), y = board.CornerRow(c.id);
      offsets.insert(
          {board.CornerCol(t) - (m[0] * x + m[1] * y), board.CornerRow(t) - (m[2] * x + m[3] * y)});
    }
    if (offsets.size() == 1) return true;
  }
  return false;
}

void ScoreImage(const cell::Board& board, const CornerDetection& d,
                const datasets::ImageTruth& truth, Score* s) {
  if (!d.ok()) return;
  ++s->images_found;
  std::set<int> found;
  for (const CornerObservation& c : d.corners) {
    double dist;
    const int t = d.labels_absolute ? c.id : Nearest(truth, c.pixel, &dist);
    dist = (truth.corners[t].pixel - c.pixel).norm();
    if (d.labels_absolute && dist > kMatchPx) {
      ++s->mislabelled;
      continue;
    }
    found.insert(t);
    if (!truth.corners[t].visible) continue;  // its window touches an occluder or the border
    s->sum_sq += dist * dist;
    ++s->matched;
  }
  for (int k = 0; k < static_cast<int>(truth.corners.size()); ++k) {
    if (!truth.corners[k].visible) continue;
    ++s->visible;
    s->found_visible += found.count(k) ? 1 : 0;
  }
  if (!d.labels_absolute && !IsRigidPlacement(board, d, truth)) ++s->non_rigid;
}

Score RunViews(const sim::RenderOptions& render, uint64_t seed) {
  const sim::Twin& twin = LabTwin();
  const CheckerboardDetector detector(twin.cell().board);
  Score s;
  for (int v = 0; v < kViews; ++v) {
    const sim::Scene scene =
        sim::SampleCalibrationView(twin, sim::CalibrationViewOptions{}, seed + v, v);
    const sim::SyntheticImage shot = twin.Render(scene, render, seed + v);
    ScoreImage(twin.cell().board, detector.Detect(shot.image), shot.truth, &s);
  }
  return s;
}

TEST(CornerDetectionTest, TwinCalibrationViewsWithNoiseAndBlur) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  const Score s = RunViews(sim::RenderOptions{}, seed);
  EXPECT_GE(s.images_found, kViews - 1);
  EXPECT_EQ(s.mislabelled, 0);
  EXPECT_EQ(s.non_rigid, 0);
  EXPECT_GE(s.found_visible, kMinFoundFraction * s.visible);
  EXPECT_LT(s.Rms(), kNoisyRmsPx);
}

TEST(CornerDetectionTest, TwinCalibrationViewsSharpAndNoiseFree) {
  const uint64_t seed = testing::TestSeed() + 1000;
  SCOPED_TRACE(seed);
  const Score s = RunViews(sim::RenderOptions::Sharp(), seed);
  EXPECT_GE(s.images_found, kViews - 1);
  EXPECT_EQ(s.mislabelled, 0);
  EXPECT_EQ(s.non_rigid, 0);
  EXPECT_LT(s.Rms(), kSharpRmsPx);
}

// The lab view: the arm hides the board's top rows, as in every real image.
TEST(CornerDetectionTest, PartlyHiddenBoardGetsAbsoluteLabels) {
  const sim::Twin& twin = LabTwin();
  const sim::SyntheticImage shot = twin.Render(twin.EmptyScene(), sim::RenderOptions{}, 7);
  const CheckerboardDetector detector(twin.cell().board);
  const CornerDetection d = detector.Detect(shot.image);
  ASSERT_TRUE(d.ok()) << d.reason;
  EXPECT_TRUE(d.labels_absolute);
  EXPECT_LT(static_cast<int>(d.corners.size()), twin.cell().board.NumInnerCorners());
  Score s;
  ScoreImage(twin.cell().board, d, shot.truth, &s);
  EXPECT_EQ(s.mislabelled, 0);
  EXPECT_GE(s.found_visible, kMinFoundFraction * s.visible);
}

TEST(CornerDetectionTest, WrongBoardSizeIsReported) {
  const sim::Twin& twin = LabTwin();
  const sim::SyntheticImage shot = twin.Render(twin.EmptyScene(), sim::RenderOptions{}, 7);
  // Bigger than the real board: the borders seen leave no placement. Smaller: it does not fit.
  for (const char* text : {"8x11@25mm", "5x8@25mm"}) {
    const CornerDetection d = CheckerboardDetector(cell::Board::Parse(text)).Detect(shot.image);
    EXPECT_EQ(d.status, DetectionStatus::kDoesNotFitBoard) << text << ": " << d.reason;
    EXPECT_NE(d.reason.find("board"), std::string::npos);
  }
}

TEST(CornerDetectionTest, ImagesWithoutBoards) {
  const CheckerboardDetector detector(cell::Board{});
  cv::Mat grey(600, 800, CV_8UC3, cv::Scalar(128, 128, 128));
  EXPECT_EQ(detector.Detect(grey).status, DetectionStatus::kNoCandidates);
  cv::Mat noise(600, 800, CV_8UC1);
  cv::randu(noise, 0, 255);
  EXPECT_FALSE(detector.Detect(noise).ok());
  EXPECT_THROW(detector.Detect(cv::Mat()), Error);
  EXPECT_THROW(detector.Detect(cv::Mat(10, 10, CV_32F)), Error);
}

TEST(CornerDetectionTest, OptionsAreValidated) {
  CheckerboardDetectorOptions o;
  o.ring_radius_px = 0.5;
  EXPECT_THROW(CheckerboardDetector(cell::Board{}, o), Error);
  o = CheckerboardDetectorOptions();
  o.refinement.max_window_radius_px = 1.0;
  EXPECT_THROW(CheckerboardDetector(cell::Board{}, o), Error);
  EXPECT_EQ(ParseImageResponse("linear"), ImageResponse::kLinear);
  EXPECT_THROW(ParseImageResponse("gamma"), Error);
  EXPECT_THROW(ParseCornerFinderMethod("sb"), Error);
}

TEST(CornerDetectionTest, BatchDetectionReportsUnreadableImages) {
  const sim::Twin& twin = LabTwin();
  const sim::SyntheticImage shot = twin.Render(twin.EmptyScene(), sim::RenderOptions{}, 3);
  const CheckerboardDetector detector(twin.cell().board);
  const BatchDetection batch = DetectImages(
      detector, 4,
      [&](int i, std::string* why) -> std::optional<cv::Mat> {
        if (i == 2) {
          *why = "broken.png: not a PNG";
          return std::nullopt;
        }
        return shot.image;
      },
      2);
  ASSERT_EQ(batch.detections.size(), 4u);
  EXPECT_TRUE(batch.detections[0].ok());
  EXPECT_TRUE(batch.detections[3].ok());
  EXPECT_FALSE(batch.detections[2].ok());
  EXPECT_EQ(batch.load_errors[2], "broken.png: not a PNG");
  EXPECT_EQ(batch.detections[0].corners.size(), batch.detections[1].corners.size());
}

// The real lab images (skipped when absent): every image MATLAB used gives at least MATLAB's 36
// corners with absolute labels; MATLAB's 4x9 grid is our rows 2..5 (the arm hides rows 0-1),
// and where both found a corner they agree closely.
TEST(CornerDetectionTest, RealLabImagesAgreeWithMatlab) {
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path dir = root / "rbe3001-2021-a";
  std::ifstream in(dir / "matlab_session.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json session = nlohmann::json::parse(in);
  const cell::Board board = cell::Board::Parse("7x10@25mm");
  const CheckerboardDetector detector(board);
  constexpr int kMatlabRowOffset = 2;
  constexpr int kMatlabCorners = 36;
  std::vector<double> distances;
  for (const nlohmann::json& image : session["images"]) {
    const std::string file = image["file"];
    SCOPED_TRACE(file);
    const CornerDetection d = detector.Detect(cv::imread((dir / "images" / file).string()));
    ASSERT_TRUE(d.ok()) << d.reason;
    EXPECT_TRUE(d.labels_absolute);
    EXPECT_GE(static_cast<int>(d.corners.size()), kMatlabCorners);
    std::map<int, Eigen::Vector2d> ours;
    for (const CornerObservation& c : d.corners) ours[c.id] = c.pixel;
    const nlohmann::json& world = session["world_points"];
    for (size_t m = 0; m < world.size(); ++m) {
      const int col = static_cast<int>(std::lround(world[m][0].get<double>() / board.square_mm));
      const int row = static_cast<int>(std::lround(world[m][1].get<double>() / board.square_mm));
      const auto it = ours.find(board.CornerIndex(col, row + kMatlabRowOffset));
      if (it == ours.end()) continue;
      // MATLAB's pixels are 1-based.
      const Eigen::Vector2d matlab(image["image_points"][m][0].get<double>() - 1.0,
                                   image["image_points"][m][1].get<double>() - 1.0);
      distances.push_back((it->second - matlab).norm());
    }
  }
  ASSERT_FALSE(distances.empty());
  std::sort(distances.begin(), distances.end());
  EXPECT_LT(distances[distances.size() / 2], 0.1);         // median
  EXPECT_LT(distances[distances.size() * 99 / 100], 0.5);  // no label slips
}

}  // namespace
}  // namespace pickplace::calib
