// Twin data for the registration, localization and joint-refinement tests and the benchmark
// table: exact truth from the twin, with the detectors' errors either simulated or real.
// Corners: the true projections of the visible corners + N(0, corner_noise_px). Balls: by default
// the true silhouette centroids + N(0, ball_noise_px) (no rendering: fast); with a BallFinder
// (registration_twin_detection.h wires in vision::BallDetector) the scenes are rendered and the
// centroids are the detector's, matched to the known balls.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "pickplace/calib/calibration.h"
#include "pickplace/calib/joint_refinement.h"
#include "pickplace/calib/localization.h"
#include "pickplace/calib/registration.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/ground_truth.h"
#include "pickplace/sim/renderer.h"
#include "pickplace/sim/scene_sampling.h"
#include "pickplace/sim/twin.h"

namespace pickplace::testing {

// A ball a detector found in an image.
struct FoundBall {
  std::string color;
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();  // silhouette centre [px]
  double radius_px = 0.0;
};
// Finds the balls in a rendered BGR image; `held`: the image shows a ball in the gripper (larger
// than a ball on the board, so a size expectation from the board does not apply).
using BallFinder = std::function<std::vector<FoundBall>(const cv::Mat& image_bgr, bool held)>;

struct TwinDataOptions {
  double corner_noise_px = 0.3;  // corner detector noise [px]
  // Ball centroids: rendered images and this finder when set, else the truth + N(0,
  // ball_noise_px) [px].
  BallFinder ball_finder;
  double ball_noise_px = 0.15;
  // A detection is the known ball's when it lies within this many of its radii of the ball's
  // true silhouette centroid (neighbours on the 25 mm grid are over two radii away).
  double match_gate_radii = 0.5;
  // The held ball's poses: most of the ball in view, not behind the gripper's jaws (with the
  // sampler's default 0.3, the detector found a held ball in only 3 of 8 images).
  sim::GripperSequenceOptions gripper = [] {
    sim::GripperSequenceOptions g;
    g.min_visible_fraction = 0.9;
    return g;
  }();
  // The lens residual no model expresses: r' = r + a sin(2 pi r / period) about the image centre.
  double residual_amplitude_px = 1.0;
  double residual_period_px = 300.0;
  int board_images = 8;        // fixed-camera images of the board, the arm in random poses
  int gripper_poses = 40;      // ball-in-gripper observations
  int calibration_views = 20;  // hand-held board views for the intrinsic calibration
};

// How many known balls had a detection (rendered data; with simulated centroids every ball in
// the image counts as detected).
struct DetectionCounts {
  int images = 0;
  int known = 0;      // balls with their silhouette centroid in the image
  int detected = 0;   // matched to exactly one detection
  int ambiguous = 0;  // their detection was claimed by another known ball too
};

// A ball whose true centre is known, with its (noisy) observation.
struct TwinBall {
  calib::BallObservation observation;
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();         // true centre
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();      // true centre projection
  Eigen::Vector2d silhouette_px = Eigen::Vector2d::Zero();  // true silhouette centroid
  double visible_fraction = 1.0;                            // of its silhouette (truth)
  int col = 0, row = 0;                                     // grid corner (grid balls)
};

class TwinData {
 public:
  TwinData(const TwinDataOptions& options, uint64_t seed)
      : options_(options),
        twin_(cell::LoadWorkCell(""), motion::RobotModel::Load(),
              datasets::LensResidual::Centered(
                  cell::LoadWorkCell("").camera.width(), cell::LoadWorkCell("").camera.height(),
                  options.residual_amplitude_px, options.residual_period_px)),
        rng_(seed),
        seed_(seed) {}

  const sim::Twin& twin() const { return twin_; }
  const cell::WorkCell& true_cell() const { return twin_.cell(); }

  // Fixed-camera images of the board at the cell's place, the arm at random poses.
  std::vector<calib::CalibrationView> BoardViews() {
    std::vector<calib::CalibrationView> views;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const motion::RobotModel& robot = twin_.robot();
    for (int i = 0; i < options_.board_images; ++i) {
      sim::Scene scene = twin_.EmptyScene();
      Eigen::Vector3d q = twin_.RestJointAngles();
      if (i > 0) {
        for (int j = 0; j < 3; ++j) {
          const auto& limits = robot.joint(j);
          q[j] = limits.min + u(rng_) * (limits.max - limits.min);
        }
      }
      twin_.PoseArm(&scene, q);
      const datasets::ImageTruth truth = sim::ComputeTruth(scene, twin_.lens(), FastTruth());
      calib::CalibrationView v;
      v.name = fmt::format("board{}", i);
      for (int id = 0; id < static_cast<int>(truth.corners.size()); ++id) {
        if (!truth.corners[id].visible) continue;
        v.corners.push_back({id, truth.corners[id].pixel + Noise(options_.corner_noise_px)});
      }
      views.push_back(std::move(v));
    }
    return views;
  }

  // A ball on every inner corner of the board, the arm out of view (taken away, as one would for
  // this set-up).
  std::vector<TwinBall> GridBalls() {
    sim::BallSceneOptions o;
    o.grid = true;
    o.off_board_fraction = 0.0;
    o.touching_fraction = 0.0;
    o.gripper_probability = 0.0;
    sim::Scene scene = sim::SampleBallScene(twin_, o, seed_ + 17);
    scene.joint_angles.reset();
    scene.arm.reset();
    const cell::Board& board = twin_.cell().board;
    const Eigen::Isometry3d board_T_base = twin_.cell().base_T_board.inverse();
    std::vector<TwinBall> balls;
    for (TwinBall& t : Observe(scene, seed_ + 17, &grid_counts_)) {
      const Eigen::Vector3d p_board = board_T_base * t.p_base;
      t.col = static_cast<int>(std::lround(p_board.x() / board.square_mm));
      t.row = static_cast<int>(std::lround(p_board.y() / board.square_mm));
      t.observation.label = fmt::format("grid c{}r{}", t.col, t.row);
      t.observation.position_mm = p_board;  // where it was placed: a corner, radius up
      t.observation.frame = calib::PointFrame::kBoard;
      balls.push_back(t);
    }
    return balls;
  }

  // A ball held by the gripper at random poses, its centre known from the kinematics.
  std::vector<TwinBall> GripperBalls() {
    std::vector<TwinBall> balls;
    for (int i = 0; i < options_.gripper_poses; ++i) {
      const std::optional<sim::Scene> scene =
          sim::SampleGripperScene(twin_, options_.gripper, seed_ + 1000 + i);
      if (!scene) continue;
      for (TwinBall& t : Observe(*scene, seed_ + 1000 + i, &gripper_counts_)) {
        t.observation.label = fmt::format("gripper {}", i);
        t.observation.position_mm = t.p_base;
        t.observation.frame = calib::PointFrame::kBase;
        balls.push_back(t);
      }
    }
    return balls;
  }

  const DetectionCounts& grid_counts() const { return grid_counts_; }
  const DetectionCounts& gripper_counts() const { return gripper_counts_; }

  // The intrinsic calibration a user would run first: hand-held board views, `model`.
  std::optional<camera::Camera> Calibrate(camera::CameraModelType model,
                                          calib::CalibrationSummary* summary) {
    std::vector<calib::CalibrationView> views;
    sim::CalibrationViewOptions o;
    o.arm_probability = 0.0;
    for (int i = 0; i < options_.calibration_views; ++i) {
      const sim::Scene scene = sim::SampleCalibrationView(twin_, o, seed_ + 5000 + i);
      const datasets::ImageTruth truth = sim::ComputeTruth(scene, twin_.lens(), FastTruth());
      calib::CalibrationView v;
      v.name = fmt::format("calib{}", i);
      for (int id = 0; id < static_cast<int>(truth.corners.size()); ++id) {
        if (truth.corners[id].visible)
          v.corners.push_back({id, truth.corners[id].pixel + Noise(options_.corner_noise_px)});
      }
      views.push_back(std::move(v));
    }
    calib::CalibrationOptions co;
    co.model = model;
    const camera::Camera& cam = twin_.lens().camera();
    return calib::Calibrate(twin_.cell().board, cam.width(), cam.height(), views, co, summary);
  }

 private:
  static sim::TruthOptions FastTruth() {
    sim::TruthOptions t;
    t.coverage_step_px = 2.0;  // only the visible fraction uses it; the centroid is exact
    return t;
  }
  // The balls of `scene` (grid balls, or the held ball) whose silhouette centroid is in the image,
  // with their observed centroids: simulated, or rendered and detected (undetected balls are left
  // out and counted).
  std::vector<TwinBall> Observe(const sim::Scene& scene, uint64_t seed, DetectionCounts* counts) {
    const bool render = static_cast<bool>(options_.ball_finder);
    datasets::ImageTruth truth;
    std::vector<FoundBall> found;
    bool held = false;
    for (const sim::Ball& b : scene.balls) held = held || b.in_gripper;
    if (render) {
      const sim::SyntheticImage shot = twin_.Render(scene, sim::RenderOptions{}, seed, FastTruth());
      truth = shot.truth;
      found = options_.ball_finder(shot.image, held);
    } else {
      truth = sim::ComputeTruth(scene, twin_.lens(), FastTruth());
    }
    ++counts->images;
    // Each known ball's nearest detection of its colour within the gate; claims count claimants.
    std::vector<int> match(truth.balls.size(), -1);
    std::vector<int> claims(found.size(), 0);
    for (size_t k = 0; k < truth.balls.size(); ++k) {
      const datasets::BallTruth& b = truth.balls[k];
      if (held && !b.in_gripper) continue;
      if (!twin_.lens().IsInImage(b.silhouette_px)) continue;
      ++counts->known;
      if (!render) continue;
      double best = std::numeric_limits<double>::infinity();
      for (size_t d = 0; d < found.size(); ++d) {
        const double dist = (found[d].center_px - b.silhouette_px).norm();
        if (found[d].color == b.color && dist <= options_.match_gate_radii * found[d].radius_px &&
            dist < best) {
          best = dist;
          match[k] = static_cast<int>(d);
        }
      }
      if (match[k] >= 0) ++claims[match[k]];
    }
    std::vector<TwinBall> balls;
    for (size_t k = 0; k < truth.balls.size(); ++k) {
      const datasets::BallTruth& b = truth.balls[k];
      if (held && !b.in_gripper) continue;
      if (!twin_.lens().IsInImage(b.silhouette_px)) continue;
      TwinBall t;
      if (render) {
        if (match[k] < 0) continue;
        if (claims[match[k]] > 1) {
          ++counts->ambiguous;
          continue;
        }
        t.observation.pixel = found[match[k]].center_px;
      } else {
        t.observation.pixel = b.silhouette_px + Noise(options_.ball_noise_px);
      }
      ++counts->detected;
      t.p_base = b.p_base;
      t.centre_px = b.center_px;
      t.silhouette_px = b.silhouette_px;
      t.visible_fraction = b.visible_fraction;
      t.observation.radius_mm = b.radius_mm;
      balls.push_back(t);
    }
    return balls;
  }

  Eigen::Vector2d Noise(double sigma) {
    std::normal_distribution<double> n(0.0, sigma);
    return {n(rng_), n(rng_)};
  }

  TwinDataOptions options_;
  sim::Twin twin_;
  std::mt19937_64 rng_;
  uint64_t seed_;
  DetectionCounts grid_counts_;
  DetectionCounts gripper_counts_;
};

}  // namespace pickplace::testing

// The whole chain on one twin data set, for the joint-refinement test and the benchmark table.
namespace pickplace::testing {

struct ErrorStats {
  double mean_mm = 0.0;
  double p95_mm = 0.0;
  double max_mm = 0.0;
  int count = 0;
};

inline ErrorStats Stats(std::vector<double> errors) {
  ErrorStats s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  std::sort(errors.begin(), errors.end());
  double sum = 0.0;
  for (double e : errors) sum += e;
  s.mean_mm = sum / errors.size();
  s.p95_mm = errors[static_cast<size_t>(std::ceil(0.95 * errors.size())) - 1];
  s.max_mm = errors.back();
  return s;
}

// Base-frame error [mm] of each ball located from its observed centroid; NaN when not located.
inline std::vector<double> LocalizationErrors(const cell::WorkCell& cell,
                                              const calib::LocalizationOptions& options,
                                              const std::vector<TwinBall>& balls) {
  const calib::BallLocalizer localizer(cell, options);
  std::vector<double> errors;
  for (const TwinBall& b : balls) {
    const calib::BallLocation at = localizer.Locate(b.observation.pixel, b.observation.radius_mm);
    errors.push_back(at.ok() ? (at.p_base - b.p_base).norm()
                             : std::numeric_limits<double>::quiet_NaN());
  }
  return errors;
}

// One row per stage of the table.
struct PipelineRow {
  std::string name;
  std::vector<double> errors_mm;  // per test ball
};

struct PipelineResult {
  calib::RegistrationSummary registration;
  calib::JointRefinementSummary joint;          // intrinsics + pose
  calib::JointRefinementSummary correction;     // plus the radial correction
  calib::JointRefinementSummary without_prior;  // the same without the intrinsics prior
  std::optional<camera::Camera> without_prior_camera;
  calib::CalibrationSummary calibration;
  std::vector<PipelineRow> rows;
  std::vector<TwinBall> test_balls;
  int train_balls = 0;
  DetectionCounts grid_counts;
  DetectionCounts gripper_counts;
  std::optional<cell::WorkCell> final_cell;
  std::string failure;  // empty when every stage ran
};

// Hold-out: refine on the gripper sequence and the grid balls with (col + row) even, report on
// the grid balls with (col + row) odd.
inline PipelineResult RunPipeline(const TwinDataOptions& options, uint64_t seed,
                                  camera::CameraModelType model) {
  PipelineResult r;
  TwinData data(options, seed);
  const std::optional<camera::Camera> camera = data.Calibrate(model, &r.calibration);
  if (!camera) {
    r.failure = "calibration: " + r.calibration.BriefReport();
    return r;
  }
  cell::WorkCell cell = data.true_cell();
  cell.camera = *camera;
  const std::vector<calib::CalibrationView> views = data.BoardViews();
  const auto base_T_camera =
      calib::RegisterCamera(cell.camera, cell.board, cell.base_T_board, views, {}, &r.registration);
  if (!base_T_camera) {
    r.failure = r.registration.BriefReport();
    return r;
  }
  cell.base_T_camera = *base_T_camera;

  calib::JointRefinementData train;
  train.board_views = views;
  train.intrinsics_covariance = r.calibration.param_covariance;
  for (const TwinBall& b : data.GripperBalls()) train.balls.push_back(b.observation);
  for (const TwinBall& b : data.GridBalls()) {
    if ((b.col + b.row) % 2 == 0) {
      train.balls.push_back(b.observation);
    } else {
      r.test_balls.push_back(b);
    }
  }
  r.train_balls = static_cast<int>(train.balls.size());
  r.grid_counts = data.grid_counts();
  r.gripper_counts = data.gripper_counts();

  calib::LocalizationOptions plain;
  plain.height_compensation = false;
  plain.silhouette_correction = false;
  calib::LocalizationOptions height = plain;
  height.height_compensation = true;
  const calib::LocalizationOptions full;
  r.rows.push_back({"no height compensation", LocalizationErrors(cell, plain, r.test_balls)});
  r.rows.push_back({"height compensation", LocalizationErrors(cell, height, r.test_balls)});
  r.rows.push_back({"+ silhouette bias correction", LocalizationErrors(cell, full, r.test_balls)});

  calib::JointRefinementOptions jo;
  jo.estimate_radial_correction = false;
  // Simulated centroids: their known noise; detected ones: the refinement's default sigma.
  jo.ball_sigma_px =
      options.ball_finder ? calib::JointRefinementOptions{}.ball_sigma_px : options.ball_noise_px;
  jo.corner_sigma_px = options.corner_noise_px;
  const std::optional<cell::WorkCell> joint = calib::RefineJointly(cell, train, jo, &r.joint);
  if (!joint) {
    r.failure = r.joint.BriefReport();
    return r;
  }
  r.rows.push_back({"+ joint refinement", LocalizationErrors(*joint, full, r.test_balls)});
  jo.estimate_radial_correction = true;
  r.final_cell = calib::RefineJointly(cell, train, jo, &r.correction);
  if (!r.final_cell) {
    r.failure = r.correction.BriefReport();
    return r;
  }
  r.rows.push_back({"+ radial correction", LocalizationErrors(*r.final_cell, full, r.test_balls)});
  // For comparison (not a stage): the same without the calibration's prior on the intrinsics.
  train.intrinsics_covariance.reset();
  const std::optional<cell::WorkCell> no_prior =
      calib::RefineJointly(cell, train, jo, &r.without_prior);
  if (!no_prior) {
    r.failure = "without the prior: " + r.without_prior.BriefReport();
    return r;
  }
  r.rows.push_back({"(radial correction, no intrinsics prior)",
                    LocalizationErrors(*no_prior, full, r.test_balls)});
  r.without_prior_camera = no_prior->camera;
  return r;
}

}  // namespace pickplace::testing
