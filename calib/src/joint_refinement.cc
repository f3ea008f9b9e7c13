#include "pickplace/calib/joint_refinement.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "internal/corner_residual.h"
#include "internal/option_checks.h"
#include "internal/pose_math.h"
#include "internal/robust_solve.h"
#include "pickplace/calib/localization.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::calib {
namespace {

using PoseManifold =
    ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

// Gradient tolerance of each solve (the function and parameter tolerances are options).
constexpr double kGradientTolerance = 1e-14;
// Spline segments of the radial correction beyond the farthest observation, where it falls to
// zero (radial_correction.h): two keep the last data radius clear of the fall, whose first
// segment can only reach 1/6 of a coefficient.
constexpr int kTaperSegments = 2;

std::array<double, 7> PoseBlock(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  return {
      q.x(), q.y(), q.z(), q.w(), T.translation().x(), T.translation().y(), T.translation().z()};
}
Eigen::Isometry3d PoseFromBlock(const std::array<double, 7>& b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(b[3], b[0], b[1], b[2]).normalized().toRotationMatrix();
  T.translation() << b[4], b[5], b[6];
  return T;
}

// One observed pixel of a known point: through camera_T_base (and base_T_board for board-frame
// points), the model and the radial correction, plus a fixed offset (a ball's silhouette offset),
// whitened by sigma. Blocks: intrinsics (kN), camera_T_base (7), [radial (n)], [base_T_board
// (7)]. Analytic derivatives, as CornerResidual's (the correction is not templated for Jets).
template <typename Model>
class ObservationResidual final : public ceres::CostFunction {
 public:
  static constexpr int kN = Model::kNumParams;

  // `offset` and `correction_shape` outlive the residual; num_radial 0: no correction block.
  static ceres::CostFunction* Create(const Eigen::Vector2d& observed, const Eigen::Vector3d& point,
                                     bool in_board_frame, const Eigen::Vector2d* offset,
                                     double sigma_px,
                                     const camera::RadialCorrection* correction_shape,
                                     int num_radial) {
    return new ObservationResidual(observed, point, in_board_frame, offset, sigma_px,
                                   correction_shape, num_radial);
  }

  ObservationResidual(const Eigen::Vector2d& observed, const Eigen::Vector3d& point,
                      bool in_board_frame, const Eigen::Vector2d* offset, double sigma_px,
                      const camera::RadialCorrection* correction_shape, int num_radial)
      : observed_(observed),
        point_(point),
        in_board_(in_board_frame),
        offset_(offset),
        inv_sigma_(1.0 / sigma_px),
        shape_(correction_shape),
        num_radial_(num_radial) {
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(kN);
    mutable_parameter_block_sizes()->push_back(7);
    if (num_radial_ > 0) mutable_parameter_block_sizes()->push_back(num_radial_);
    if (in_board_) mutable_parameter_block_sizes()->push_back(7);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Model model{Eigen::Map<const typename Model::Params>(parameters[0])};
    const Eigen::Map<const Eigen::Quaterniond> q_cb(parameters[1]);
    const Eigen::Map<const Eigen::Vector3d> t_cb(parameters[1] + 4);
    const int board_block = num_radial_ > 0 ? 3 : 2;
    Eigen::Vector3d p_base = point_;
    Eigen::Quaterniond q_bb = Eigen::Quaterniond::Identity();
    if (in_board_) {
      q_bb = Eigen::Map<const Eigen::Quaterniond>(parameters[board_block]);
      p_base = q_bb * point_ + Eigen::Map<const Eigen::Vector3d>(parameters[board_block] + 4);
    }
    const Eigen::Vector3d p_camera = q_cb * p_base + t_cb;
    Eigen::Vector2d model_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    Eigen::Matrix<double, 2, 3> J_p;
    Eigen::Matrix<double, 2, kN> J_params;
    const bool want = jacobians != nullptr;
    model.Project(p_camera, &model_px, want ? &J_p : nullptr, want ? &J_params : nullptr);
    if (!model_px.allFinite()) return false;
    camera::RadialCorrection correction;  // the current coefficients on the fixed shape
    if (num_radial_ > 0) {
      correction = camera::RadialCorrection(
          shape_->centre_px(), shape_->max_radius_px(),
          Eigen::Map<const Eigen::VectorXd>(parameters[2], num_radial_), "joint refinement");
    }
    Eigen::Matrix2d J_c;
    const Eigen::Vector2d uv = correction.Apply(model_px, want ? &J_c : nullptr);
    const Eigen::Vector2d offset = offset_ != nullptr ? *offset_ : Eigen::Vector2d::Zero();
    Eigen::Map<Eigen::Vector2d> r(residuals);
    r = (uv + offset - observed_) * inv_sigma_;
    if (!want) return true;
    const Eigen::Matrix<double, 2, 3> J_uv_p = inv_sigma_ * J_c * J_p;
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, kN, Eigen::RowMajor>> J(jacobians[0]);
      J = inv_sigma_ * J_c * J_params;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[1]);
      J.leftCols<4>() =
          J_uv_p * internal::RotatedPointQuaternionJacobian(Eigen::Quaterniond(q_cb), p_base);
      J.rightCols<3>() = J_uv_p;
    }
    if (num_radial_ > 0 && jacobians[2] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[2], 2,
                                                                              num_radial_);
      J.setZero();
      int first = -1;
      Eigen::Matrix<double, 2, 4> J4;
      correction.CoefficientJacobian(model_px, &first, &J4);
      for (int k = 0; k < 4 && first >= 0 && first + k < num_radial_; ++k)
        J.col(first + k) = inv_sigma_ * J4.col(k);
    }
    if (in_board_ && jacobians[board_block] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[board_block]);
      const Eigen::Matrix<double, 2, 3> J_base = J_uv_p * q_cb.toRotationMatrix();
      J.leftCols<4>() = J_base * internal::RotatedPointQuaternionJacobian(q_bb, point_);
      J.rightCols<3>() = J_base;
    }
    return J_params.allFinite();
  }

 private:
  Eigen::Vector2d observed_;
  Eigen::Vector3d point_;
  bool in_board_;
  const Eigen::Vector2d* offset_;
  double inv_sigma_;
  const camera::RadialCorrection* shape_;
  int num_radial_;
};

struct Observation {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  bool in_board = true;
  bool is_ball = false;
  double radius_mm = 0.0;
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // silhouette offset (balls)
};

template <typename Model>
class JointRefiner {
 public:
  static constexpr int kN = Model::kNumParams;

  JointRefiner(const cell::WorkCell& cell, const JointRefinementData& data,
               const JointRefinementOptions& options, JointRefinementSummary* summary)
      : cell_(cell),
        data_(data),
        options_(options),
        s_(summary),
        solver_(
            internal::SettingsFrom("joint refinement", options, options.robust_loss_scale,
                                   kGradientTolerance),
            [this](ceres::Problem* problem, ceres::LossFunction* loss) {
              AddObservations(problem, loss);
            },
            [this](ceres::Problem* problem) { AddPriors(problem); }) {
    for (int i = 0; i < kN; ++i) intrinsics0_[i] = cell.camera.params()[i];
    camera_T_base_ = PoseBlock(cell.base_T_camera.inverse());
    base_T_board_ = PoseBlock(cell.base_T_board);
    const camera::Camera& cam = cell.camera;
    if (options.estimate_radial_correction) {
      const Eigen::Vector2d centre =
          cell.radial_correction.empty()
              ? Eigen::Vector2d(0.5 * (cam.width() - 1), 0.5 * (cam.height() - 1))
              : cell.radial_correction.centre_px();
      double R = options.radial_max_radius_px;
      if (R == 0.0) {
        // Just beyond the farthest observation, so the spline's fall to zero (its last
        // kTaperSegments segments) happens where there is no data: the correction is what the
        // observations say up to their radius and the bare model beyond.
        double r_data = 0.0;
        for (const CalibrationView& v : data.board_views)
          for (const CornerObservation& c : v.corners)
            r_data = std::max(r_data, (c.pixel - centre).norm());
        for (const BallObservation& b : data.balls)
          r_data = std::max(r_data, (b.pixel - centre).norm());
        const int n = options.radial_coefficients;
        R = r_data * n / std::max(1, n - kTaperSegments);
      }
      const bool reuse = !cell.radial_correction.empty() &&
                         cell.radial_correction.num_coefficients() == options.radial_coefficients &&
                         cell.radial_correction.max_radius_px() == R;
      shape_ = reuse ? cell.radial_correction
                     : camera::RadialCorrection::Zero(centre, R, options.radial_coefficients);
    } else {
      shape_ = cell.radial_correction;
    }
    radial_.assign(shape_.coefficients_px().data(),
                   shape_.coefficients_px().data() + shape_.num_coefficients());
    for (const CalibrationView& v : data.board_views) {
      for (const CornerObservation& c : v.corners)
        obs_.push_back(
            {c.pixel, cell.board.CornerPoint(c.id), true, false, 0.0, Eigen::Vector2d::Zero()});
    }
    for (const BallObservation& b : data.balls) {
      obs_.push_back({b.pixel, b.position_mm, b.frame == PointFrame::kBoard, true, b.radius_mm,
                      Eigen::Vector2d::Zero()});
    }
    fixed_ = FixedIntrinsics();
    intrinsics_free_ = options.refine_intrinsics && static_cast<int>(fixed_.size()) < kN;
    if (intrinsics_free_) solver_.ScaleBlock(intrinsics0_.data(), kN, fixed_);
  }

  std::optional<cell::WorkCell> Run() {
    int n_corners = 0, n_balls = 0, n_base = 0;
    for (const Observation& o : obs_) {
      (o.is_ball ? n_balls : n_corners) += 1;
      if (!o.in_board) ++n_base;
    }
    s_->corners = n_corners;
    s_->balls = n_balls;
    if (n_corners + n_balls < 4) {
      return Fail(
          JointRefinementTermination::kTooFewObservations,
          fmt::format("{} corners and {} balls: too few to fix the camera", n_corners, n_balls));
    }
    if (options_.refine_base_T_board && n_base == 0) {
      return Fail(JointRefinementTermination::kTooFewObservations,
                  "refining base_T_board needs balls at base-frame positions (the gripper): with "
                  "board-frame observations only, base_T_board and base_T_camera trade off");
    }
    UpdateOffsets();
    s_->initial_corner_rms_px = Rms(false);
    s_->initial_ball_rms_px = Rms(true);
    // Each round re-evaluates the silhouette offsets (before each solve); the last solve uses the
    // plain squared loss, for the covariance.
    const bool solved = solver_.Run(
        options_.silhouette_updates - 1, [] { return internal::RobustSolver::Round::kChanged; },
        [this] {
          if (!CorrectionIsInvertible()) return false;
          UpdateOffsets();
          return true;
        });
    s_->solves = static_cast<int>(solver_.solves().size());
    s_->iterations = solver_.iterations();
    for (const internal::SolveRecord& r : solver_.solves()) {
      s_->solve_costs.push_back({r.robust, r.initial_cost, r.final_cost, r.iterations});
    }
    if (!solved) {
      if (!solver_.failure().empty())
        return Fail(JointRefinementTermination::kSolverFailed, solver_.failure());
      return std::nullopt;
    }
    if (!CorrectionIsInvertible()) return std::nullopt;
    const bool converged = solver_.converged();
    s_->corner_rms_px = Rms(false);
    s_->ball_rms_px = Rms(true);
    if (options_.compute_covariance && !ComputeCovariance()) return std::nullopt;
    s_->termination = converged ? JointRefinementTermination::kConverged
                                : JointRefinementTermination::kNoConvergence;
    s_->message =
        fmt::format("{} corners (rms {:.3f} px), {} balls (rms {:.3f} -> {:.3f} px)", n_corners,
                    s_->corner_rms_px, n_balls, s_->initial_ball_rms_px, s_->ball_rms_px);
    return Result();
  }

 private:
  std::optional<cell::WorkCell> Fail(JointRefinementTermination t, std::string message) {
    s_->termination = t;
    s_->message = std::move(message);
    return std::nullopt;
  }

  cell::WorkCell Result() const {
    cell::WorkCell out = cell_;
    Eigen::VectorXd p(kN);
    for (int i = 0; i < kN; ++i) p[i] = intrinsics0_[i];
    out.camera =
        camera::Camera(cell_.camera.type(), cell_.camera.width(), cell_.camera.height(), p);
    out.base_T_camera = PoseFromBlock(camera_T_base_).inverse();
    out.base_T_board = PoseFromBlock(base_T_board_);
    out.radial_correction = shape_.empty()
                                ? camera::RadialCorrection()
                                : camera::RadialCorrection::Unchecked(
                                      shape_.centre_px(), shape_.max_radius_px(),
                                      Eigen::Map<const Eigen::VectorXd>(
                                          radial_.data(), static_cast<int>(radial_.size())));
    return out;
  }

  // The current cell state as a camera for silhouette predictions.
  CorrectedCamera CurrentCamera() const {
    const cell::WorkCell now = Result();
    return CorrectedCamera(now.camera, now.radial_correction);
  }

  void UpdateOffsets() {
    const CorrectedCamera camera = CurrentCamera();
    const Eigen::Isometry3d camera_T_base = PoseFromBlock(camera_T_base_);
    const Eigen::Isometry3d base_T_board = PoseFromBlock(base_T_board_);
    for (Observation& o : obs_) {
      if (!o.is_ball) continue;
      const Eigen::Vector3d p_camera =
          camera_T_base * (o.in_board ? base_T_board * o.point : o.point);
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      if (camera.SilhouetteCentroid(p_camera, o.radius_mm, options_.silhouette_points, &centroid) &&
          camera.Project(p_camera, &centre)) {
        o.offset = centroid - centre;
      }
    }
  }

  double Rms(bool balls) const {
    const CorrectedCamera camera = CurrentCamera();
    const Eigen::Isometry3d camera_T_base = PoseFromBlock(camera_T_base_);
    const Eigen::Isometry3d base_T_board = PoseFromBlock(base_T_board_);
    double sum = 0.0;
    int n = 0;
    for (const Observation& o : obs_) {
      if (o.is_ball != balls) continue;
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      camera.Project(camera_T_base * (o.in_board ? base_T_board * o.point : o.point), &uv);
      sum += (uv + o.offset - o.pixel).squaredNorm();
      ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  }

  // The intrinsics held fixed: those without variance in the prior, else by name.
  std::vector<int> FixedIntrinsics() const {
    std::vector<int> fixed;
    for (int i = 0; i < kN; ++i) {
      const bool no_variance =
          data_.intrinsics_covariance && !((*data_.intrinsics_covariance)(i, i) > 0.0);
      const bool named =
          !data_.intrinsics_covariance &&
          std::find(options_.fixed_parameters.begin(), options_.fixed_parameters.end(),
                    cell_.camera.ParamName(i)) != options_.fixed_parameters.end();
      if (no_variance || named) fixed.push_back(i);
    }
    return fixed;
  }

  void AddObservations(ceres::Problem* problem, ceres::LossFunction* loss) {
    const int n_radial = static_cast<int>(radial_.size());
    for (const Observation& o : obs_) {
      ceres::CostFunction* cost = ObservationResidual<Model>::Create(
          o.pixel, o.point, o.in_board, o.is_ball ? &o.offset : nullptr,
          o.is_ball ? options_.ball_sigma_px : options_.corner_sigma_px, &shape_, n_radial);
      std::vector<double*> blocks = {intrinsics0_.data(), camera_T_base_.data()};
      if (n_radial > 0) blocks.push_back(radial_.data());
      if (o.in_board) blocks.push_back(base_T_board_.data());
      problem->AddResidualBlock(cost, loss, blocks);
    }
    problem->SetManifold(camera_T_base_.data(), &pose_manifold_);
    if (problem->HasParameterBlock(base_T_board_.data())) {
      problem->SetManifold(base_T_board_.data(), &pose_manifold_);
      if (!options_.refine_base_T_board) problem->SetParameterBlockConstant(base_T_board_.data());
    }
    if (n_radial > 0 && !options_.estimate_radial_correction) {
      problem->SetParameterBlockConstant(radial_.data());
    }
    if (!intrinsics_free_) problem->SetParameterBlockConstant(intrinsics0_.data());
  }

  // The correction's regularisation and the intrinsics' prior from the calibration.
  void AddPriors(ceres::Problem* problem) {
    const int n_radial = static_cast<int>(radial_.size());
    if (n_radial > 0 && options_.estimate_radial_correction) {
      // A zero prior per coefficient, then the second differences.
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n_radial - 2, n_radial);
      for (int i = 0; i < n_radial; ++i) A(i, i) = 1.0 / options_.radial_zero_sigma_px;
      for (int i = 1; i + 1 < n_radial; ++i) {
        const double w = 1.0 / options_.radial_smoothness_sigma_px;
        A(n_radial + i - 1, i - 1) = w;
        A(n_radial + i - 1, i) = -2.0 * w;
        A(n_radial + i - 1, i + 1) = w;
      }
      problem->AddResidualBlock(new ceres::NormalPrior(A, Eigen::VectorXd::Zero(n_radial)), nullptr,
                                radial_.data());
    }
    if (!intrinsics_free_ || !data_.intrinsics_covariance) return;
    // r = L^-1 (x - x0) on the free parameters with C_free = L L^T, factored in the solver's
    // scaled units (where C is well conditioned) and mapped back to the parameters.
    const std::vector<double>& scale = solver_.Scale(intrinsics0_.data());
    std::vector<int> free;
    for (int i = 0; i < kN; ++i)
      if (std::find(fixed_.begin(), fixed_.end(), i) == fixed_.end()) free.push_back(i);
    const int m = static_cast<int>(free.size());
    Eigen::MatrixXd C(m, m);
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b)
        C(a, b) =
            (*data_.intrinsics_covariance)(free[a], free[b]) / (scale[free[a]] * scale[free[b]]);
    const Eigen::MatrixXd Linv =
        Eigen::LLT<Eigen::MatrixXd>(C).matrixL().solve(Eigen::MatrixXd::Identity(m, m));
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, kN);
    for (int a = 0; a < m; ++a) A.col(free[a]) = Linv.col(a) / scale[free[a]];
    problem->AddResidualBlock(new ceres::NormalPrior(A, cell_.camera.params()), nullptr,
                              intrinsics0_.data());
  }

  // Keeps the correction invertible; a fold means the data asked for something unphysical.
  bool CorrectionIsInvertible() {
    std::string why;
    if (radial_.empty() || Result().radial_correction.IsInvertible(&why)) return true;
    Fail(JointRefinementTermination::kDegenerate, "radial correction: " + why);
    return false;
  }

  bool ComputeCovariance() {
    std::vector<const double*> blocks = {camera_T_base_.data()};
    if (intrinsics_free_) blocks.push_back(intrinsics0_.data());
    const bool radial_free = !radial_.empty() && options_.estimate_radial_correction;
    if (radial_free) blocks.push_back(radial_.data());
    const std::unique_ptr<ceres::Covariance> covariance =
        solver_.Covariance(blocks, ceres::DENSE_SVD);
    if (covariance == nullptr) {
      Fail(JointRefinementTermination::kDegenerate,
           "the parameter covariance is singular: the observations do not determine the "
           "parameters (add balls at other heights, e.g. the gripper sequence, or fix more)");
      return false;
    }
    // Residuals are whitened by the given sigmas, so the covariance is already in units.
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> pose_cov;
    covariance->GetCovarianceBlockInTangentSpace(camera_T_base_.data(), camera_T_base_.data(),
                                                 pose_cov.data());
    s_->base_T_camera_covariance = internal::InversePoseCovariance(
        Eigen::Isometry3d::Identity(), PoseFromBlock(camera_T_base_), pose_cov);
    s_->param_names.clear();
    for (int i = 0; i < kN; ++i) s_->param_names.push_back(cell_.camera.ParamName(i));
    s_->param_sigmas = Eigen::VectorXd::Zero(kN);
    if (intrinsics_free_) {
      // In the model's parameters (the scaled tangent lifted by Ceres).
      Eigen::Matrix<double, kN, kN, Eigen::RowMajor> c;
      covariance->GetCovarianceBlock(intrinsics0_.data(), intrinsics0_.data(), c.data());
      s_->param_sigmas = c.diagonal().cwiseMax(0.0).cwiseSqrt();
    }
    s_->radial_sigmas_px = Eigen::VectorXd::Zero(static_cast<int>(radial_.size()));
    if (radial_free) {
      const int n = static_cast<int>(radial_.size());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cr(n, n);
      covariance->GetCovarianceBlock(radial_.data(), radial_.data(), cr.data());
      s_->radial_sigmas_px = cr.diagonal().cwiseMax(0.0).cwiseSqrt();
    }
    return true;
  }

  const cell::WorkCell& cell_;
  const JointRefinementData& data_;
  JointRefinementOptions options_;
  JointRefinementSummary* s_;
  std::vector<Observation> obs_;
  std::array<double, kN> intrinsics0_{};  // current model parameters
  std::vector<int> fixed_;
  bool intrinsics_free_ = false;  // refined, and not every parameter is fixed
  std::array<double, 7> camera_T_base_{};
  std::array<double, 7> base_T_board_{};
  camera::RadialCorrection
      shape_;  // centre and range of the correction (its coefficients: radial_)
  std::vector<double> radial_;
  PoseManifold pose_manifold_;
  internal::RobustSolver solver_;
};

void CheckData(const cell::WorkCell& cell, const JointRefinementData& data) {
  for (const CalibrationView& v : data.board_views) {
    for (const CornerObservation& c : v.corners) {
      if (c.id < 0 || c.id >= cell.board.NumInnerCorners())
        throw Error(
            fmt::format("joint refinement: image '{}': corner id {} is outside the board "
                        "{} (0..{})",
                        v.name, c.id, cell.board.ToString(), cell.board.NumInnerCorners() - 1));
      if (!c.pixel.allFinite())
        throw Error(fmt::format("joint refinement: image '{}': corner {} has a non-finite pixel",
                                v.name, c.id));
    }
  }
  for (size_t i = 0; i < data.balls.size(); ++i) {
    const BallObservation& b = data.balls[i];
    const std::string name = b.label.empty() ? fmt::format("ball {}", i) : b.label;
    if (!b.pixel.allFinite() || !b.position_mm.allFinite())
      throw Error(fmt::format(
          "joint refinement: {}: non-finite pixel [{}, {}] or position [{}, "
          "{}, {}]",
          name, b.pixel.x(), b.pixel.y(), b.position_mm.x(), b.position_mm.y(), b.position_mm.z()));
    if (!(b.radius_mm > 0.0) || !std::isfinite(b.radius_mm))
      throw Error(
          fmt::format("joint refinement: {}: radius must be > 0, got {}", name, b.radius_mm));
  }
  if (data.intrinsics_covariance) {
    const Eigen::MatrixXd& C = *data.intrinsics_covariance;
    const int n = cell.camera.num_params();
    if (C.rows() != n || C.cols() != n || !C.allFinite())
      throw Error(
          fmt::format("joint refinement: the intrinsics covariance must be a finite {}x{} "
                      "matrix ({}), got {}x{}",
                      n, n, cell.camera.model_name(), C.rows(), C.cols()));
  }
}

}  // namespace

bool JointRefinementOptions::IsValid(std::string* why) const {
  internal::OptionChecks check(why);
  return check.AtLeast("radial_coefficients", radial_coefficients,
                       camera::RadialCorrection::kMinCoefficients) &&
         check.NonNegative("radial_max_radius_px", radial_max_radius_px) &&
         check.Positive("radial_zero_sigma_px", radial_zero_sigma_px) &&
         check.Positive("radial_smoothness_sigma_px", radial_smoothness_sigma_px) &&
         check.Positive("corner_sigma_px", corner_sigma_px) &&
         check.Positive("ball_sigma_px", ball_sigma_px) &&
         check.Positive("robust_loss_scale", robust_loss_scale) &&
         check.AtLeast("silhouette_updates", silhouette_updates, 1) &&
         check.AtLeast("silhouette_points", silhouette_points, 8) &&
         check.Solve(max_iterations, function_tolerance, parameter_tolerance);
}

std::string_view JointRefinementTerminationName(JointRefinementTermination t) {
  switch (t) {
    case JointRefinementTermination::kConverged:
      return "converged";
    case JointRefinementTermination::kNoConvergence:
      return "no convergence";
    case JointRefinementTermination::kTooFewObservations:
      return "too few observations";
    case JointRefinementTermination::kDegenerate:
      return "degenerate";
    case JointRefinementTermination::kSolverFailed:
      return "solver failed";
  }
  return "unknown";
}

std::string JointRefinementSummary::BriefReport() const {
  if (!ok())
    return fmt::format("joint refinement failed ({}): {}",
                       JointRefinementTerminationName(termination), message);
  // Per solve: the offsets and the loss change between solves, so their costs do not chain.
  std::string costs;
  for (const JointRefinementSolve& s : solve_costs) {
    costs +=
        fmt::format("{}{} {:.6g} -> {:.6g} ({} it)", costs.empty() ? "" : ", ",
                    s.robust ? "robust" : "squared", s.initial_cost, s.final_cost, s.iterations);
  }
  return fmt::format("joint refinement {}: {}; {} solves: {}; {:.3f} s",
                     JointRefinementTerminationName(termination), message, solves, costs, time_s);
}

std::optional<cell::WorkCell> RefineJointly(const cell::WorkCell& initial,
                                            const JointRefinementData& data,
                                            const JointRefinementOptions& options,
                                            JointRefinementSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("joint refinement options: " + why);
  CheckData(initial, data);
  *summary = JointRefinementSummary{};
  const Stopwatch watch;
  std::optional<cell::WorkCell> result = initial.camera.Visit([&](const auto& model) {
    using Model = std::decay_t<decltype(model)>;
    JointRefiner<Model> refiner(initial, data, options, summary);
    return refiner.Run();
  });
  summary->time_s = watch.ElapsedSeconds();
  return result;
}

}  // namespace pickplace::calib
