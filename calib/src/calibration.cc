#include "pickplace/calib/calibration.h"

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include "internal/calibration_init.h"
#include "internal/corner_residual.h"
#include "internal/homography.h"
#include "internal/option_checks.h"
#include "internal/robust_solve.h"
#include "pickplace/camera/camera_models.h"
#include "pickplace/core/error.h"
#include "pickplace/core/statistics.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/core/units.h"

namespace pickplace::calib {
namespace {

// Rays this close to the image plane are left out of the pose homography (the plane
// projection x/z blows up).
constexpr double kMinRayZ = 0.1;
// Per-corner error cap when comparing two poses of an image [px].
constexpr double kPoseErrorCapPx = 50.0;
// At most this fraction of the images is dropped per rejection round (at least one).
constexpr double kMaxImageRejectFraction = 0.1;
// Gradient tolerance of each solve (the function and parameter tolerances are options).
constexpr double kGradientTolerance = 1e-12;

struct Observation {
  int image = 0;
  int id = 0;
  Eigen::Vector2d pixel;
  Eigen::Vector2d board_mm;
  bool active = true;
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();  // projection - pixel [px]
  double error_px = 0.0;                               // its norm
};

// One image's pose camera_T_board as one Ceres block: quaternion (x, y, z, w), translation [mm].
struct ImageState {
  std::array<double, 7> pose{0, 0, 0, 1, 0, 0, 0};
  bool active = false;
  Eigen::Map<Eigen::Quaterniond> q() { return Eigen::Map<Eigen::Quaterniond>(pose.data()); }
  Eigen::Map<const Eigen::Quaterniond> q() const {
    return Eigen::Map<const Eigen::Quaterniond>(pose.data());
  }
  Eigen::Map<Eigen::Vector3d> t() { return Eigen::Map<Eigen::Vector3d>(pose.data() + 4); }
  Eigen::Map<const Eigen::Vector3d> t() const {
    return Eigen::Map<const Eigen::Vector3d>(pose.data() + 4);
  }
};

std::vector<int> FixedIndices(camera::CameraModelType type, int num_params,
                              const char* (*param_name)(int), const CalibrationOptions& options) {
  std::vector<std::string> names;
  if (options.fixed_parameters) {
    names = *options.fixed_parameters;
  } else if (type == camera::CameraModelType::kScaramuzza) {
    names = {"c", "d", "e"};  // MATLAB's default: no stretch (EstimateAlignment = false)
  }
  if (options.fix_principal_point) {
    names.push_back("cx");
    names.push_back("cy");
  }
  std::vector<int> indices;
  for (const std::string& name : names) {
    int found = -1;
    for (int i = 0; i < num_params; ++i) {
      if (name == param_name(i)) found = i;
    }
    if (found < 0) {
      std::string valid;
      for (int i = 0; i < num_params; ++i)
        valid += fmt::format("{}{}", i ? ", " : "", param_name(i));
      throw Error(fmt::format("calibration: model {} has no parameter '{}' to fix (it has {})",
                              camera::CameraModelName(type), name, valid));
    }
    if (std::find(indices.begin(), indices.end(), found) == indices.end()) indices.push_back(found);
  }
  std::sort(indices.begin(), indices.end());
  return indices;
}

double TiltDeg(const Eigen::Quaterniond& q) {
  const double c = std::abs((q * Eigen::Vector3d::UnitZ()).z());
  return RadToDeg(std::acos(std::min(1.0, c)));
}

template <typename Model>
class Calibrator {
 public:
  static constexpr int kN = Model::kNumParams;

  Calibrator(const cell::Board& board, int width, int height,
             const std::vector<CalibrationView>& views, const CalibrationOptions& options,
             CalibrationSummary* summary)
      : board_(board),
        width_(width),
        height_(height),
        views_(views),
        options_(options),
        s_(*summary) {}

  std::optional<camera::Camera> Run() {
    const Stopwatch total;
    s_ = CalibrationSummary();
    s_.model = Model::kType;
    for (int i = 0; i < kN; ++i) s_.param_names.emplace_back(Model::ParamName(i));
    fixed_ = FixedIndices(Model::kType, kN, &Model::ParamName, options_);
    CollectObservations();
    if (!EnoughImages("usable")) return Finish(total);

    const Stopwatch init_watch;
    if (!Initialize()) {
      s_.init_time_s = init_watch.ElapsedSeconds();
      return Finish(total);
    }
    s_.init_time_s = init_watch.ElapsedSeconds();
    s_.initial_rms_px = ComputeErrors().first;
    internal::RobustSolver solver(
        Settings(),
        [this](ceres::Problem* problem, ceres::LossFunction* loss) { AddCorners(problem, loss); });
    solver.ScaleBlock(intrinsics_.data(), kN, fixed_);
    spdlog::debug("calibration: initial {} RMS {:.3f} px from {} images",
                  camera::CameraModelName(Model::kType), s_.initial_rms_px, CountActiveImages());

    ReinitializePoses();
    const bool solved = solver.Run(options_.reject_outliers ? options_.max_rejection_rounds : 0,
                                   [this] { return RejectionRound(); });
    s_.solves = static_cast<int>(solver.solves().size());
    s_.iterations = solver.iterations();
    if (!solved) {
      if (!solver.failure().empty()) Fail(CalibrationTermination::kSolverFailed, solver.failure());
      return Finish(total);
    }
    const bool converged = solver.converged();
    const auto [rms, mean] = ComputeErrors();
    s_.rms_px = rms;
    s_.mean_error_px = mean;
    FillImageResults(true);
    s_.solve_time_s = total.ElapsedSeconds();

    if (!CheckTilt()) return Finish(total);
    s_.params = Eigen::Map<const Eigen::VectorXd>(intrinsics_.data(), kN);
    s_.param_sigmas = Eigen::VectorXd::Zero(kN);
    if (options_.estimate_board_warp) {
      s_.board_warp_estimated = true;
      s_.board_warp_mm = Eigen::Vector2d(warp_[0], warp_[1]);
    }
    s_.termination =
        converged ? CalibrationTermination::kConverged : CalibrationTermination::kNoConvergence;
    s_.message = converged ? "converged" : "stopped at the iteration limit";
    if (options_.compute_uncertainty) {
      const Stopwatch unc_watch;
      const bool ok = ComputeUncertainty(solver);
      s_.uncertainty_time_s = unc_watch.ElapsedSeconds();
      if (!ok) return Finish(total);
    }
    Finish(total);
    return camera::Camera(Model(Eigen::Map<const typename Model::Params>(intrinsics_.data())),
                          width_, height_);
  }

 private:
  std::optional<camera::Camera> Finish(const Stopwatch& total) {
    if (s_.solve_time_s == 0.0) s_.solve_time_s = total.ElapsedSeconds();
    if (!s_.ok()) FillImageResults(false);
    return std::nullopt;
  }

  bool Fail(CalibrationTermination t, std::string message) {
    s_.termination = t;
    s_.message = std::move(message);
    return false;
  }

  void CollectObservations() {
    const int n_corners = board_.NumInnerCorners();
    s_.images.resize(views_.size());
    images_.resize(views_.size());
    for (size_t i = 0; i < views_.size(); ++i) {
      const CalibrationView& v = views_[i];
      CalibrationImageResult& r = s_.images[i];
      r.name = v.name;
      r.corners = static_cast<int>(v.corners.size());
      for (const CornerObservation& c : v.corners) {
        if (c.id < 0 || c.id >= n_corners) {
          throw Error(
              fmt::format("calibration: image '{}': corner id {} is outside the board {} "
                          "(0..{})",
                          v.name, c.id, board_.ToString(), n_corners - 1));
        }
        if (!c.pixel.allFinite()) {
          throw Error(fmt::format("calibration: image '{}': corner {} has a non-finite pixel",
                                  v.name, c.id));
        }
      }
      if (r.corners < options_.min_corners_per_image) {
        r.reason =
            fmt::format("{} corners, fewer than {}", r.corners, options_.min_corners_per_image);
        continue;
      }
      images_[i].active = true;
      for (const CornerObservation& c : v.corners) {
        const Eigen::Vector3d p = board_.CornerPoint(c.id);
        obs_.push_back({static_cast<int>(i), c.id, c.pixel, p.head<2>(), true});
      }
    }
  }

  int CountActiveImages() const {
    return static_cast<int>(std::count_if(images_.begin(), images_.end(),
                                          [](const ImageState& s) { return s.active; }));
  }

  bool EnoughImages(const char* what) {
    const int n = CountActiveImages();
    if (n >= options_.min_images) return true;
    return Fail(CalibrationTermination::kTooFewImages,
                fmt::format("{} {} images with at least {} corners, need {}", n, what,
                            options_.min_corners_per_image, options_.min_images));
  }

  bool Initialize() {
    std::vector<internal::InitView> views;
    std::vector<int> index;  // view -> image
    for (size_t i = 0; i < images_.size(); ++i) {
      if (!images_[i].active) continue;
      internal::InitView v;
      for (const Observation& o : obs_) {
        if (o.image != static_cast<int>(i)) continue;
        v.board_mm.push_back(o.board_mm);
        v.pixels.push_back(o.pixel);
      }
      views.push_back(std::move(v));
      index.push_back(static_cast<int>(i));
    }
    std::optional<Eigen::Vector2d> fixed_centre;
    if (options_.fix_principal_point) {
      fixed_centre = Eigen::Vector2d(0.5 * (width_ - 1), 0.5 * (height_ - 1));
    }
    std::string why;
    const std::optional<internal::RadialInit> init =
        internal::InitializeRadial(views, width_, height_, fixed_centre, options_.min_images, &why);
    if (!init) return Fail(CalibrationTermination::kInitFailed, "initialisation: " + why);
    const std::vector<Eigen::VectorXd> candidates =
        internal::InitialModelParams(Model::kType, *init, views);
    // Poses first: the candidates are scored by their median reprojection error under them.
    for (size_t k = 0; k < index.size(); ++k) {
      ImageState& st = images_[index[k]];
      if (!init->camera_T_board[k]) continue;
      st.q() = Eigen::Quaterniond(init->camera_T_board[k]->linear()).normalized();
      st.t() = init->camera_T_board[k]->translation();
    }
    double best = std::numeric_limits<double>::infinity();
    std::string bad;
    for (const Eigen::VectorXd& p : candidates) {
      if (p.size() != kN || !Model::ParamsAreValid(p, &bad)) continue;
      const double score = MedianInitialError(p, *init, index);
      if (score < best) {
        best = score;
        intrinsics_.assign(p.data(), p.data() + kN);
      }
    }
    if (!std::isfinite(best)) {
      return Fail(
          CalibrationTermination::kInitFailed,
          fmt::format("initialisation: no {} parameters fit the initial radial profile{}",
                      camera::CameraModelName(Model::kType), bad.empty() ? "" : " (" + bad + ")"));
    }
    for (size_t k = 0; k < index.size(); ++k) {
      if (init->camera_T_board[k]) continue;
      images_[index[k]].active = false;
      s_.images[index[k]].reason = "no consistent initial pose";
    }
    for (Observation& o : obs_) o.active = images_[o.image].active;
    warp_shape_.centre_mm = 0.5 * Eigen::Vector2d((board_.InnerCols() - 1) * board_.square_mm,
                                                  (board_.InnerRows() - 1) * board_.square_mm);
    warp_shape_.half_extent_mm = warp_shape_.centre_mm.cwiseMax(Eigen::Vector2d::Constant(1.0));
    return EnoughImages("initialised");
  }

  // Median corner error of intrinsics `p` under the initial poses (robust to the few points a
  // poor candidate throws far away).
  double MedianInitialError(const Eigen::VectorXd& p, const internal::RadialInit& init,
                            const std::vector<int>& index) const {
    const Model model(Eigen::Map<const typename Model::Params>(p.data()));
    std::vector<double> errors;
    for (size_t k = 0; k < index.size(); ++k) {
      if (!init.camera_T_board[k]) continue;
      const ImageState& st = images_[index[k]];
      for (const Observation& o : obs_) {
        if (o.image != index[k]) continue;
        Eigen::Vector2d uv = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
        model.Project(st.q() * Eigen::Vector3d(o.board_mm.x(), o.board_mm.y(), 0.0) + st.t(), &uv);
        errors.push_back(uv.allFinite() ? (uv - o.pixel).norm()
                                        : std::numeric_limits<double>::infinity());
      }
    }
    return Median(errors);
  }

  // Per image, a pose from the current intrinsics: the corners' rays (unprojected) against the
  // board by a plane homography, decomposed as Zhang does. Replaces the current pose when it
  // reprojects better: a pose stuck on the wrong side of a sign ambiguity is a local minimum
  // that no joint solve leaves.
  void ReinitializePoses() {
    const Model model(Eigen::Map<const typename Model::Params>(intrinsics_.data()));
    for (size_t i = 0; i < images_.size(); ++i) {
      ImageState& st = images_[i];
      if (!st.active) continue;
      std::vector<Eigen::Vector2d> board, plane;
      std::vector<const Observation*> mine;
      for (const Observation& o : obs_) {
        if (o.image != static_cast<int>(i) || !o.active) continue;
        mine.push_back(&o);
        Eigen::Vector3d ray;
        if (!model.Unproject(o.pixel, &ray) || !(ray.z() > kMinRayZ)) continue;
        board.push_back(o.board_mm);
        plane.push_back(ray.head<2>() / ray.z());
      }
      const std::optional<Eigen::Matrix3d> H = internal::FitHomography(board, plane);
      if (!H) continue;
      Eigen::Matrix3d M = *H;
      const double scale = 0.5 * (M.col(0).norm() + M.col(1).norm());
      if (!(scale > 0.0)) continue;
      M /= scale;
      if (M(2, 2) < 0.0) M = -M;  // the board's origin in front of the camera
      Eigen::Matrix3d R;
      R.col(0) = M.col(0);
      R.col(1) = M.col(1);
      R.col(2) = M.col(0).cross(M.col(1));
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      R = svd.matrixU() * svd.matrixV().transpose();
      if (R.determinant() < 0.0) continue;
      auto error = [&](const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
        double sum = 0.0;
        for (const Observation* o : mine) {
          Eigen::Vector2d uv = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
          model.Project(q * Eigen::Vector3d(o->board_mm.x(), o->board_mm.y(), 0.0) + t, &uv);
          sum +=
              uv.allFinite() ? std::min((uv - o->pixel).norm(), kPoseErrorCapPx) : kPoseErrorCapPx;
        }
        return sum;
      };
      const Eigen::Quaterniond q_new(R);
      const Eigen::Vector3d t_new = M.col(2);
      if (error(q_new, t_new) < error(Eigen::Quaterniond(st.q()), st.t())) {
        st.q() = q_new.normalized();
        st.t() = t_new;
      }
    }
  }

  internal::SolveSettings Settings() const {
    internal::SolveSettings settings = internal::SettingsFrom(
        "calibration", options_, options_.robust_loss_scale_px, kGradientTolerance);
    settings.linear_solver = ceres::DENSE_SCHUR;  // Ceres eliminates the poses first
    settings.num_threads = options_.num_threads;
    return settings;
  }

  // The active corners' residuals: intrinsics, the image's pose and, when estimated, the warp.
  void AddCorners(ceres::Problem* problem, ceres::LossFunction* loss) {
    const internal::WarpShape* warp = options_.estimate_board_warp ? &warp_shape_ : nullptr;
    for (const Observation& o : obs_) {
      if (!o.active) continue;
      ImageState& st = images_[o.image];
      ceres::CostFunction* cost =
          internal::CornerResidual<Model>::Create(o.pixel, o.board_mm, warp);
      if (warp != nullptr) {
        problem->AddResidualBlock(cost, loss, intrinsics_.data(), st.pose.data(), warp_.data());
      } else {
        problem->AddResidualBlock(cost, loss, intrinsics_.data(), st.pose.data());
      }
    }
    for (ImageState& st : images_) {
      if (st.active) problem->SetManifold(st.pose.data(), &pose_manifold_);
    }
  }

  // Errors of every observation (also inactive ones, against their image's last pose); returns
  // RMS and mean over the active ones.
  std::pair<double, double> ComputeErrors() {
    const Model model(Eigen::Map<const typename Model::Params>(intrinsics_.data()));
    double sum2 = 0.0, sum = 0.0;
    int n = 0;
    for (Observation& o : obs_) {
      const ImageState& st = images_[o.image];
      Eigen::Vector3d p(o.board_mm.x(), o.board_mm.y(), 0.0);
      if (options_.estimate_board_warp) {
        const Eigen::Vector2d b = warp_shape_.Basis(o.board_mm);
        p.z() = warp_[0] * b.x() + warp_[1] * b.y();
      }
      Eigen::Vector2d uv = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
      model.Project(st.q() * p + st.t(), &uv);
      o.residual = uv - o.pixel;
      o.error_px = uv.allFinite() ? o.residual.norm() : std::numeric_limits<double>::infinity();
      if (!o.active) continue;
      sum2 += o.error_px * o.error_px;
      sum += o.error_px;
      ++n;
    }
    return {std::sqrt(sum2 / std::max(n, 1)), sum / std::max(n, 1)};
  }

  // After a robust solve: the errors, then one round of rejection.
  internal::RobustSolver::Round RejectionRound() {
    using Round = internal::RobustSolver::Round;
    ComputeErrors();
    if (!RejectOutliers()) return Round::kUnchanged;
    return EnoughImages("left after outlier rejection") ? Round::kChanged : Round::kStop;
  }

  // One round of rejection on the current errors; true when something was dropped.
  bool RejectOutliers() {
    bool dropped = false;
    // Images first: a wrongly labelled image would otherwise lose its corners one by one.
    std::vector<double> sum(images_.size(), 0.0);
    std::vector<int> count(images_.size(), 0);
    for (const Observation& o : obs_) {
      if (!o.active) continue;
      sum[o.image] += o.error_px;
      ++count[o.image];
    }
    // Worst first, and only a few per round: when many images look bad the solution is still
    // settling (or the model is wrong), not the images.
    std::vector<std::pair<double, int>> bad_images;
    int active_images = 0;
    for (size_t i = 0; i < images_.size(); ++i) {
      if (!images_[i].active || count[i] == 0) continue;
      ++active_images;
      const double mean = sum[i] / count[i];
      if (mean > options_.max_image_mean_error_px)
        bad_images.emplace_back(mean, static_cast<int>(i));
    }
    std::sort(bad_images.rbegin(), bad_images.rend());
    const int max_drop = std::max(1, static_cast<int>(kMaxImageRejectFraction * active_images));
    for (int k = 0; k < std::min<int>(max_drop, static_cast<int>(bad_images.size())); ++k) {
      const auto [mean, i] = bad_images[k];
      images_[i].active = false;
      s_.images[i].reason =
          fmt::format("mean error {:.3f} px > {:.3f} px", mean, options_.max_image_mean_error_px);
      spdlog::info("calibration: dropping image '{}': {}", s_.images[i].name, s_.images[i].reason);
      dropped = true;
    }
    for (Observation& o : obs_) o.active = o.active && images_[o.image].active;
    // Corners beyond k sigma.
    std::vector<Eigen::Vector2d> residuals;
    for (const Observation& o : obs_) {
      if (o.active) residuals.push_back(o.residual);
    }
    const internal::OutlierTest test(residuals, options_.outlier_k_sigma,
                                     internal::kMinCornerOutlierPx);
    for (Observation& o : obs_) {
      if (!o.active) continue;
      std::optional<std::string> reason = test.Reason(o.residual);
      if (!reason) continue;
      o.active = false;
      ++s_.corners_rejected;
      s_.dropped_corners.push_back({o.image, o.id, o.pixel, o.error_px, std::move(*reason)});
      dropped = true;
    }
    // Images left with too few corners.
    std::fill(count.begin(), count.end(), 0);
    for (const Observation& o : obs_) count[o.image] += o.active ? 1 : 0;
    for (size_t i = 0; i < images_.size(); ++i) {
      if (images_[i].active && count[i] < options_.min_corners_per_image) {
        images_[i].active = false;
        s_.images[i].reason = fmt::format("only {} corners left after outlier rejection", count[i]);
        for (Observation& o : obs_) o.active = o.active && o.image != static_cast<int>(i);
        dropped = true;
      }
    }
    return dropped;
  }

  void FillImageResults(bool success) {
    s_.images_used = s_.images_rejected = s_.corners_used = 0;
    for (size_t i = 0; i < s_.images.size(); ++i) {
      CalibrationImageResult& r = s_.images[i];
      const ImageState& st = images_.empty() ? ImageState() : images_[i];
      r.used = st.active && success;
      r.corners_used = 0;
      double sum = 0.0, mx = 0.0;
      int n = 0;
      for (const Observation& o : obs_) {
        if (o.image != static_cast<int>(i)) continue;
        if (st.active && !o.active) continue;  // dropped corners do not count for used images
        sum += o.error_px;
        mx = std::max(mx, o.error_px);
        ++n;
        if (o.active) ++r.corners_used;
      }
      r.mean_error_px = n > 0 ? sum / n : 0.0;
      r.max_error_px = mx;
      if (st.active) {
        r.camera_T_board = Eigen::Isometry3d::Identity();
        r.camera_T_board.linear() = st.q().normalized().toRotationMatrix();
        r.camera_T_board.translation() = st.t();
        r.tilt_deg = TiltDeg(st.q().normalized());
      }
      if (r.used) {
        ++s_.images_used;
        s_.corners_used += r.corners_used;
      } else {
        ++s_.images_rejected;
      }
    }
  }

  bool CheckTilt() {
    double max_tilt = 0.0;
    for (const ImageState& st : images_) {
      if (st.active) max_tilt = std::max(max_tilt, TiltDeg(st.q().normalized()));
    }
    if (max_tilt >= options_.min_board_tilt_deg) return true;
    return Fail(CalibrationTermination::kDegenerate,
                fmt::format("degenerate views: every board is within {:.1f} deg of parallel to the "
                            "image (largest tilt {:.2f} deg); the focal length is not observable. "
                            "Tilt the board in some images.",
                            options_.min_board_tilt_deg, max_tilt));
  }

  bool ComputeUncertainty(const internal::RobustSolver& solver);

  const cell::Board& board_;
  const int width_, height_;
  const std::vector<CalibrationView>& views_;
  const CalibrationOptions& options_;
  CalibrationSummary& s_;

  std::vector<int> fixed_;
  std::vector<Observation> obs_;
  std::vector<ImageState> images_;
  std::vector<double> intrinsics_;  // the model's parameters
  std::array<double, 2> warp_{0.0, 0.0};
  internal::WarpShape warp_shape_;
  ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>
      pose_manifold_;
};

template <typename Model>
bool Calibrator<Model>::ComputeUncertainty(const internal::RobustSolver& solver) {
  // The intrinsics (and warp) block covariance; the poses are marginalised by Ceres.
  std::vector<const double*> blocks = {intrinsics_.data()};
  if (options_.estimate_board_warp) blocks.push_back(warp_.data());
  const std::unique_ptr<ceres::Covariance> covariance = solver.Covariance(blocks, ceres::SPARSE_QR);
  if (covariance == nullptr) {
    return Fail(CalibrationTermination::kDegenerate,
                "degenerate views: the parameter covariance is singular, the images do not "
                "determine the model (boards all parallel to the image, or too few views?)");
  }
  // In the model's parameters (fixed ones have zero variance), scaled by the residual variance.
  const int n_warp = options_.estimate_board_warp ? 2 : 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cov(kN + n_warp,
                                                                             kN + n_warp);
  covariance->GetCovarianceMatrix(blocks, cov.data());
  const double sigma2 = solver.ResidualVariance();
  s_.residual_sigma_px = std::sqrt(sigma2);
  cov *= sigma2;
  s_.param_covariance = cov.topLeftCorner(kN, kN);
  s_.param_sigmas = s_.param_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (n_warp > 0) {
    s_.board_warp_sigma_mm = cov.diagonal().tail<2>().cwiseMax(0.0).cwiseSqrt();
  }
  const double focal_rel = s_.param_sigmas(0) / std::abs(intrinsics_[0]);
  if (!(focal_rel <= options_.max_focal_relative_sigma)) {
    return Fail(
        CalibrationTermination::kDegenerate,
        fmt::format("degenerate views: the focal length {} = {:.2f} is uncertain by {:.1f}% "
                    "(limit {:.1f}%); add tilted views covering the image",
                    Model::ParamName(0), intrinsics_[0], 100.0 * focal_rel,
                    100.0 * options_.max_focal_relative_sigma));
  }

  // The projection uncertainty over the image, up to the rotation fitted over the board region.
  const int cols = options_.uncertainty_grid_cols;
  const int rows = options_.uncertainty_grid_rows;
  const double cell_w = static_cast<double>(width_) / cols;
  const double cell_h = static_cast<double>(height_) / rows;
  std::vector<char> board_region(cols * rows, 0);
  for (const Observation& o : obs_) {
    if (!o.active) continue;
    const int cx = std::clamp(static_cast<int>((o.pixel.x() + 0.5) / cell_w), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>((o.pixel.y() + 0.5) / cell_h), 0, rows - 1);
    board_region[cy * cols + cx] = 1;
  }
  const Model model(Eigen::Map<const typename Model::Params>(intrinsics_.data()));
  s_.uncertainty = ComputeProjectionUncertainty(camera::Camera(model, width_, height_),
                                                s_.param_covariance, cols, rows, board_region);
  return true;
}

}  // namespace

ProjectionUncertainty ComputeProjectionUncertainty(const camera::Camera& camera,
                                                   const Eigen::MatrixXd& param_covariance,
                                                   int cols, int rows,
                                                   const std::vector<char>& rotation_region) {
  const int n = camera.num_params();
  if (param_covariance.rows() != n || param_covariance.cols() != n) {
    throw Error(
        fmt::format("projection uncertainty: {} camera has {} parameters, the covariance "
                    "is {}x{}",
                    camera.model_name(), n, param_covariance.rows(), param_covariance.cols()));
  }
  if (cols < 1 || rows < 1 || static_cast<int>(rotation_region.size()) != cols * rows) {
    throw Error(fmt::format("projection uncertainty: {}x{} grid with a region of {} cells", cols,
                            rows, rotation_region.size()));
  }
  // A parameter change d moves grid pixel k by J_k d; the best rotation w over the region (the
  // freedom every comparison of two calibrations fits away: the boards fix the camera frame only
  // up to it) takes out K_k w, and what remains, M_k d, has the covariance M_k Cov M_k^T. For a
  // central camera it holds for points at any distance.
  ProjectionUncertainty u;
  u.cols = cols;
  u.rows = rows;
  u.in_board_region = rotation_region;
  const int n_grid = cols * rows;
  const double cell_w = static_cast<double>(camera.width()) / cols;
  const double cell_h = static_cast<double>(camera.height()) / rows;
  std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic>> J(n_grid);
  std::vector<Eigen::Matrix<double, 2, 3>> K(n_grid);
  std::vector<char> valid(n_grid, 0);
  Eigen::Matrix3d KtK = Eigen::Matrix3d::Zero();
  Eigen::MatrixXd KtJ = Eigen::MatrixXd::Zero(3, n);
  camera.Visit([&](const auto& model) {
    using Model = std::decay_t<decltype(model)>;
    for (int k = 0; k < n_grid; ++k) {
      const Eigen::Vector2d q(((k % cols) + 0.5) * cell_w - 0.5, ((k / cols) + 0.5) * cell_h - 0.5);
      u.pixels.push_back(q);
      Eigen::Vector3d ray;
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J_p;
      Eigen::Matrix<double, 2, Model::kNumParams> J_params;
      if (!model.Unproject(q, &ray) || !model.Project(ray, &uv, &J_p, &J_params) ||
          !J_params.allFinite() || !J_p.allFinite()) {
        continue;
      }
      valid[k] = 1;
      J[k] = J_params;
      Eigen::Matrix3d r_cross;
      r_cross << 0, -ray.z(), ray.y(), ray.z(), 0, -ray.x(), -ray.y(), ray.x(), 0;
      K[k] = -J_p * r_cross;  // d pixel / d (small rotation of the ray)
      if (rotation_region[k]) {
        KtK += K[k].transpose() * K[k];
        KtJ += K[k].transpose() * J[k];
      }
    }
  });
  const Eigen::MatrixXd rotation_fit = KtK.ldlt().solve(KtJ);  // w = -rotation_fit d
  std::vector<double> valid_sigmas;
  for (int k = 0; k < n_grid; ++k) {
    if (!valid[k]) {
      u.sigma_px.push_back(std::numeric_limits<double>::quiet_NaN());
      u.covariance_px2.push_back(
          Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN()));
      continue;
    }
    const Eigen::Matrix<double, 2, Eigen::Dynamic> M = J[k] - K[k] * rotation_fit;
    const Eigen::Matrix2d C = M * param_covariance * M.transpose();
    u.covariance_px2.push_back(C);
    const double sigma = LargestSigma(C);
    u.sigma_px.push_back(sigma);
    valid_sigmas.push_back(sigma);
    u.max_sigma_px = std::max(u.max_sigma_px, sigma);
    if (rotation_region[k])
      u.max_sigma_board_region_px = std::max(u.max_sigma_board_region_px, sigma);
  }
  u.median_sigma_px = valid_sigmas.empty() ? 0.0 : Median(std::move(valid_sigmas));
  return u;
}

double LargestSigma(const Eigen::Matrix2d& covariance) {
  return std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance).eigenvalues()(1)));
}

std::string_view RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "unknown";
}

std::string_view CalibrationTerminationName(CalibrationTermination t) {
  switch (t) {
    case CalibrationTermination::kConverged:
      return "converged";
    case CalibrationTermination::kNoConvergence:
      return "no_convergence";
    case CalibrationTermination::kTooFewImages:
      return "too_few_images";
    case CalibrationTermination::kDegenerate:
      return "degenerate";
    case CalibrationTermination::kInitFailed:
      return "init_failed";
    case CalibrationTermination::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

bool CalibrationOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.Positive("robust_loss_scale_px", robust_loss_scale_px) &&
         check.Greater("outlier_k_sigma", outlier_k_sigma, 1.0) &&
         check.Positive("max_image_mean_error_px", max_image_mean_error_px) &&
         check.AtLeast("max_rejection_rounds", max_rejection_rounds, 0) &&
         check.AtLeast("min_corners_per_image", min_corners_per_image, 4) &&
         check.AtLeast("min_images", min_images, 1) &&
         check.Require(min_board_tilt_deg >= 0.0 && min_board_tilt_deg < 90.0, "min_board_tilt_deg",
                       min_board_tilt_deg, "in [0, 90)") &&
         check.Positive("max_focal_relative_sigma", max_focal_relative_sigma) &&
         check.Solve(max_iterations, function_tolerance, parameter_tolerance) &&
         check.AtLeast("num_threads", num_threads, 1) &&
         check.AtLeast("uncertainty_grid_cols", uncertainty_grid_cols, 2) &&
         check.AtLeast("uncertainty_grid_rows", uncertainty_grid_rows, 2);
}

std::string CalibrationSummary::BriefReport() const {
  std::string s = fmt::format("{}: {}", camera::CameraModelName(model),
                              CalibrationTerminationName(termination));
  if (!ok()) return s + ": " + message;
  s += fmt::format(
      ", {} images ({} rejected), {} corners ({} rejected), RMS {:.4f} px, mean {:.4f} px",
      images_used, images_rejected, corners_used, corners_rejected, rms_px, mean_error_px);
  s += fmt::format(", {} solves / {} iterations, {:.3f} s", solves, iterations, solve_time_s);
  if (uncertainty) {
    s += fmt::format(", projection sigma median {:.3f} px, max {:.3f} px (board region {:.3f} px)",
                     uncertainty->median_sigma_px, uncertainty->max_sigma_px,
                     uncertainty->max_sigma_board_region_px);
  }
  return s;
}

std::optional<camera::Camera> Calibrate(const cell::Board& board, int width_px, int height_px,
                                        const std::vector<CalibrationView>& views,
                                        const CalibrationOptions& options,
                                        CalibrationSummary* summary) {
  board.Validate("calibration");
  if (width_px <= 0 || height_px <= 0) {
    throw Error(
        fmt::format("calibration: image size must be positive, got {}x{}", width_px, height_px));
  }
  std::string why;
  if (!options.IsValid(&why)) throw Error("calibration options: " + why);
  CalibrationSummary local;
  CalibrationSummary* s = summary != nullptr ? summary : &local;
  std::optional<camera::Camera> result;
  bool dispatched = false;
  camera::CameraModels::ForEach<double>([&]<typename Model>() {
    if (Model::kType != options.model || dispatched) return;
    dispatched = true;
    result = Calibrator<Model>(board, width_px, height_px, views, options, s).Run();
  });
  return result;
}

}  // namespace pickplace::calib
