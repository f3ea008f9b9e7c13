#include "pickplace/calib/registration.h"

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <opencv2/calib3d.hpp>

#include "internal/corner_residual.h"
#include "internal/option_checks.h"
#include "internal/pose_math.h"
#include "internal/robust_solve.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::calib {
namespace {

constexpr int kMinPnPCorners = 4;
// Rays this close to perpendicular to the optical axis cannot go on the normalised plane (PnP
// with IPPE works there); fisheye pixels beyond ~84 degrees are left out of the initial pose.
constexpr double kMinRayZ = 0.1;
// Gradient tolerance of each solve (the function and parameter tolerances are options).
constexpr double kGradientTolerance = 1e-14;

void CheckViews(const cell::Board& board, const std::vector<CalibrationView>& views) {
  for (const CalibrationView& v : views) {
    for (const CornerObservation& c : v.corners) {
      if (c.id < 0 || c.id >= board.NumInnerCorners())
        throw Error(
            fmt::format("registration: image '{}': corner id {} is outside the board {} "
                        "(0..{})",
                        v.name, c.id, board.ToString(), board.NumInnerCorners() - 1));
      if (!c.pixel.allFinite())
        throw Error(
            fmt::format("registration: image '{}': corner {} has a non-finite pixel "
                        "[{}, {}]",
                        v.name, c.id, c.pixel.x(), c.pixel.y()));
    }
  }
}

struct Corner {
  int image = 0;
  int id = 0;
  Eigen::Vector2d pixel;
  Eigen::Vector2d board_mm;
  bool active = true;
};

// The refinement of one camera_T_board over all corners, for one camera model (held fixed).
template <typename Model>
class PoseRefiner {
 public:
  static constexpr int kN = Model::kNumParams;

  PoseRefiner(const Model& model, std::vector<Corner> corners, const RegistrationOptions& options)
      : model_(model),
        corners_(std::move(corners)),
        options_(options),
        solver_(internal::SettingsFrom("registration", options, options.robust_loss_scale_px,
                                       kGradientTolerance),
                [this](ceres::Problem* problem, ceres::LossFunction* loss) {
                  AddCorners(problem, loss);
                }) {
    for (int i = 0; i < kN; ++i) intrinsics_[i] = model.params()[i];
  }

  void SetPose(const Eigen::Isometry3d& camera_T_board) {
    const Eigen::Quaterniond q(camera_T_board.linear());
    pose_[0] = q.x();
    pose_[1] = q.y();
    pose_[2] = q.z();
    pose_[3] = q.w();
    for (int i = 0; i < 3; ++i) pose_[4 + i] = camera_T_board.translation()[i];
  }
  Eigen::Isometry3d Pose() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(pose_[3], pose_[0], pose_[1], pose_[2]).toRotationMatrix();
    T.translation() << pose_[4], pose_[5], pose_[6];
    return T;
  }

  // Per-corner residual vector at the current pose (NaN where it cannot project).
  Eigen::Vector2d Residual(const Corner& c) const {
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    model_.Project(Pose() * Eigen::Vector3d(c.board_mm.x(), c.board_mm.y(), 0.0), &uv);
    return uv - c.pixel;
  }

  int ActiveCount() const {
    return static_cast<int>(
        std::count_if(corners_.begin(), corners_.end(), [](const Corner& c) { return c.active; }));
  }

  // The robust solve, one rejection round, the final solve. False when Ceres failed (why in
  // failure()) or too few corners are left (why in *summary).
  bool Solve(RegistrationSummary* summary) {
    const bool solved = solver_.Run(options_.reject_outliers ? 1 : 0, [&] {
      if (RejectOutliers(summary) == 0) return internal::RobustSolver::Round::kUnchanged;
      if (ActiveCount() >= options_.min_corners) return internal::RobustSolver::Round::kChanged;
      summary->termination = RegistrationTermination::kTooFewCorners;
      summary->message = fmt::format("{} corners left after outlier rejection, need at least {}",
                                     ActiveCount(), options_.min_corners);
      return internal::RobustSolver::Round::kStop;
    });
    summary->iterations = solver_.iterations();
    return solved;
  }

  const internal::RobustSolver& solver() const { return solver_; }
  const std::vector<Corner>& corners() const { return corners_; }
  double* pose() { return pose_.data(); }

 private:
  void AddCorners(ceres::Problem* problem, ceres::LossFunction* loss) {
    for (const Corner& c : corners_) {
      if (!c.active) continue;
      problem->AddResidualBlock(internal::CornerResidual<Model>::Create(c.pixel, c.board_mm), loss,
                                intrinsics_.data(), pose_.data());
    }
    problem->SetParameterBlockConstant(intrinsics_.data());
    problem->SetManifold(pose_.data(), &pose_manifold_);
  }

  // Drops the corners beyond k robust sigmas, with their reasons; returns how many.
  int RejectOutliers(RegistrationSummary* summary) {
    std::vector<Eigen::Vector2d> residuals;
    for (const Corner& c : corners_) {
      if (c.active) residuals.push_back(Residual(c));
    }
    const internal::OutlierTest test(residuals, options_.outlier_k_sigma,
                                     internal::kMinCornerOutlierPx);
    int dropped = 0;
    for (Corner& c : corners_) {
      if (!c.active) continue;
      const Eigen::Vector2d r = Residual(c);
      std::optional<std::string> reason = test.Reason(r);
      if (!reason) continue;
      c.active = false;
      summary->dropped_corners.push_back({c.image, c.id, c.pixel, r.norm(), std::move(*reason)});
      ++dropped;
    }
    summary->corners_rejected += dropped;
    return dropped;
  }

  Model model_;
  std::vector<Corner> corners_;
  RegistrationOptions options_;
  std::array<double, kN> intrinsics_{};
  std::array<double, 7> pose_{};
  ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>
      pose_manifold_;
  internal::RobustSolver solver_;
};

template <typename Model>
std::optional<Eigen::Isometry3d> RegisterWithModel(const Model& model, const camera::Camera& camera,
                                                   const cell::Board& board,
                                                   const Eigen::Isometry3d& base_T_board,
                                                   const std::vector<CalibrationView>& views,
                                                   const RegistrationOptions& options,
                                                   RegistrationSummary* s) {
  // Initial pose: PnP per image, keep the one with the median RMS over all corners.
  std::vector<Corner> corners;
  std::vector<Eigen::Isometry3d> candidates;
  for (int i = 0; i < static_cast<int>(views.size()); ++i) {
    for (const CornerObservation& c : views[i].corners)
      corners.push_back({i, c.id, c.pixel, board.CornerPoint(c.id).head<2>(), true});
    std::string why;
    if (auto pose = EstimateBoardPose(camera, board, views[i].corners, &why)) {
      candidates.push_back(*pose);
    } else {
      spdlog::debug("registration: image '{}': no PnP pose: {}", views[i].name, why);
    }
  }
  if (static_cast<int>(corners.size()) < options.min_corners) {
    s->termination = RegistrationTermination::kTooFewCorners;
    s->message = fmt::format("{} corners in {} images, need at least {}", corners.size(),
                             views.size(), options.min_corners);
    return std::nullopt;
  }
  if (candidates.empty()) {
    s->termination = RegistrationTermination::kPnPFailed;
    s->message = "no image gave a board pose by PnP";
    return std::nullopt;
  }
  PoseRefiner<Model> refiner(model, std::move(corners), options);
  auto rms_of = [&]() {
    double sum = 0.0;
    int n = 0;
    for (const Corner& c : refiner.corners()) {
      if (!c.active) continue;
      const Eigen::Vector2d r = refiner.Residual(c);
      sum += r.allFinite() ? r.squaredNorm() : 1e12;
      ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  };
  std::vector<std::pair<double, int>> scored;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    refiner.SetPose(candidates[i]);
    scored.push_back({rms_of(), i});
  }
  std::sort(scored.begin(), scored.end());
  refiner.SetPose(candidates[scored[scored.size() / 2].second]);
  s->initial_rms_px = scored[scored.size() / 2].first;

  if (!refiner.Solve(s)) {
    if (!refiner.solver().failure().empty()) {
      s->termination = RegistrationTermination::kSolverFailed;
      s->message = refiner.solver().failure();
    }
    return std::nullopt;
  }
  s->corners_used = refiner.ActiveCount();
  const bool converged = refiner.solver().converged();
  s->termination =
      converged ? RegistrationTermination::kConverged : RegistrationTermination::kNoConvergence;
  s->camera_T_board = refiner.Pose();
  s->base_T_camera = base_T_board * s->camera_T_board.inverse();
  s->rms_px = rms_of();
  s->images.resize(views.size());
  std::vector<double> sums(views.size(), 0.0);
  for (int i = 0; i < static_cast<int>(views.size()); ++i) {
    s->images[i].name = views[i].name;
    s->images[i].corners = static_cast<int>(views[i].corners.size());
  }
  for (const Corner& c : refiner.corners()) {
    if (!c.active) continue;
    sums[c.image] += refiner.Residual(c).squaredNorm();
    ++s->images[c.image].corners_used;
  }
  for (size_t i = 0; i < views.size(); ++i) {
    const int n = s->images[i].corners_used;
    s->images[i].rms_px = n > 0 ? std::sqrt(sums[i] / n) : 0.0;
  }

  if (options.compute_covariance) {
    const std::unique_ptr<ceres::Covariance> covariance =
        refiner.solver().Covariance({refiner.pose()}, ceres::DENSE_SVD);
    if (covariance == nullptr) {
      s->termination = RegistrationTermination::kSolverFailed;
      s->message = "the pose covariance is singular (corners on a line?)";
      return std::nullopt;
    }
    // Tangent covariance of the pose (rotation: left perturbation in the camera frame, then
    // translation), per unit residual variance.
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> tangent_cov;
    covariance->GetCovarianceBlockInTangentSpace(refiner.pose(), refiner.pose(),
                                                 tangent_cov.data());
    s->corner_sigma_px = options.corner_sigma_px > 0.0
                             ? options.corner_sigma_px
                             : std::sqrt(refiner.solver().ResidualVariance());
    s->covariance = internal::InversePoseCovariance(base_T_board, s->camera_T_board, tangent_cov) *
                    (s->corner_sigma_px * s->corner_sigma_px);
    for (int i = 0; i < 3; ++i) {
      s->rotation_sigma_deg[i] = std::sqrt(s->covariance(i, i)) * 180.0 / std::numbers::pi;
      s->translation_sigma_mm[i] = std::sqrt(s->covariance(3 + i, 3 + i));
    }
  }
  s->message = fmt::format("{} corners in {} images, rms {:.3f} px", s->corners_used, views.size(),
                           s->rms_px);
  return s->base_T_camera;
}

}  // namespace

bool RegistrationOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.Positive("robust_loss_scale_px", robust_loss_scale_px) &&
         check.Greater("outlier_k_sigma", outlier_k_sigma, 1.0) &&
         check.AtLeast("min_corners", min_corners, kMinPnPCorners) &&
         check.NonNegative("corner_sigma_px", corner_sigma_px) &&
         check.Solve(max_iterations, function_tolerance, parameter_tolerance);
}

std::string_view RegistrationTerminationName(RegistrationTermination t) {
  switch (t) {
    case RegistrationTermination::kConverged:
      return "converged";
    case RegistrationTermination::kNoConvergence:
      return "no convergence";
    case RegistrationTermination::kTooFewCorners:
      return "too few corners";
    case RegistrationTermination::kPnPFailed:
      return "PnP failed";
    case RegistrationTermination::kSolverFailed:
      return "solver failed";
  }
  return "unknown";
}

std::string RegistrationSummary::BriefReport() const {
  if (!ok())
    return fmt::format("registration failed ({}): {}", RegistrationTerminationName(termination),
                       message);
  const Eigen::Vector3d c = base_T_camera.translation();
  return fmt::format(
      "registration {}: {}; camera at base [{:.2f}, {:.2f}, {:.2f}] mm, sigma [{:.3f}, {:.3f}, "
      "{:.3f}] mm, rotation sigma [{:.4f}, {:.4f}, {:.4f}] deg; {} corners rejected, {} "
      "iterations, {:.3f} s",
      RegistrationTerminationName(termination), message, c.x(), c.y(), c.z(),
      translation_sigma_mm.x(), translation_sigma_mm.y(), translation_sigma_mm.z(),
      rotation_sigma_deg.x(), rotation_sigma_deg.y(), rotation_sigma_deg.z(), corners_rejected,
      iterations, time_s);
}

Eigen::Matrix<double, 6, 1> PoseDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return internal::PoseDifferenceOf(a, b);
}

std::optional<Eigen::Isometry3d> EstimateBoardPose(const camera::Camera& camera,
                                                   const cell::Board& board,
                                                   const std::vector<CornerObservation>& corners,
                                                   std::string* why) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> normalised;
  for (const CornerObservation& c : corners) {
    Eigen::Vector3d ray;
    if (!c.pixel.allFinite() || !camera.Unproject(c.pixel, &ray) || ray.z() < kMinRayZ) continue;
    const Eigen::Vector3d p = board.CornerPoint(c.id);
    object.emplace_back(p.x(), p.y(), p.z());
    normalised.emplace_back(ray.x() / ray.z(), ray.y() / ray.z());
  }
  if (static_cast<int>(object.size()) < kMinPnPCorners) {
    *why = fmt::format("{} corners with a ray in front of the camera, need {}", object.size(),
                       kMinPnPCorners);
    return std::nullopt;
  }
  cv::Mat rvec, tvec;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  bool ok = false;
  try {
    ok = cv::solvePnP(object, normalised, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
  } catch (const cv::Exception& e) {
    *why = std::string("PnP failed: ") + e.what();
    return std::nullopt;
  }
  if (!ok) {
    *why = "PnP found no pose";
    return std::nullopt;
  }
  const Eigen::Vector3d w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = internal::RotationExp(w);
  T.translation() << tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2);
  if (!T.matrix().allFinite()) {
    *why = "PnP returned a non-finite pose";
    return std::nullopt;
  }
  return T;
}

std::optional<Eigen::Isometry3d> RegisterCamera(const camera::Camera& camera,
                                                const cell::Board& board,
                                                const Eigen::Isometry3d& base_T_board,
                                                const std::vector<CalibrationView>& views,
                                                const RegistrationOptions& options,
                                                RegistrationSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("registration options: " + why);
  CheckViews(board, views);
  const Stopwatch watch;
  *summary = RegistrationSummary{};
  auto result = camera.Visit([&](const auto& model) {
    return RegisterWithModel(model, camera, board, base_T_board, views, options, summary);
  });
  summary->time_s = watch.ElapsedSeconds();
  return result;
}

}  // namespace pickplace::calib
