// The calibration solver: analytic Jacobians, recovery of known intrinsics for every model from
// synthetic corners and from twin images, outlier rejection, bad input, uncertainty and
// cross-validation, and the real lab images against MATLAB's figure.
#include "pickplace/calib/calibration.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "internal/corner_residual.h"
#include "pickplace/calib/checkerboard_detector.h"
#include "pickplace/calib/cross_validation.h"
#include "pickplace/camera/camera_models.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/ground_truth.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

constexpr int kWidth = 800;
constexpr int kHeight = 600;
constexpr double kNoisePx = 0.3;  // corner noise of the synthetic views [px]
constexpr int kSyntheticViews = 25;
constexpr double kMaxAbsZ = 4.0;  // |estimate - truth| / sigma, per parameter
constexpr int kTwinViews = 10;

// The lab lens in each model (the Scaramuzza one is MATLAB's calibration of it).
camera::Camera TrueCamera(camera::CameraModelType type) {
  Eigen::VectorXd p;
  switch (type) {
    case camera::CameraModelType::kKannalaBrandt4:
      p.resize(8);
      p << 880.4, 880.1, 476.2, 303.5, -0.215, -0.19, 0.95, -1.9;
      break;
    case camera::CameraModelType::kScaramuzza:
      p.resize(9);
      p << 880.2157, -6.7739e-4, 2.6109e-7, -8.4669e-10, 475.75, 303.84, 1.0, 0.0, 0.0;
      break;
    case camera::CameraModelType::kPinholeRadtan:
      p.resize(9);
      p << 880.0, 880.5, 479.0, 304.0, -0.55, 0.37, -7e-4, -7e-4, -0.19;
      break;
  }
  return camera::Camera(type, kWidth, kHeight, p);
}

struct SyntheticOptions {
  int views = kSyntheticViews;
  double noise_px = kNoisePx;
  double max_tilt_rad = 0.6;
  Eigen::Vector2d warp_mm = Eigen::Vector2d::Zero();
};

// Boards in front of the camera, aimed over the image, tilted; corners in the image with noise.
std::vector<CalibrationView> SyntheticViews(const camera::Camera& camera, const cell::Board& board,
                                            const SyntheticOptions& o, uint64_t seed,
                                            std::vector<Eigen::Isometry3d>* poses = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, o.noise_px);
  const Eigen::Vector2d centre = 0.5 * Eigen::Vector2d((board.InnerCols() - 1) * board.square_mm,
                                                       (board.InnerRows() - 1) * board.square_mm);
  std::vector<CalibrationView> views;
  while (static_cast<int>(views.size()) < o.views) {
    // Aim the board centre at a random pixel, at a random distance, tilted and rolled.
    const Eigen::Vector2d aim(0.5 * kWidth * (1.0 + 0.8 * u(rng)),
                              0.5 * kHeight * (1.0 + 0.8 * u(rng)));
    Eigen::Vector3d ray;
    if (!camera.Unproject(aim, &ray)) continue;
    const double distance = 300.0 + 150.0 * u(rng);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(0.5 * u(rng), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(o.max_tilt_rad * u(rng), Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(o.max_tilt_rad * u(rng), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix();
    T.translation() = distance * ray - T.linear() * Eigen::Vector3d(centre.x(), centre.y(), 0.0);
    CalibrationView v;
    v.name = fmt::format("view{}", views.size());
    for (int id = 0; id < board.NumInnerCorners(); ++id) {
      Eigen::Vector3d p = board.CornerPoint(id);
      const Eigen::Vector2d uv_n = (p.head<2>() - centre).cwiseQuotient(centre);
      p.z() =
          o.warp_mm.x() * (1.0 - uv_n.x() * uv_n.x()) + o.warp_mm.y() * (1.0 - uv_n.y() * uv_n.y());
      Eigen::Vector2d uv;
      if (!camera.Project(T * p, &uv) || !camera.IsInImage(uv, 2.0)) continue;
      v.corners.push_back({id, uv + Eigen::Vector2d(noise(rng), noise(rng))});
    }
    if (v.corners.size() < 20) continue;
    views.push_back(std::move(v));
    if (poses) poses->push_back(T);
  }
  return views;
}

// Every free parameter within kMaxAbsZ sigmas of the truth.
void ExpectWithinUncertainty(const CalibrationSummary& s, const camera::Camera& truth) {
  for (int i = 0; i < s.params.size(); ++i) {
    if (s.param_sigmas(i) == 0.0) continue;
    const double z = (s.params(i) - truth.params()(i)) / s.param_sigmas(i);
    EXPECT_LT(std::abs(z), kMaxAbsZ) << s.param_names[i] << " = " << s.params(i) << ", true "
                                     << truth.params()(i) << ", sigma " << s.param_sigmas(i);
  }
}

template <typename Model>
class CalibrationModelTest : public ::testing::Test {};
using Models = ::testing::Types<camera::KannalaBrandt4<double>, camera::Scaramuzza<double>,
                                camera::PinholeRadtan<double>>;
TYPED_TEST_SUITE(CalibrationModelTest, Models);

TYPED_TEST(CalibrationModelTest, ResidualJacobiansMatchCentralDifferences) {
  using Model = TypeParam;
  const camera::Camera truth = TrueCamera(Model::kType);
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const internal::WarpShape warp{{100.0, 62.5}, {100.0, 62.5}};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d board_mm(200.0 * (0.5 + 0.5 * u(rng)), 125.0 * (0.5 + 0.5 * u(rng)));
    const std::unique_ptr<ceres::CostFunction> residual(
        internal::CornerResidual<Model>::Create(Eigen::Vector2d(400, 300), board_mm, &warp));
    std::vector<double> intrinsics(truth.params().data(),
                                   truth.params().data() + Model::kNumParams);
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized()));
    std::array<double, 7> pose = {
        q.x(), q.y(), q.z(), q.w(), -100 + 20 * u(rng), -60 + 20 * u(rng), 350 + 50 * u(rng)};
    std::array<double, 2> w = {0.3 * u(rng), 0.3 * u(rng)};
    double* blocks[3] = {intrinsics.data(), pose.data(), w.data()};
    const int sizes[3] = {Model::kNumParams, 7, 2};
    double r[2];
    std::vector<double> J[3];
    double* jac[3];
    for (int b = 0; b < 3; ++b) {
      J[b].resize(2 * sizes[b]);
      jac[b] = J[b].data();
    }
    ASSERT_TRUE(residual->Evaluate(blocks, r, jac));
    for (int b = 0; b < 3; ++b) {
      for (int k = 0; k < sizes[b]; ++k) {
        // A step that moves the pixel by about kStepPx: well above the models' solver tolerances,
        // well below their curvature.
        constexpr double kStepPx = 1e-4;
        const double x = blocks[b][k];
        const double slope = std::max(std::abs(J[b][k]), std::abs(J[b][sizes[b] + k]));
        const double h = slope > 0.0 ? kStepPx / slope : 1e-7;
        double rp[2], rm[2];
        blocks[b][k] = x + h;
        residual->Evaluate(blocks, rp, nullptr);
        blocks[b][k] = x - h;
        residual->Evaluate(blocks, rm, nullptr);
        blocks[b][k] = x;
        for (int i = 0; i < 2; ++i) {
          const double numeric = (rp[i] - rm[i]) / (2.0 * h);
          EXPECT_NEAR(J[b][i * sizes[b] + k], numeric, 1e-4 * std::max(1.0, std::abs(numeric)))
              << "block " << b << " param " << k << " residual " << i;
        }
      }
    }
  }
}

TYPED_TEST(CalibrationModelTest, RecoversTrueIntrinsicsWithinUncertainty) {
  using Model = TypeParam;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  const camera::Camera truth = TrueCamera(Model::kType);
  const cell::Board board;
  const std::vector<CalibrationView> views = SyntheticViews(truth, board, {}, seed);
  CalibrationOptions o;
  o.model = Model::kType;
  CalibrationSummary s;
  const std::optional<camera::Camera> camera = Calibrate(board, kWidth, kHeight, views, o, &s);
  ASSERT_TRUE(camera) << s.BriefReport();
  EXPECT_EQ(s.termination, CalibrationTermination::kConverged);
  EXPECT_EQ(s.images_used, kSyntheticViews);
  ExpectWithinUncertainty(s, truth);
  // Gaussian noise: the per-coordinate estimate and the mean error norm (Rayleigh mean).
  EXPECT_NEAR(s.residual_sigma_px, kNoisePx, 0.1 * kNoisePx);
  EXPECT_NEAR(s.mean_error_px, kNoisePx * std::sqrt(std::numbers::pi / 2.0), 0.15 * kNoisePx);
  // Over the observed region the true projection is as close as the uncertainty says.
  ASSERT_TRUE(s.uncertainty);
  const ProjectionUncertainty& u = *s.uncertainty;
  const ProjectionDifference d = CompareCameras(truth, *camera, u.cols, u.rows, &u.in_board_region);
  EXPECT_LT(d.max_region_px, kMaxAbsZ * u.max_sigma_board_region_px);
}

// The real lab lens's views from the twin: render, detect, calibrate, compare with the truth.
TYPED_TEST(CalibrationModelTest, TwinImagesRecoverTheTrueLens) {
  using Model = TypeParam;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  const camera::Camera truth = TrueCamera(Model::kType);
  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load(),
                       datasets::TrueLens(truth));
  const CheckerboardDetector detector(twin.cell().board);
  std::vector<CalibrationView> views;
  for (int v = 0; v < kTwinViews; ++v) {
    const sim::Scene scene =
        sim::SampleCalibrationView(twin, sim::CalibrationViewOptions{}, seed + v, v);
    const CornerDetection d =
        detector.Detect(twin.Render(scene, sim::RenderOptions{}, seed + v).image);
    if (d.ok()) views.push_back({fmt::format("twin{}", v), d.corners});
  }
  ASSERT_GE(views.size(), kTwinViews - 2u);
  CalibrationOptions o;
  o.model = Model::kType;
  CalibrationSummary s;
  const std::optional<camera::Camera> camera =
      Calibrate(twin.cell().board, kWidth, kHeight, views, o, &s);
  ASSERT_TRUE(camera) << s.BriefReport();
  ExpectWithinUncertainty(s, truth);
  const ProjectionUncertainty& u = *s.uncertainty;
  const ProjectionDifference d = CompareCameras(truth, *camera, u.cols, u.rows, &u.in_board_region);
  EXPECT_LT(d.rms_region_px, 0.05);
  EXPECT_LT(s.rms_px, 0.05);
}

// The twin's default calibration views are a good dance: most corners in view, every region of
// the image covered by several boards, boards tilted both ways about both image axes.
TEST(CalibrationTest, TwinCalibrationDanceCoversTheImage) {
  constexpr int kViews = 30;
  constexpr int kRegionCols = 4, kRegionRows = 3;
  constexpr int kMinViewsPerRegion = 3;
  constexpr double kMinTiltComponent = 0.2;  // sin(11.5 deg): clearly tilted that way
  constexpr int kMinViewsPerTiltSide = 3;
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  const sim::Twin twin(cell::LoadWorkCell(""), motion::RobotModel::Load());
  const sim::CalibrationViewOptions options;
  std::vector<int> views_per_region(kRegionCols * kRegionRows, 0);
  int short_views = 0;
  std::array<int, 4> tilt_sides{};  // normal towards +x, -x, +y, -y of the camera
  for (int v = 0; v < kViews; ++v) {
    const datasets::ImageTruth t =
        sim::ComputeTruth(sim::SampleCalibrationView(twin, options, seed + v, v), twin.lens());
    short_views += t.NumVisibleCorners() < options.min_visible_corners ? 1 : 0;
    std::vector<char> seen(views_per_region.size(), 0);
    for (const datasets::CornerTruth& c : t.corners) {
      if (!c.visible) continue;
      const int rx = std::clamp(static_cast<int>((c.pixel.x() + 0.5) * kRegionCols / kWidth), 0,
                                kRegionCols - 1);
      const int ry = std::clamp(static_cast<int>((c.pixel.y() + 0.5) * kRegionRows / kHeight), 0,
                                kRegionRows - 1);
      seen[ry * kRegionCols + rx] = 1;
    }
    for (size_t r = 0; r < seen.size(); ++r) views_per_region[r] += seen[r];
    const Eigen::Vector3d normal = t.camera_T_board.linear().col(2);
    tilt_sides[0] += normal.x() > kMinTiltComponent ? 1 : 0;
    tilt_sides[1] += normal.x() < -kMinTiltComponent ? 1 : 0;
    tilt_sides[2] += normal.y() > kMinTiltComponent ? 1 : 0;
    tilt_sides[3] += normal.y() < -kMinTiltComponent ? 1 : 0;
  }
  EXPECT_LE(short_views, 1);
  for (size_t r = 0; r < views_per_region.size(); ++r) {
    EXPECT_GE(views_per_region[r], kMinViewsPerRegion) << "image region " << r;
  }
  for (int side = 0; side < 4; ++side) EXPECT_GE(tilt_sides[side], kMinViewsPerTiltSide) << side;
}

TEST(CalibrationTest, DropsAWronglyLabelledImageAndAShiftedCorner) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kKannalaBrandt4);
  const cell::Board board;
  std::vector<CalibrationView> views = SyntheticViews(truth, board, {}, testing::TestSeed());
  // Image 3: rows 1 and 2 swapped (not a rigid board any more). Image 5: one corner off by 3 px.
  for (CornerObservation& c : views[3].corners) {
    const int row = board.CornerRow(c.id);
    if (row == 1 || row == 2) c.id = board.CornerIndex(board.CornerCol(c.id), 3 - row);
  }
  views[5].corners[4].pixel += Eigen::Vector2d(3.0, -1.0);
  const int shifted_id = views[5].corners[4].id;
  CalibrationOptions o;
  CalibrationSummary s;
  ASSERT_TRUE(Calibrate(board, kWidth, kHeight, views, o, &s)) << s.BriefReport();
  EXPECT_FALSE(s.images[3].used);
  EXPECT_NE(s.images[3].reason.find("mean error"), std::string::npos) << s.images[3].reason;
  EXPECT_EQ(s.images_rejected, 1);
  bool found = false;
  for (const DroppedCorner& d : s.dropped_corners) {
    if (d.image == 5 && d.id == shifted_id) {
      found = true;
      EXPECT_NE(d.reason.find("sigma"), std::string::npos);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_LT(s.corners_rejected, 5);  // only the outliers go
  ExpectWithinUncertainty(s, truth);
}

TEST(CalibrationTest, BoardWarpIsEstimated) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kKannalaBrandt4);
  const cell::Board board;
  SyntheticOptions so;
  so.warp_mm = Eigen::Vector2d(0.8, -0.5);
  so.noise_px = 0.1;
  const std::vector<CalibrationView> views = SyntheticViews(truth, board, so, testing::TestSeed());
  CalibrationOptions o;
  o.estimate_board_warp = true;
  CalibrationSummary s;
  ASSERT_TRUE(Calibrate(board, kWidth, kHeight, views, o, &s)) << s.BriefReport();
  ASSERT_TRUE(s.board_warp_estimated);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(s.board_warp_mm(k), so.warp_mm(k), kMaxAbsZ * s.board_warp_sigma_mm(k));
    EXPECT_GT(s.board_warp_sigma_mm(k), 0.0);
  }
  ExpectWithinUncertainty(s, truth);
}

TEST(CalibrationTest, FixedPrincipalPointStaysAtTheImageCentre) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kPinholeRadtan);
  const cell::Board board;
  const std::vector<CalibrationView> views = SyntheticViews(truth, board, {}, testing::TestSeed());
  CalibrationOptions o;
  o.model = camera::CameraModelType::kPinholeRadtan;
  o.fix_principal_point = true;
  CalibrationSummary s;
  ASSERT_TRUE(Calibrate(board, kWidth, kHeight, views, o, &s)) << s.BriefReport();
  EXPECT_DOUBLE_EQ(s.params(2), 0.5 * (kWidth - 1));
  EXPECT_DOUBLE_EQ(s.params(3), 0.5 * (kHeight - 1));
  EXPECT_EQ(s.param_sigmas(2), 0.0);
  EXPECT_EQ(s.param_sigmas(3), 0.0);
  o.fixed_parameters = std::vector<std::string>{"k9"};
  EXPECT_THROW(Calibrate(board, kWidth, kHeight, views, o, &s), Error);
}

TEST(CalibrationTest, TooFewImagesOrCornersFail) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kKannalaBrandt4);
  const cell::Board board;
  std::vector<CalibrationView> views = SyntheticViews(truth, board, {}, testing::TestSeed());
  views.resize(2);
  CalibrationSummary s;
  EXPECT_FALSE(Calibrate(board, kWidth, kHeight, views, {}, &s));
  EXPECT_EQ(s.termination, CalibrationTermination::kTooFewImages);
  EXPECT_NE(s.message.find("need 3"), std::string::npos) << s.message;
  // Images with too few corners do not count.
  views = SyntheticViews(truth, board, {}, testing::TestSeed());
  for (size_t i = 2; i < views.size(); ++i) views[i].corners.resize(5);
  EXPECT_FALSE(Calibrate(board, kWidth, kHeight, views, {}, &s));
  EXPECT_EQ(s.termination, CalibrationTermination::kTooFewImages);
  EXPECT_NE(s.images[4].reason.find("5 corners"), std::string::npos) << s.images[4].reason;
  EXPECT_FALSE(Calibrate(board, kWidth, kHeight, {}, {}, &s));
}

TEST(CalibrationTest, BoardsParallelToTheImageAreDegenerate) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kKannalaBrandt4);
  const cell::Board board;
  SyntheticOptions so;
  so.max_tilt_rad = 0.0;
  // Rolls only: every board parallel to the image plane.
  std::vector<Eigen::Isometry3d> poses;
  const std::vector<CalibrationView> views =
      SyntheticViews(truth, board, so, testing::TestSeed(), &poses);
  CalibrationSummary s;
  EXPECT_FALSE(Calibrate(board, kWidth, kHeight, views, {}, &s));
  EXPECT_EQ(s.termination, CalibrationTermination::kDegenerate) << s.BriefReport();
  EXPECT_NE(s.message.find("parallel"), std::string::npos) << s.message;
}

TEST(CalibrationTest, BadInputThrows) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kKannalaBrandt4);
  const cell::Board board;
  std::vector<CalibrationView> views = SyntheticViews(truth, board, {}, testing::TestSeed());
  CalibrationSummary s;
  EXPECT_THROW(Calibrate(board, 0, kHeight, views, {}, &s), Error);
  CalibrationOptions bad;
  bad.outlier_k_sigma = 0.5;
  EXPECT_THROW(Calibrate(board, kWidth, kHeight, views, bad, &s), Error);
  std::vector<CalibrationView> wrong_id = views;
  wrong_id[0].corners[0].id = board.NumInnerCorners();
  EXPECT_THROW(Calibrate(board, kWidth, kHeight, wrong_id, {}, &s), Error);
  std::vector<CalibrationView> nan = views;
  nan[1].corners[2].pixel.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Calibrate(board, kWidth, kHeight, nan, {}, &s), Error);
}

TEST(CalibrationTest, CrossValidationHalvesAgreeWithinTheirUncertainty) {
  const camera::Camera truth = TrueCamera(camera::CameraModelType::kScaramuzza);
  const cell::Board board;
  SyntheticOptions so;
  so.views = 40;
  const std::vector<CalibrationView> views = SyntheticViews(truth, board, so, testing::TestSeed());
  CalibrationOptions o;
  o.model = camera::CameraModelType::kScaramuzza;
  const CrossValidationResult r = CrossValidate(board, kWidth, kHeight, views, o);
  ASSERT_TRUE(r.difference) << r.first.BriefReport() << " / " << r.second.BriefReport();
  EXPECT_EQ(r.first.images_used, 20);
  EXPECT_EQ(r.second.images_used, 20);
  // Gaussian noise: the halves differ by about their combined sigma (max over the region a bit
  // more); a broken uncertainty would be off by a large factor either way.
  EXPECT_LT(r.max_ratio_region, 3.5);
  EXPECT_GT(r.median_ratio_region, 0.1);
  // The uncertainty map recomputed from the summary's covariance and board region is the one the
  // calibration reported.
  const ProjectionUncertainty& u = *r.first.uncertainty;
  const ProjectionUncertainty again = ComputeProjectionUncertainty(
      *r.first_camera, r.first.param_covariance, u.cols, u.rows, u.in_board_region);
  ASSERT_EQ(again.sigma_px.size(), u.sigma_px.size());
  for (size_t k = 0; k < u.sigma_px.size(); ++k) {
    if (std::isnan(u.sigma_px[k])) continue;
    EXPECT_NEAR(again.sigma_px[k], u.sigma_px[k], 1e-9 * (1.0 + u.sigma_px[k]));
    EXPECT_NEAR(LargestSigma(u.covariance_px2[k]), u.sigma_px[k], 1e-9 * (1.0 + u.sigma_px[k]));
  }
  EXPECT_THROW(ComputeProjectionUncertainty(*r.first_camera, Eigen::MatrixXd::Zero(2, 2), u.cols,
                                            u.rows, u.in_board_region),
               Error);
  // A camera compared with itself differs by nothing.
  const ProjectionDifference same = CompareCameras(*r.first_camera, *r.first_camera, 8, 6);
  EXPECT_LT(same.max_px, 1e-9);
  EXPECT_THROW(ParseCrossValidationSplit("halves"), Error);
}

// The real lab images (skipped when absent): the images MATLAB used, our corners, the Scaramuzza
// model. MATLAB reports 0.163 px on its 36 corners per image; on the same corners ours reach
// 0.150 px or better, and all our corners (rows 0-1 beside the arm included) stay close.
TEST(CalibrationTest, RealLabImagesBeatMatlab) {
  PICKPLACE_REQUIRE_REAL_DATA(root);
  const std::filesystem::path dir = root / "rbe3001-2021-a";
  std::ifstream in(dir / "matlab_session.json");
  const nlohmann::json session = nlohmann::json::parse(in);
  const cell::Board board = cell::Board::Parse("7x10@25mm");
  const CheckerboardDetector detector(board);
  constexpr int kFirstMatlabRow = 2;  // MATLAB's 4x9 grid is our rows 2..5
  std::vector<CalibrationView> all, matlab_rows;
  for (const nlohmann::json& image : session["images"]) {
    const std::string file = image["file"];
    const CornerDetection d = detector.Detect(cv::imread((dir / "images" / file).string()));
    ASSERT_TRUE(d.ok()) << file << ": " << d.reason;
    all.push_back({file, d.corners});
    CalibrationView v{file, {}};
    for (const CornerObservation& c : d.corners) {
      if (board.CornerRow(c.id) >= kFirstMatlabRow) v.corners.push_back(c);
    }
    matlab_rows.push_back(v);
  }
  CalibrationOptions o;
  o.model = camera::CameraModelType::kScaramuzza;
  CalibrationSummary s;
  ASSERT_TRUE(Calibrate(board, 800, 600, matlab_rows, o, &s)) << s.BriefReport();
  EXPECT_EQ(s.images_used, 53);
  EXPECT_LE(s.mean_error_px, 0.150) << s.BriefReport();
  ASSERT_TRUE(Calibrate(board, 800, 600, all, o, &s)) << s.BriefReport();
  EXPECT_LE(s.mean_error_px, 0.170) << s.BriefReport();
  // MATLAB's own intrinsics, within a few of our sigmas.
  EXPECT_NEAR(s.params(0), session["mapping_coefficients"][0].get<double>(),
              6.0 * s.param_sigmas(0) + 1.0);
  EXPECT_NEAR(s.params(4), session["distortion_center_0based"][0].get<double>(), 5.0);
  EXPECT_NEAR(s.params(5), session["distortion_center_0based"][1].get<double>(), 5.0);
}

}  // namespace
}  // namespace pickplace::calib
