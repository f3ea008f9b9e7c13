#include "grid_labelling.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "homography.h"
#include "image_sampling.h"
#include "pickplace/core/statistics.h"

namespace pickplace::calib::internal {
namespace {

// Darkness z = (white - v) / (white - black) of samples just beyond a side. A border shows the
// margin right after the last row of squares (all z low); a continuing board shows the next row
// of squares, whose dark ones are clearly darker than its bright ones, both near its start and in
// its middle. Anything else (an occluder, the table, the image edge) is no evidence.
constexpr double kMaxBorderDarkness = 0.3;
constexpr double kMinContinuingContrast = 0.5;
// Sampling depths beyond the last corner line [squares]: the row of squares ends at 1; just after
// it (margins can be a few millimetres), but at least kMinProbeGapPx from the blurred edge; and
// the middle of the next row of squares, were there one.
constexpr double kNearProbeDepth = 1.15;
constexpr double kMinProbeGapPx = 3.0;
constexpr double kFarProbeDepth = 1.5;

struct Levels {
  double black = 0.0;
  double white = 0.0;
};

std::optional<Levels> SquareLevels(const GrownGrid& g, const cv::Mat& smoothed) {
  const CornerGrid& grid = g.grid;
  std::vector<double> dark, bright;
  for (const Eigen::Vector2i& q : grid.Positions()) {
    const int i = q.x(), j = q.y();
    if (!grid.Has(i + 1, j) || !grid.Has(i, j + 1) || !grid.Has(i + 1, j + 1)) continue;
    const Eigen::Vector2d c = 0.25 * (grid.Pixel(i, j) + grid.Pixel(i + 1, j) +
                                      grid.Pixel(i, j + 1) + grid.Pixel(i + 1, j + 1));
    if (!InsideForSampling(smoothed, c.x(), c.y())) continue;
    (((i + j) & 1) == g.dark_parity ? dark : bright).push_back(SampleBilinear(smoothed, c));
  }
  if (dark.empty() || bright.empty()) return std::nullopt;
  Levels levels{Median(dark), Median(bright)};
  if (!(levels.white > levels.black)) return std::nullopt;
  return levels;
}

struct ProbeSums {
  double sum[2] = {0.0, 0.0};  // [0]: where a continuing checker is dark, [1]: bright
  int count[2] = {0, 0};
  void Add(bool dark, double z) {
    sum[dark ? 0 : 1] += z;
    ++count[dark ? 0 : 1];
  }
  bool Both() const { return count[0] > 0 && count[1] > 0; }
  double Mean(int k) const { return sum[k] / count[k]; }
  // Dark-expected minus bright-expected darkness.
  double Contrast() const { return Mean(0) - Mean(1); }
};

SideEvidence InspectSide(const GrownGrid& g, const cv::Mat& smoothed, const Levels& levels,
                         const Eigen::Vector2i& normal) {
  const CornerGrid& grid = g.grid;
  Eigen::Vector2i mn, mx;
  grid.BoundingBox(&mn, &mx);
  const Eigen::Vector2i tangent(normal.y() != 0 ? 1 : 0, normal.x() != 0 ? 1 : 0);
  const int extreme = normal.x() < 0   ? mn.x()
                      : normal.x() > 0 ? mx.x()
                      : normal.y() < 0 ? mn.y()
                                       : mx.y();
  ProbeSums near, far;
  for (const Eigen::Vector2i& q : grid.Positions()) {
    const int along_normal = normal.x() != 0 ? q.x() : q.y();
    if (along_normal != extreme) continue;
    const Eigen::Vector2i q2 = q + tangent;
    if (!grid.Has(q2.x(), q2.y())) continue;
    const std::optional<Eigen::Matrix3d> H =
        grid.FitHomography(grid.Neighbourhood(q.x(), q.y(), 2, true));
    if (!H) continue;
    const Eigen::Vector2d base = q.cast<double>() + 0.5 * tangent.cast<double>();
    const Eigen::Vector2d n = normal.cast<double>();
    const double square_px = (HomographyJacobian(*H, base) * n).norm();
    const double near_depth = std::max(kNearProbeDepth, 1.0 + kMinProbeGapPx / square_px);
    const Eigen::Vector2d s_near = base + near_depth * n;
    const Eigen::Vector2d s_far = base + kFarProbeDepth * n;
    const Eigen::Vector2d p_near = ApplyHomography(*H, s_near);
    const Eigen::Vector2d p_far = ApplyHomography(*H, s_far);
    if (!InsideForSampling(smoothed, p_near.x(), p_near.y(), 1.0)) continue;
    // Colour of the square beyond the side, were the checker to continue (both probes are in it).
    const int si = static_cast<int>(std::floor(s_far.x()));
    const int sj = static_cast<int>(std::floor(s_far.y()));
    const bool dark = ((si + sj) & 1) == g.dark_parity;
    auto darkness = [&](const Eigen::Vector2d& p) {
      return (levels.white - SampleBilinear(smoothed, p)) / (levels.white - levels.black);
    };
    near.Add(dark, darkness(p_near));
    if (InsideForSampling(smoothed, p_far.x(), p_far.y(), 1.0)) far.Add(dark, darkness(p_far));
  }
  if (near.count[0] + near.count[1] < 2) return SideEvidence::kUnknown;
  if (near.Both() && far.Both() && near.Contrast() > kMinContinuingContrast &&
      far.Contrast() > kMinContinuingContrast) {
    return SideEvidence::kContinues;
  }
  const bool near_bright = (near.count[0] == 0 || near.Mean(0) < kMaxBorderDarkness) &&
                           (near.count[1] == 0 || near.Mean(1) < kMaxBorderDarkness);
  return near_bright ? SideEvidence::kBorder : SideEvidence::kUnknown;
}

const std::array<Eigen::Vector2i, 4> kSideNormals = {Eigen::Vector2i(-1, 0), Eigen::Vector2i(1, 0),
                                                     Eigen::Vector2i(0, -1), Eigen::Vector2i(0, 1)};

Eigen::Matrix2i Rotation(int quarter_turns) {
  Eigen::Matrix2i r;
  switch (quarter_turns) {
    case 0:
      r << 1, 0, 0, 1;
      break;
    case 1:
      r << 0, -1, 1, 0;
      break;
    case 2:
      r << -1, 0, 0, -1;
      break;
    default:
      r << 0, 1, -1, 0;
      break;
  }
  return r;
}

}  // namespace

GridLabelling LabelGrid(const GrownGrid& g, const cv::Mat& smoothed, const cell::Board& board) {
  GridLabelling out;
  const CornerGrid& grid = g.grid;
  Eigen::Vector2i mn, mx;
  grid.BoundingBox(&mn, &mx);
  const std::optional<Levels> levels = SquareLevels(g, smoothed);
  for (int s = 0; s < 4; ++s) {
    out.sides[s] = levels && board.margin_mm > 0.0
                       ? InspectSide(g, smoothed, *levels, kSideNormals[s])
                       : SideEvidence::kUnknown;
  }
  const Eigen::Vector2i board_max(board.InnerCols() - 1, board.InnerRows() - 1);
  // Centre of grid square (mn) in grid coordinates: its colour is known from the parity.
  const Eigen::Vector2d square_centre = mn.cast<double>() + Eigen::Vector2d(0.5, 0.5);
  const bool square_dark = ((mn.x() + mn.y()) & 1) == g.dark_parity;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix2i r = Rotation(k);
    const Eigen::Vector2i a = r * mn;
    const Eigen::Vector2i b = r * mx;
    const Eigen::Vector2i lo = a.cwiseMin(b);
    const Eigen::Vector2i extent = a.cwiseMax(b) - lo;
    if (extent.x() > board_max.x() || extent.y() > board_max.y()) continue;
    out.fits_board_size = true;
    for (int oy = 0; oy <= board_max.y() - extent.y(); ++oy) {
      for (int ox = 0; ox <= board_max.x() - extent.x(); ++ox) {
        GridPlacement p;
        p.rotation = r;
        p.offset = Eigen::Vector2i(ox, oy) - lo;
        // Colour: board square (c, r) with corner (c-1, r-1)..(c, r); IsBlackAt takes mm.
        const Eigen::Vector2d bc = r.cast<double>() * square_centre + p.offset.cast<double>();
        if (board.IsBlackAt(bc.x() * board.square_mm, bc.y() * board.square_mm) != square_dark)
          continue;
        bool sides_ok = true;
        for (int s = 0; s < 4 && sides_ok; ++s) {
          if (out.sides[s] == SideEvidence::kUnknown) continue;
          const Eigen::Vector2i n = r * kSideNormals[s];
          const Eigen::Vector2i on_side = p.Apply(s == 0 ? mn : s == 1 ? mx : s == 2 ? mn : mx);
          const bool at_edge =
              (n.x() < 0 && on_side.x() == 0) || (n.x() > 0 && on_side.x() == board_max.x()) ||
              (n.y() < 0 && on_side.y() == 0) || (n.y() > 0 && on_side.y() == board_max.y());
          sides_ok = at_edge == (out.sides[s] == SideEvidence::kBorder);
        }
        if (sides_ok) out.placements.push_back(p);
      }
    }
  }
  return out;
}

}  // namespace pickplace::calib::internal
