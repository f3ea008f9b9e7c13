#include "calibration_init.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "pickplace/camera/scaramuzza.h"

namespace pickplace::calib::internal {
namespace {

// Centre search: a coarse grid over +-kCoarseRange of the image size around its centre, then
// kRefineLevels finer grids around the best point, each kRefineShrink times smaller.
constexpr int kCoarseSteps = 7;
constexpr double kCoarseRange = 0.2;
constexpr int kRefineSteps = 5;
constexpr int kRefineLevels = 2;
constexpr double kRefineShrink = 3.0;
// Views used to score a centre candidate, spread over the list (all views for the final fit).
constexpr int kMaxScoreViews = 8;
// Per-point error cap when scoring [px]: an invalid projection or a gross error counts as this,
// so a few bad points do not decide between centres.
constexpr double kScoreErrorCapPx = 30.0;
// A view whose radial-alignment system has a second null vector (eigenvalue ratio below this) is
// degenerate (collinear corners, or the board seen edge-on).
constexpr double kMinEigenRatio = 1e-6;
// Radial profile samples for fitting the requested model, and the largest incidence angle used
// for the pinhole fit [rad] (tan diverges at 90 deg).
constexpr int kProfileSamples = 64;
constexpr double kMaxPinholeAngle = 80.0 * std::numbers::pi / 180.0;
// Tiny ridge on the radial fits: keeps them solvable when the corners span a small range of
// angles (the solver frees the coefficients afterwards).
constexpr double kRidge = 1e-9;

struct PoseCandidate {
  Eigen::Matrix<double, 3, 2> r12;  // first two rotation columns
  Eigen::Vector2d t12;              // in-plane translation [board units]
};

// Board coordinates are divided by this length [mm] for conditioning (about the board's size).
double BoardScale(const std::vector<InitView>& views) {
  double extent = 0.0;
  for (const InitView& v : views) {
    for (const Eigen::Vector2d& p : v.board_mm) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  }
  return extent > 0.0 ? extent : 1.0;
}

// The four sign-ambiguous poses from the radial alignment constraint, or none if degenerate.
std::vector<PoseCandidate> RadialAlignment(const InitView& v, const Eigen::Vector2d& c, double L) {
  Eigen::Matrix<double, 6, 6> MtM = Eigen::Matrix<double, 6, 6>::Zero();
  for (size_t k = 0; k < v.pixels.size(); ++k) {
    const double X = v.board_mm[k].x() / L, Y = v.board_mm[k].y() / L;
    const double u = v.pixels[k].x() - c.x(), w = v.pixels[k].y() - c.y();
    Eigen::Matrix<double, 6, 1> row;
    row << w * X, w * Y, -u * X, -u * Y, w, -u;
    MtM += row * row.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(MtM);
  if (es.info() != Eigen::Success || !(es.eigenvalues()(1) > 0.0) ||
      es.eigenvalues()(0) > es.eigenvalues()(1) * (1.0 - kMinEigenRatio) ||
      es.eigenvalues()(1) < kMinEigenRatio * es.eigenvalues()(5)) {
    return {};
  }
  const Eigen::Matrix<double, 6, 1> h = es.eigenvectors().col(0);
  // Complete r1 = (h0, h2, r31), r2 = (h1, h3, r32) to equal norms and orthogonality.
  const double B = -(h(0) * h(1) + h(2) * h(3));
  const double A = (h(1) * h(1) + h(3) * h(3)) - (h(0) * h(0) + h(2) * h(2));
  const double r31_sq = 0.5 * (A + std::sqrt(A * A + 4.0 * B * B));
  double r31 = std::sqrt(std::max(0.0, r31_sq));
  double r32 = r31 > 1e-12 ? B / r31 : std::sqrt(std::max(0.0, -A));
  const double norm = std::sqrt(h(0) * h(0) + h(2) * h(2) + r31 * r31);
  if (!(norm > 0.0)) return {};
  std::vector<PoseCandidate> out;
  for (double sign : {1.0, -1.0}) {
    for (double third : {1.0, -1.0}) {
      PoseCandidate p;
      const double s = sign / norm;
      p.r12 << h(0) * s, h(1) * s, h(2) * s, h(3) * s, third * r31 * s, third * r32 * s;
      p.t12 << h(4) * s, h(5) * s;
      out.push_back(p);
    }
  }
  return out;
}

// One row pair of Scaramuzza's linear step for a point: g . poly - w t3 = rhs, for the u and v
// rows. `rho_scale` normalises rho.
struct LinearRows {
  double basis[2][4];  // [row][coefficient]: C * (1, r^2, r^3, r^4) and A * (...)
  double t3[2];        // coefficient of t3: -u and -v
  double rhs[2];
};

LinearRows MakeRows(const PoseCandidate& p, const Eigen::Vector2d& board, const Eigen::Vector2d& px,
                    const Eigen::Vector2d& c, double L, double rho_scale) {
  const double X = board.x() / L, Y = board.y() / L;
  const double u = px.x() - c.x(), v = px.y() - c.y();
  const double rho = std::hypot(u, v) / rho_scale;
  const double xc = p.r12(0, 0) * X + p.r12(0, 1) * Y + p.t12(0);
  const double yc = p.r12(1, 0) * X + p.r12(1, 1) * Y + p.t12(1);
  const double zc_no_t = p.r12(2, 0) * X + p.r12(2, 1) * Y;
  const double powers[4] = {1.0, rho * rho, rho * rho * rho, rho * rho * rho * rho};
  LinearRows r;
  for (int i = 0; i < 4; ++i) {
    r.basis[0][i] = xc * powers[i];
    r.basis[1][i] = yc * powers[i];
  }
  r.t3[0] = -u;
  r.t3[1] = -v;
  r.rhs[0] = u * zc_no_t;
  r.rhs[1] = v * zc_no_t;
  return r;
}

// Per-view fit of (a0, a2, t3) for one candidate; the residual and whether the board is in front.
double CandidateResidual(const InitView& v, const PoseCandidate& p, const Eigen::Vector2d& c,
                         double L, double rho_scale, bool* valid) {
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::vector<LinearRows> rows;
  rows.reserve(v.pixels.size());
  for (size_t k = 0; k < v.pixels.size(); ++k) {
    rows.push_back(MakeRows(p, v.board_mm[k], v.pixels[k], c, L, rho_scale));
    for (int r = 0; r < 2; ++r) {
      const Eigen::Vector3d g(rows.back().basis[r][0], rows.back().basis[r][1], rows.back().t3[r]);
      N += g * g.transpose();
      b += g * rows.back().rhs[r];
    }
  }
  const Eigen::Vector3d x = N.ldlt().solve(b);
  double res = 0.0;
  for (const LinearRows& row : rows) {
    for (int r = 0; r < 2; ++r) {
      const double e =
          row.basis[r][0] * x(0) + row.basis[r][1] * x(1) + row.t3[r] * x(2) - row.rhs[r];
      res += e * e;
    }
  }
  double mean_z = 0.0;
  for (const Eigen::Vector2d& q : v.board_mm) {
    mean_z += p.r12(2, 0) * q.x() / L + p.r12(2, 1) * q.y() / L + x(2);
  }
  *valid = x.allFinite() && x(0) > 0.0 && mean_z > 0.0;
  return res;
}

struct CentreFit {
  bool ok = false;
  std::array<double, 4> poly{};  // a0..a4 in pixel units
  std::vector<std::optional<Eigen::Isometry3d>> poses;
  double rms_px = std::numeric_limits<double>::infinity();
};

// The whole linear initialisation for one centre, on the views in `subset`.
CentreFit FitForCentre(const std::vector<InitView>& views, const std::vector<int>& subset,
                       const Eigen::Vector2d& c, double L, double rho_scale, int min_views) {
  CentreFit fit;
  fit.poses.assign(views.size(), std::nullopt);
  std::vector<std::pair<int, PoseCandidate>> chosen;
  for (int vi : subset) {
    const std::vector<PoseCandidate> cands = RadialAlignment(views[vi], c, L);
    double best = std::numeric_limits<double>::infinity();
    const PoseCandidate* best_p = nullptr;
    for (const PoseCandidate& p : cands) {
      bool valid = false;
      const double r = CandidateResidual(views[vi], p, c, L, rho_scale, &valid);
      if (valid && r < best) {
        best = r;
        best_p = &p;
      }
    }
    if (best_p != nullptr) chosen.emplace_back(vi, *best_p);
  }
  if (static_cast<int>(chosen.size()) < min_views) return fit;

  // Joint fit of the polynomial with every view's t3 eliminated (Schur complement).
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  Eigen::Vector4d s = Eigen::Vector4d::Zero();
  struct ViewBlock {
    Eigen::Vector4d uat = Eigen::Vector4d::Zero();
    double utt = 0.0, rt = 0.0;
  };
  std::vector<ViewBlock> blocks(chosen.size());
  for (size_t ci = 0; ci < chosen.size(); ++ci) {
    const InitView& v = views[chosen[ci].first];
    ViewBlock& vb = blocks[ci];
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      const LinearRows row =
          MakeRows(chosen[ci].second, v.board_mm[k], v.pixels[k], c, L, rho_scale);
      for (int r = 0; r < 2; ++r) {
        const Eigen::Vector4d g(row.basis[r][0], row.basis[r][1], row.basis[r][2], row.basis[r][3]);
        S += g * g.transpose();
        s += g * row.rhs[r];
        vb.uat += g * row.t3[r];
        vb.utt += row.t3[r] * row.t3[r];
        vb.rt += row.t3[r] * row.rhs[r];
      }
    }
    if (!(vb.utt > 0.0)) return fit;
    S -= vb.uat * vb.uat.transpose() / vb.utt;
    s -= vb.uat * vb.rt / vb.utt;
  }
  const Eigen::Vector4d a = S.ldlt().solve(s);
  if (!a.allFinite() || !(a(0) > 0.0)) return fit;
  fit.poly = {a(0), a(1) / std::pow(rho_scale, 2), a(2) / std::pow(rho_scale, 3),
              a(3) / std::pow(rho_scale, 4)};
  for (size_t ci = 0; ci < chosen.size(); ++ci) {
    const ViewBlock& vb = blocks[ci];
    const double t3 = (vb.rt - vb.uat.dot(a)) / vb.utt;
    const PoseCandidate& p = chosen[ci].second;
    Eigen::Matrix3d R;
    R.col(0) = p.r12.col(0);
    R.col(1) = p.r12.col(1);
    R.col(2) = p.r12.col(0).cross(p.r12.col(1));
    // Orthonormalise (the columns are orthonormal up to rounding).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = svd.matrixU() * svd.matrixV().transpose();
    T.translation() = Eigen::Vector3d(p.t12(0), p.t12(1), t3) * L;
    fit.poses[chosen[ci].first] = T;
  }

  // Score: reprojection RMS of the Scaramuzza camera with these poses.
  camera::Scaramuzza<double>::Params params;
  params << fit.poly[0], fit.poly[1], fit.poly[2], fit.poly[3], c.x(), c.y(), 1.0, 0.0, 0.0;
  const camera::Scaramuzza<double> model(params);
  double sum = 0.0;
  int n = 0;
  for (size_t ci = 0; ci < chosen.size(); ++ci) {
    const InitView& v = views[chosen[ci].first];
    const Eigen::Isometry3d& T = *fit.poses[chosen[ci].first];
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      Eigen::Vector2d uv = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
      const Eigen::Vector3d p = T * Eigen::Vector3d(v.board_mm[k].x(), v.board_mm[k].y(), 0.0);
      double e = kScoreErrorCapPx;
      if (model.Project(p, &uv) && uv.allFinite()) e = std::min(e, (uv - v.pixels[k]).norm());
      sum += e * e;
      ++n;
    }
  }
  fit.rms_px = std::sqrt(sum / std::max(n, 1));
  fit.ok = true;
  return fit;
}

}  // namespace

std::optional<RadialInit> InitializeRadial(const std::vector<InitView>& views, int width_px,
                                           int height_px,
                                           const std::optional<Eigen::Vector2d>& fixed_centre,
                                           int min_views, std::string* why) {
  const double L = BoardScale(views);
  const double rho_scale = 0.5 * std::hypot(width_px, height_px);
  std::vector<int> all(views.size());
  for (size_t i = 0; i < views.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<int> subset;
  const int step = std::max(1, static_cast<int>(views.size()) / kMaxScoreViews);
  for (size_t i = 0; i < views.size(); i += step) subset.push_back(static_cast<int>(i));
  const int subset_min = std::min(min_views, static_cast<int>(subset.size()));

  Eigen::Vector2d best_c =
      fixed_centre.value_or(Eigen::Vector2d(0.5 * (width_px - 1), 0.5 * (height_px - 1)));
  if (!fixed_centre) {
    double best_rms = std::numeric_limits<double>::infinity();
    Eigen::Vector2d half_range(kCoarseRange * width_px, kCoarseRange * height_px);
    int steps = kCoarseSteps;
    Eigen::Vector2d centre = best_c;
    for (int level = 0; level <= kRefineLevels; ++level) {
      for (int iy = 0; iy < steps; ++iy) {
        for (int ix = 0; ix < steps; ++ix) {
          const Eigen::Vector2d c =
              centre + Eigen::Vector2d((2.0 * ix / (steps - 1) - 1.0) * half_range.x(),
                                       (2.0 * iy / (steps - 1) - 1.0) * half_range.y());
          const CentreFit f = FitForCentre(views, subset, c, L, rho_scale, subset_min);
          if (f.ok && f.rms_px < best_rms) {
            best_rms = f.rms_px;
            best_c = c;
          }
        }
      }
      if (!std::isfinite(best_rms)) break;
      centre = best_c;
      half_range /= level == 0 ? 0.5 * (kCoarseSteps - 1) : kRefineShrink;
      steps = kRefineSteps;
    }
    if (!std::isfinite(best_rms)) {
      if (why) *why = "no distortion centre gives consistent board poses";
      return std::nullopt;
    }
  }
  const CentreFit f = FitForCentre(views, all, best_c, L, rho_scale, min_views);
  if (!f.ok) {
    if (why) {
      *why = "the radial alignment found consistent poses for fewer than the required images";
    }
    return std::nullopt;
  }
  RadialInit init;
  init.centre = best_c;
  init.poly = f.poly;
  init.camera_T_board = f.poses;
  init.rms_px = f.rms_px;
  return init;
}

std::vector<Eigen::VectorXd> InitialModelParams(camera::CameraModelType type,
                                                const RadialInit& init,
                                                const std::vector<InitView>& views) {
  const double cx = init.centre.x(), cy = init.centre.y();
  if (type == camera::CameraModelType::kScaramuzza) {
    Eigen::VectorXd p(9);
    p << init.poly[0], init.poly[1], init.poly[2], init.poly[3], cx, cy, 1.0, 0.0, 0.0;
    return {p};
  }
  // The radial profile of the initial camera, theta(rho) = atan2(rho, f(rho)), sampled up to the
  // farthest corner (within the polynomial's valid range).
  camera::Scaramuzza<double>::Params sp;
  sp << init.poly[0], init.poly[1], init.poly[2], init.poly[3], cx, cy, 1.0, 0.0, 0.0;
  const camera::Scaramuzza<double> scaramuzza(sp);
  double rho_max = 0.0;
  for (const InitView& v : views) {
    for (const Eigen::Vector2d& px : v.pixels)
      rho_max = std::max(rho_max, (px - init.centre).norm());
  }
  rho_max = std::min(rho_max, 0.999 * scaramuzza.MaxSensorRadius());
  if (!(rho_max > 0.0)) return {};
  std::vector<std::pair<double, double>> profile;  // (theta, rho)
  for (int k = 1; k <= kProfileSamples; ++k) {
    const double rho = rho_max * k / kProfileSamples;
    const double f =
        init.poly[0] + rho * rho * (init.poly[1] + rho * (init.poly[2] + rho * init.poly[3]));
    profile.emplace_back(std::atan2(rho, f), rho);
  }
  // rho = sum_i g_i basis_i(theta) by linear least squares; the basis depends on the model.
  const bool kb4 = type == camera::CameraModelType::kKannalaBrandt4;
  const int max_terms = kb4 ? 5 : 4;
  std::vector<Eigen::VectorXd> out;
  for (int n = 1; n <= max_terms; ++n) {
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    int used = 0;
    for (const auto& [theta, rho] : profile) {
      if (!kb4 && theta > kMaxPinholeAngle) continue;
      const double x = kb4 ? theta : std::tan(theta);
      Eigen::VectorXd g(n);
      double power = x;
      for (int i = 0; i < n; ++i) {
        g(i) = power;
        power *= x * x;
      }
      N += g * g.transpose();
      b += g * rho;
      ++used;
    }
    if (used < n) continue;
    N.diagonal() += Eigen::VectorXd::Constant(n, kRidge * N.trace());
    Eigen::VectorXd g = Eigen::VectorXd::Zero(max_terms);
    g.head(n) = N.ldlt().solve(b);
    if (!g.allFinite() || !(g(0) > 0.0)) continue;
    const double f = g(0);
    if (kb4) {
      Eigen::VectorXd p(8);
      p << f, f, cx, cy, g(1) / f, g(2) / f, g(3) / f, g(4) / f;
      out.push_back(p);
    } else {
      Eigen::VectorXd p(9);  // fx, fy, cx, cy, k1, k2, p1, p2, k3
      p << f, f, cx, cy, g(1) / f, g(2) / f, 0.0, 0.0, g(3) / f;
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace pickplace::calib::internal
