// The joint refinement: exact recovery from noise-free data, the localization goals on the
// twin with a lens residual and hold-out balls, and bad input.
#include "pickplace/calib/joint_refinement.h"

#include <gtest/gtest.h>

#include "pickplace/core/error.h"
#include "pickplace/testing/registration_twin_data.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::calib {
namespace {

// The localization goals over the whole board [mm].
constexpr double kGoalMeanMm = 0.3;
constexpr double kGoalMaxMm = 1.0;
// Simulated centroids do not suffer from the jaws hiding the held ball, so the tests accept the
// sampler's default (fewer resampled poses, faster) instead of the detector's 0.9.
constexpr double kSimulatedMinVisible = 0.3;

// RunPipeline's rows, in its order.
enum PipelineStage {
  kNoHeightCompensation = 0,
  kHeightCompensation,
  kSilhouetteBias,
  kJointRefinement,
  kRadialCorrection,
  kRadialCorrectionNoPrior,
  kNumStages
};

// Every observation of the twin data: the board views, the held balls and the grid balls, in the
// order the tests always drew them (the data draws from its own generator, so order matters).
JointRefinementData AllObservations(testing::TwinData& data) {
  JointRefinementData d;
  d.board_views = data.BoardViews();
  for (const testing::TwinBall& b : data.GripperBalls()) d.balls.push_back(b.observation);
  for (const testing::TwinBall& b : data.GridBalls()) d.balls.push_back(b.observation);
  return d;
}

TEST(JointRefinementTest, RecoversThePerturbedCellFromNoiseFreeData) {
  testing::TwinDataOptions o;
  o.residual_amplitude_px = 0.0;
  o.corner_noise_px = 0.0;
  o.ball_noise_px = 0.0;
  o.gripper_poses = 20;
  o.gripper.min_visible_fraction = kSimulatedMinVisible;
  testing::TwinData data(o, testing::TestSeed());
  const cell::WorkCell& truth = data.true_cell();
  JointRefinementData d = AllObservations(data);
  cell::WorkCell start = truth;
  start.base_T_camera.translate(Eigen::Vector3d(2.0, -1.5, 3.0));
  start.base_T_camera.rotate(Eigen::AngleAxisd(0.01, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::VectorXd p = truth.camera.params();
  p[0] *= 1.01;  // a0: the focal length
  p[4] += 2.0;   // cx
  start.camera =
      camera::Camera(truth.camera.type(), truth.camera.width(), truth.camera.height(), p);
  JointRefinementOptions opt;
  opt.estimate_radial_correction = false;
  opt.compute_covariance = false;
  JointRefinementSummary s;
  const std::optional<cell::WorkCell> out = RefineJointly(start, d, opt, &s);
  ASSERT_TRUE(out) << s.BriefReport();
  EXPECT_LT(s.ball_rms_px, 1e-3) << s.BriefReport();
  EXPECT_LT(s.corner_rms_px, 1e-3) << s.BriefReport();
  // Exact up to the silhouette polygons' discretisation (64 vs the twin's 720 points).
  EXPECT_LT((out->base_T_camera.translation() - truth.base_T_camera.translation()).norm(), 0.01);
  EXPECT_NEAR(out->camera.params()[0], truth.camera.params()[0], 0.02);
}

TEST(JointRefinementTest, MeetsTheGoalsOnHeldOutBalls) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  // Fewer views than the benchmark table, to keep the test to seconds.
  testing::TwinDataOptions o;
  o.calibration_views = 12;
  o.gripper_poses = 20;
  o.gripper.min_visible_fraction = kSimulatedMinVisible;
  o.board_images = 6;
  const testing::PipelineResult r =
      testing::RunPipeline(o, seed, camera::CameraModelType::kKannalaBrandt4);
  ASSERT_TRUE(r.failure.empty()) << r.failure;
  ASSERT_EQ(r.rows.size(), static_cast<size_t>(kNumStages));
  ASSERT_GE(r.test_balls.size(), 20u);
  std::vector<testing::ErrorStats> stats;
  for (const testing::PipelineRow& row : r.rows) {
    stats.push_back(testing::Stats(row.errors_mm));
    ASSERT_EQ(stats.back().count, static_cast<int>(r.test_balls.size()));
    for (double e : row.errors_mm) ASSERT_TRUE(std::isfinite(e)) << row.name;
  }
  const testing::ErrorStats& final_stats = stats[kRadialCorrection];
  EXPECT_LE(final_stats.mean_mm, kGoalMeanMm) << r.correction.BriefReport();
  EXPECT_LE(final_stats.max_mm, kGoalMaxMm) << r.correction.BriefReport();
  // Each stage helps: height compensation by millimetres, the rest by a margin.
  EXPECT_GT(stats[kNoHeightCompensation].mean_mm, 3.0 * stats[kHeightCompensation].mean_mm);
  EXPECT_LT(stats[kRadialCorrection].max_mm, stats[kSilhouetteBias].max_mm);
  // The correction stays a few px where the balls are: it absorbs the lens's 1 px ripple, what
  // the calibration's polynomial left, and what it trades with the refined intrinsics.
  const camera::RadialCorrection& rc = r.final_cell->radial_correction;
  double data_radius = 0.0;
  for (const testing::TwinBall& b : r.test_balls)
    data_radius = std::max(data_radius, (b.silhouette_px - rc.centre_px()).norm());
  double max_delta = 0.0;
  for (double radius = 0.0; radius <= data_radius; radius += 1.0)
    max_delta = std::max(max_delta, std::abs(rc.Delta(radius)));
  EXPECT_GT(max_delta, 0.2) << rc.ToString();
  EXPECT_LT(max_delta, 5.0) << rc.ToString();
  // Beyond the observations it falls back to the bare model instead of drifting: its range ends
  // two knots past the farthest training ball or corner (all inside the image), it stays within
  // what it is inside while it falls, and it is zero beyond.
  const double image_radius =
      (Eigen::Vector2d(-0.5, -0.5) - rc.centre_px()).norm();  // a corner, for the lab's centre
  EXPECT_LT(rc.max_radius_px(), 1.3 * image_radius) << rc.ToString();
  const int n = rc.num_coefficients();
  const double train_radius = rc.max_radius_px() * (n - 2) / n;
  EXPECT_GE(train_radius, data_radius);
  double max_inside = 0.0;
  for (double radius = 0.0; radius <= train_radius; radius += 1.0)
    max_inside = std::max(max_inside, std::abs(rc.Delta(radius)));
  for (double radius = train_radius; radius <= 2.0 * image_radius; radius += 1.0) {
    EXPECT_LE(std::abs(rc.Delta(radius)), max_inside + 1e-9) << radius;
    if (radius >= rc.max_radius_px()) {
      EXPECT_EQ(rc.Delta(radius), 0.0) << radius;
    }
  }
  // The solves' costs are reported per solve (their problems differ); each solve descends.
  ASSERT_EQ(static_cast<int>(r.correction.solve_costs.size()), r.correction.solves);
  for (const JointRefinementSolve& solve : r.correction.solve_costs)
    EXPECT_LE(solve.final_cost, solve.initial_cost);
  EXPECT_FALSE(r.correction.solve_costs.back().robust);
}

TEST(JointRefinementTest, TheCalibrationPriorHoldsTheIntrinsics) {
  testing::TwinDataOptions o;
  o.gripper_poses = 0;  // corners and grid balls fix a0 when it is the only free intrinsic
  o.residual_amplitude_px = 0.0;  // an exact lens: the truth is what the data says
  o.board_images = 4;
  testing::TwinData data(o, testing::TestSeed() + 11);
  const cell::WorkCell& truth = data.true_cell();
  JointRefinementData d = AllObservations(data);
  // Start from a focal length 1% off; a calibration that claims a0 to within 0.05 px (and
  // everything else exactly) keeps it near there, against the balls' evidence.
  cell::WorkCell start = truth;
  Eigen::VectorXd p = truth.camera.params();
  p[0] *= 1.01;
  start.camera =
      camera::Camera(truth.camera.type(), truth.camera.width(), truth.camera.height(), p);
  const int n = truth.camera.num_params();
  Eigen::MatrixXd tight = Eigen::MatrixXd::Zero(n, n);
  constexpr double kSigma = 0.05;
  tight(0, 0) = kSigma * kSigma;
  JointRefinementOptions opt;
  opt.estimate_radial_correction = false;
  JointRefinementSummary s;
  d.intrinsics_covariance = tight;
  const std::optional<cell::WorkCell> held = RefineJointly(start, d, opt, &s);
  ASSERT_TRUE(held) << s.BriefReport();
  // Zero variance: held fixed exactly.
  for (int i = 1; i < n; ++i) EXPECT_EQ(held->camera.params()[i], p[i]);
  // A loose prior lets the balls and corners pull it most of the way back to the truth (one
  // fixed board pose: a0 trades with the camera's distance, within the corner noise) ...
  Eigen::MatrixXd loose = tight;
  loose(0, 0) = 100.0 * 100.0;
  d.intrinsics_covariance = loose;
  const std::optional<cell::WorkCell> free = RefineJointly(start, d, opt, &s);
  ASSERT_TRUE(free) << s.BriefReport();
  const double offset = std::abs(p[0] - truth.camera.params()[0]);
  EXPECT_LT(std::abs(free->camera.params()[0] - truth.camera.params()[0]), 0.3 * offset)
      << s.BriefReport();
  // ... and the tight one keeps it within a few of its sigmas of the calibration: a Gaussian
  // prior weighs the data's pull against the claimed certainty, so it moves a little.
  EXPECT_LT(std::abs(held->camera.params()[0] - p[0]), 8.0 * kSigma);
  EXPECT_LT(std::abs(held->camera.params()[0] - p[0]),
            0.05 * std::abs(free->camera.params()[0] - p[0]))
      << s.BriefReport();
}

TEST(JointRefinementTest, BadInputAndDegenerateRequests) {
  const cell::WorkCell cell = cell::LoadWorkCell("");
  JointRefinementSummary s;
  JointRefinementData d;
  d.board_views = {{"img", {{0, {100.0, 100.0}}, {1, {120.0, 100.0}}}}};
  d.balls.push_back({"ball", {std::nan(""), 1.0}, {0, 0, -10}, PointFrame::kBoard, 10.0});
  EXPECT_THROW(RefineJointly(cell, d, {}, &s), Error);
  d.balls.clear();
  d.intrinsics_covariance = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_THROW(RefineJointly(cell, d, {}, &s), Error);
  d.intrinsics_covariance.reset();
  d.board_views[0].corners.push_back({500, {1.0, 1.0}});
  EXPECT_THROW(RefineJointly(cell, d, {}, &s), Error);
  d.board_views[0].corners.pop_back();
  // base_T_board cannot move when nothing is known in the base frame.
  for (int id = 2; id < 20; ++id) d.board_views[0].corners.push_back({id, {100.0 + id, 100.0}});
  JointRefinementOptions opt;
  opt.refine_base_T_board = true;
  EXPECT_FALSE(RefineJointly(cell, d, opt, &s));
  EXPECT_EQ(s.termination, JointRefinementTermination::kTooFewObservations);
  opt.radial_coefficients = 2;
  EXPECT_THROW(RefineJointly(cell, d, opt, &s), Error);
}

}  // namespace
}  // namespace pickplace::calib
