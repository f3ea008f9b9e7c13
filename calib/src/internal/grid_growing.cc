#include "grid_growing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "homography.h"
#include "image_sampling.h"
#include "pickplace/core/units.h"

namespace pickplace::calib::internal {
namespace {

// Bucket size of the candidate index [px]: about the smallest square size, so a query touches a
// handful of buckets.
constexpr double kBucketPx = 16.0;
// Seed neighbours must lie further than this many ring radii away (closer ones are the same
// corner seen twice or noise).
constexpr double kMinSpacingRings = 1.5;
// Opposite seed neighbours may differ in distance by this factor (perspective, fisheye).
constexpr double kMaxSeedSpacingRatio = 2.0;
// Bridging a gap predicts further from the known corners, so it needs more of them.
constexpr int kMinSupportForBridging = 6;
// Below this many supporting neighbours a corner is not checked against its neighbourhood.
constexpr int kMinSupportForConsistency = 5;
// A square is inconsistent when its colour difference to a neighbouring square of the other
// colour is below this fraction of min_contrast, or has the wrong sign.
constexpr double kMinSquareContrastFraction = 0.25;
// More inconsistent squares than this fraction reject the grid.
constexpr double kMaxInconsistentFraction = 0.25;

class CandidateIndex {
 public:
  CandidateIndex(const std::vector<SaddleCandidate>& candidates, int width, int height)
      : cols_(static_cast<int>(std::ceil(width / kBucketPx)) + 1),
        rows_(static_cast<int>(std::ceil(height / kBucketPx)) + 1),
        buckets_(cols_ * rows_),
        candidates_(candidates) {
    for (int k = 0; k < static_cast<int>(candidates.size()); ++k) {
      buckets_[BucketOf(candidates[k].pixel)].push_back(k);
    }
  }

  // Candidates within `radius` of `p`.
  template <typename F>
  void ForEachNear(const Eigen::Vector2d& p, double radius, F&& f) const {
    const int x0 = std::max(0, static_cast<int>((p.x() - radius) / kBucketPx));
    const int x1 = std::min(cols_ - 1, static_cast<int>((p.x() + radius) / kBucketPx));
    const int y0 = std::max(0, static_cast<int>((p.y() - radius) / kBucketPx));
    const int y1 = std::min(rows_ - 1, static_cast<int>((p.y() + radius) / kBucketPx));
    const double r2 = radius * radius;
    for (int by = y0; by <= y1; ++by) {
      for (int bx = x0; bx <= x1; ++bx) {
        for (int k : buckets_[by * cols_ + bx]) {
          if ((candidates_[k].pixel - p).squaredNorm() <= r2) f(k);
        }
      }
    }
  }

 private:
  int BucketOf(const Eigen::Vector2d& p) const {
    const int bx = std::clamp(static_cast<int>(p.x() / kBucketPx), 0, cols_ - 1);
    const int by = std::clamp(static_cast<int>(p.y() / kBucketPx), 0, rows_ - 1);
    return by * cols_ + bx;
  }

  int cols_, rows_;
  std::vector<std::vector<int>> buckets_;
  const std::vector<SaddleCandidate>& candidates_;
};

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool FitsBoard(int w, int h, const cell::Board& board) {
  return (w <= board.InnerCols() && h <= board.InnerRows()) ||
         (w <= board.InnerRows() && h <= board.InnerCols());
}

int ExpectedPolarity(int polarity_00, int i, int j) {
  return ((i + j) & 1) == 0 ? polarity_00 : -polarity_00;
}

class GridGrower {
 public:
  GridGrower(const std::vector<SaddleCandidate>& candidates, const CandidateIndex& index,
             const cv::Mat& smoothed, const cell::Board& board,
             const CheckerboardDetectorOptions& options, std::vector<int>* owner)
      : candidates_(candidates),
        index_(index),
        smoothed_(smoothed),
        board_(board),
        options_(options),
        owner_(*owner),
        tolerance_(DegToRad(options.direction_tolerance_deg)) {}

  std::optional<GrownGrid> Grow(int seed) {
    id_ = seed;
    GrownGrid result;
    result.id = seed;
    result.grid = CornerGrid(std::max(board_.InnerCols(), board_.InnerRows()));
    seed_ok_ = BuildSeedCross(seed, &result.grid);
    if (!seed_ok_) {
      Release(result.grid);
      return std::nullopt;
    }
    // Grow along unbroken rows and columns first; then bridge gaps (an arm across the board),
    // keeping only bridged parts that form squares of their own, and grow on from them.
    Extend(&result.grid, 0);
    if (options_.max_gap > 0) {
      Extend(&result.grid, options_.max_gap);
      RemoveSmallComponents(&result.grid);
      Extend(&result.grid, 0);
    }
    Prune(&result.grid);
    if (!CheckSquares(&result)) {
      Release(result.grid);
      return std::nullopt;
    }
    Eigen::Vector2i mn, mx;
    if (result.grid.size() == 0) return std::nullopt;
    result.grid.BoundingBox(&mn, &mx);
    if (mx.x() - mn.x() < 2 || mx.y() - mn.y() < 2) {  // fewer than 2x2 squares
      Release(result.grid);
      return std::nullopt;
    }
    return result;
  }

  // Continues growing `g` over candidates no grid owns (call after releasing other grids): a board
  // split by an occluder into grids that grew separately joins into one. Keeps `g` unchanged when
  // the result fails the square check.
  void Absorb(GrownGrid* g) {
    id_ = g->id;
    polarity_ = g->dark_parity == 1 ? 1 : -1;
    GrownGrid result = *g;
    Extend(&result.grid, options_.max_gap);
    RemoveSmallComponents(&result.grid);
    Extend(&result.grid, 0);
    Prune(&result.grid);
    if (result.grid.size() > 0 && CheckSquares(&result)) {
      *g = std::move(result);
    } else {
      Release(result.grid);
    }
    for (const Eigen::Vector2i& q : g->grid.Positions())
      owner_[g->grid.Candidate(q.x(), q.y())] = g->id;
  }

 private:
  // The candidate in direction `dir` from candidate `c` that shares an edge with it, nearest first.
  int FindNeighbour(int c, const Eigen::Vector2d& dir, double max_dist) const {
    const Eigen::Vector2d& p = candidates_[c].pixel;
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    const double min_d = kMinSpacingRings * options_.ring_radius_px;
    index_.ForEachNear(p, max_dist, [&](int k) {
      if (k == c || owner_[k] >= 0) return;
      const Eigen::Vector2d d = candidates_[k].pixel - p;
      const double dist = d.norm();
      if (dist < min_d || dist >= best_d) return;
      const Eigen::Vector2d u = d / dist;
      if (u.dot(dir) < std::cos(tolerance_)) return;
      // The board line through both corners is one of the neighbour's edges too.
      const SaddleCandidate& n = candidates_[k];
      if (std::min(LineAngle(n.edge_a, u), LineAngle(n.edge_b, u)) > tolerance_) return;
      best = k;
      best_d = dist;
    });
    return best;
  }

  // The seed and its neighbours along both edges: all four, or three (a corner on the
  // border of the visible grid) with at least one along each edge.
  bool BuildSeedCross(int seed, CornerGrid* grid) {
    const SaddleCandidate& c = candidates_[seed];
    const double max_dist = 0.5 * std::max(smoothed_.cols, smoothed_.rows);
    int pa = FindNeighbour(seed, c.edge_a, max_dist);
    int na = FindNeighbour(seed, -c.edge_a, max_dist);
    int pb = FindNeighbour(seed, c.edge_b, max_dist);
    int nb = FindNeighbour(seed, -c.edge_b, max_dist);
    const int found = (pa >= 0) + (na >= 0) + (pb >= 0) + (nb >= 0);
    if (found < 3 || (pa < 0 && na < 0) || (pb < 0 && nb < 0)) return false;
    for (int x : {pa, na}) {
      for (int y : {pb, nb}) {
        if (x >= 0 && x == y) return false;
      }
    }
    const Eigen::Vector2d& p = c.pixel;
    auto ratio_ok = [&](int x, int y) {
      if (x < 0 || y < 0) return true;
      const double dx = (candidates_[x].pixel - p).norm();
      const double dy = (candidates_[y].pixel - p).norm();
      return std::max(dx, dy) <= kMaxSeedSpacingRatio * std::min(dx, dy);
    };
    if (!ratio_ok(pa, na) || !ratio_ok(pb, nb)) return false;
    auto axis = [&](int plus, int minus) -> Eigen::Vector2d {
      const Eigen::Vector2d a = plus >= 0 ? candidates_[plus].pixel : p;
      const Eigen::Vector2d b = minus >= 0 ? candidates_[minus].pixel : p;
      return (a - b).normalized();
    };
    const Eigen::Vector2d e_i = axis(pa, na);
    Eigen::Vector2d e_j = axis(pb, nb);
    if (Cross(e_i, e_j) < 0) {  // make the grid right-handed like the board seen from the front
      e_j = -e_j;
      std::swap(pb, nb);
    }
    polarity_ =
        CornerPolarity(smoothed_, p, e_i, e_j, options_.ring_radius_px, options_.min_contrast);
    if (polarity_ == 0) return false;
    const std::array<std::pair<Eigen::Vector2i, int>, 4> cross = {
        {{{1, 0}, pa}, {{-1, 0}, na}, {{0, 1}, pb}, {{0, -1}, nb}}};
    for (const auto& [ij, k] : cross) {
      if (k < 0) continue;
      const int pol = CornerPolarity(smoothed_, candidates_[k].pixel, e_i, e_j,
                                     options_.ring_radius_px, options_.min_contrast);
      if (pol != ExpectedPolarity(polarity_, ij.x(), ij.y())) return false;
    }
    Take(grid, 0, 0, seed);
    for (const auto& [ij, k] : cross) {
      if (k >= 0) Take(grid, ij.x(), ij.y(), k);
    }
    return true;
  }

  void Take(CornerGrid* grid, int i, int j, int k) {
    grid->Set(i, j, candidates_[k].pixel, k);
    owner_[k] = id_;
  }

  void Release(const CornerGrid& grid) {
    for (const Eigen::Vector2i& q : grid.Positions()) owner_[grid.Candidate(q.x(), q.y())] = -1;
  }

  // Chebyshev distance from (i, j) to the nearest filled position, up to `limit` (+1 if none).
  static int DistanceToFilled(const CornerGrid& grid, int i, int j, int limit) {
    for (int r = 1; r <= limit; ++r) {
      if (!grid.Neighbourhood(i, j, r, false).empty()) return r;
    }
    return limit + 1;
  }

  // Tries to fill (i, j) whose nearest filled position is `dist` away; true when filled.
  bool TryFill(CornerGrid* grid, int i, int j, int dist) {
    // The nearest neighbourhood with enough corners to predict from (one ring further out when
    // the grid is thin here, e.g. a single row along an occluder).
    const int min_support = dist > 1 ? kMinSupportForBridging : 4;
    std::optional<Eigen::Matrix3d> H;
    for (int radius = dist + 1; radius <= dist + 2 && !H; ++radius) {
      const std::vector<Eigen::Vector2i> support = grid->Neighbourhood(i, j, radius, false);
      if (static_cast<int>(support.size()) >= min_support) H = grid->FitHomography(support);
    }
    if (!H) return false;
    const Eigen::Vector2d q(i, j);
    const Eigen::Vector2d predicted = ApplyHomography(*H, q);
    const Eigen::Matrix2d J = HomographyJacobian(*H, q);
    const double square_px = 0.5 * (J.col(0).norm() + J.col(1).norm());
    if (!(square_px > kMinSpacingRings * options_.ring_radius_px)) return false;
    const Eigen::Vector2d u = J.col(0).normalized();
    const Eigen::Vector2d v = J.col(1).normalized();
    const double radius = options_.search_fraction * square_px;
    const int expected = ExpectedPolarity(polarity_, i, j);
    int best = -1;
    double best_d2 = std::numeric_limits<double>::infinity();
    index_.ForEachNear(predicted, radius, [&](int k) {
      if (owner_[k] >= 0) return;
      const double d2 = (candidates_[k].pixel - predicted).squaredNorm();
      if (d2 >= best_d2) return;
      const SaddleCandidate& c = candidates_[k];
      const bool edges_ok =
          std::max(LineAngle(c.edge_a, u), LineAngle(c.edge_b, v)) <= tolerance_ ||
          std::max(LineAngle(c.edge_a, v), LineAngle(c.edge_b, u)) <= tolerance_;
      if (!edges_ok) return;
      if (CornerPolarity(smoothed_, c.pixel, u, v, options_.ring_radius_px,
                         options_.min_contrast) != expected) {
        return;
      }
      best = k;
      best_d2 = d2;
    });
    if (best < 0) return false;
    Take(grid, i, j, best);
    return true;
  }

  void Extend(CornerGrid* grid, int max_gap) {
    const int reach = max_gap + 1;
    const int half = grid->half_extent();
    // Support size at the last failed attempt per position: retried only once it has grown.
    std::vector<int> failed_support((2 * half + 1) * (2 * half + 1), -1);
    auto slot = [half](int i, int j) { return (j + half) * (2 * half + 1) + (i + half); };
    for (bool grew = true; grew;) {
      grew = false;
      Eigen::Vector2i mn, mx;
      grid->BoundingBox(&mn, &mx);
      struct Todo {
        int i, j, dist, support;
      };
      std::vector<Todo> todo;
      for (int j = std::max(-half, mn.y() - reach); j <= std::min(half, mx.y() + reach); ++j) {
        for (int i = std::max(-half, mn.x() - reach); i <= std::min(half, mx.x() + reach); ++i) {
          if (grid->Has(i, j)) continue;
          const int w = std::max(mx.x(), i) - std::min(mn.x(), i) + 1;
          const int h = std::max(mx.y(), j) - std::min(mn.y(), j) + 1;
          if (!FitsBoard(w, h, board_)) continue;
          const int dist = DistanceToFilled(*grid, i, j, reach);
          if (dist > reach) continue;
          const int support = static_cast<int>(grid->Neighbourhood(i, j, dist + 2, false).size());
          if (support <= failed_support[slot(i, j)]) continue;
          todo.push_back({i, j, dist, support});
        }
      }
      std::sort(todo.begin(), todo.end(), [](const Todo& a, const Todo& b) {
        return a.dist != b.dist ? a.dist < b.dist : a.support > b.support;
      });
      for (const Todo& t : todo) {
        // The bounding box may have grown since the list was made.
        Eigen::Vector2i mn2, mx2;
        grid->BoundingBox(&mn2, &mx2);
        const int w = std::max(mx2.x(), t.i) - std::min(mn2.x(), t.i) + 1;
        const int h = std::max(mx2.y(), t.j) - std::min(mn2.y(), t.j) + 1;
        if (!FitsBoard(w, h, board_)) continue;
        const int dist = DistanceToFilled(*grid, t.i, t.j, reach);
        if (TryFill(grid, t.i, t.j, dist)) {
          grew = true;
        } else {
          failed_support[slot(t.i, t.j)] =
              static_cast<int>(grid->Neighbourhood(t.i, t.j, dist + 2, false).size());
        }
      }
    }
  }

  // Removes corners that their neighbourhood does not predict, worst first, then isolated ones.
  void Prune(CornerGrid* grid) {
    for (;;) {
      double worst = options_.max_consistency_error;
      Eigen::Vector2i worst_q(0, 0);
      bool found = false;
      for (const Eigen::Vector2i& q : grid->Positions()) {
        const std::vector<Eigen::Vector2i> support = grid->Neighbourhood(q.x(), q.y(), 2, false);
        if (static_cast<int>(support.size()) < kMinSupportForConsistency) continue;
        const std::optional<Eigen::Matrix3d> H = grid->FitHomography(support);
        if (!H) continue;
        const Eigen::Vector2d qd = q.cast<double>();
        const Eigen::Matrix2d J = HomographyJacobian(*H, qd);
        const double square_px = 0.5 * (J.col(0).norm() + J.col(1).norm());
        const double err = (ApplyHomography(*H, qd) - grid->Pixel(q.x(), q.y())).norm() / square_px;
        if (err > worst) {
          worst = err;
          worst_q = q;
          found = true;
        }
      }
      if (!found) break;
      owner_[grid->Candidate(worst_q.x(), worst_q.y())] = -1;
      grid->Erase(worst_q.x(), worst_q.y());
    }
    RemoveIsolated(grid);
  }

  // Keeps the largest 4-connected component and any other containing a complete square.
  void RemoveSmallComponents(CornerGrid* grid) {
    const int half = grid->half_extent();
    const int n = 2 * half + 1;
    std::vector<int> label(n * n, -1);
    auto slot = [half, n](int i, int j) { return (j + half) * n + (i + half); };
    std::vector<std::vector<Eigen::Vector2i>> components;
    for (const Eigen::Vector2i& start : grid->Positions()) {
      if (label[slot(start.x(), start.y())] >= 0) continue;
      const int id = static_cast<int>(components.size());
      components.emplace_back();
      std::vector<Eigen::Vector2i> stack = {start};
      label[slot(start.x(), start.y())] = id;
      while (!stack.empty()) {
        const Eigen::Vector2i q = stack.back();
        stack.pop_back();
        components[id].push_back(q);
        for (const auto& [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int i = q.x() + di, j = q.y() + dj;
          if (grid->Has(i, j) && label[slot(i, j)] < 0) {
            label[slot(i, j)] = id;
            stack.emplace_back(i, j);
          }
        }
      }
    }
    size_t largest = 0;
    for (size_t c = 1; c < components.size(); ++c) {
      if (components[c].size() > components[largest].size()) largest = c;
    }
    for (size_t c = 0; c < components.size(); ++c) {
      if (c == largest) continue;
      bool has_square = false;
      for (const Eigen::Vector2i& q : components[c]) {
        has_square = has_square || (grid->Has(q.x() + 1, q.y()) && grid->Has(q.x(), q.y() + 1) &&
                                    grid->Has(q.x() + 1, q.y() + 1));
      }
      if (has_square) continue;
      for (const Eigen::Vector2i& q : components[c]) {
        owner_[grid->Candidate(q.x(), q.y())] = -1;
        grid->Erase(q.x(), q.y());
      }
    }
  }

  void RemoveIsolated(CornerGrid* grid) {
    for (const Eigen::Vector2i& q : grid->Positions()) {
      if (grid->NearestNeighbourDistance(q.x(), q.y()) == 0.0) {
        owner_[grid->Candidate(q.x(), q.y())] = -1;
        grid->Erase(q.x(), q.y());
      }
    }
  }

  // Samples every square with four corners at its centre and checks the checker pattern against
  // its neighbours; removes corners all of whose squares disagree. False when too many disagree.
  bool CheckSquares(GrownGrid* result) {
    CornerGrid& grid = result->grid;
    // Dark squares: square (0, 0) lies in the +i+j quadrant of corner (0, 0), bright when the
    // polarity is +1.
    result->dark_parity = polarity_ > 0 ? 1 : 0;
    const int half = grid.half_extent();
    const int n = 2 * half + 1;
    std::vector<double> value(n * n, std::numeric_limits<double>::quiet_NaN());
    auto slot = [half, n](int i, int j) { return (j + half) * n + (i + half); };
    auto in = [half](int i, int j) { return i >= -half && i < half && j >= -half && j < half; };
    for (int j = -half; j < half; ++j) {
      for (int i = -half; i < half; ++i) {
        if (!grid.Has(i, j) || !grid.Has(i + 1, j) || !grid.Has(i, j + 1) ||
            !grid.Has(i + 1, j + 1)) {
          continue;
        }
        const Eigen::Vector2d c = 0.25 * (grid.Pixel(i, j) + grid.Pixel(i + 1, j) +
                                          grid.Pixel(i, j + 1) + grid.Pixel(i + 1, j + 1));
        if (InsideForSampling(smoothed_, c.x(), c.y()))
          value[slot(i, j)] = SampleBilinear(smoothed_, c);
      }
    }
    const double min_diff = kMinSquareContrastFraction * options_.min_contrast;
    std::vector<char> bad(n * n, 0);
    int checked = 0, inconsistent = 0;
    for (int j = -half; j < half; ++j) {
      for (int i = -half; i < half; ++i) {
        const double v = value[slot(i, j)];
        if (std::isnan(v)) continue;
        const double sign = ((i + j) & 1) == result->dark_parity ? -1.0 : 1.0;  // dark: below
        int votes = 0, wrong = 0;
        for (const auto& [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          if (!in(i + di, j + dj)) continue;
          const double w = value[slot(i + di, j + dj)];
          if (std::isnan(w)) continue;
          ++votes;
          if (sign * (v - w) < min_diff) ++wrong;
        }
        if (votes == 0) continue;
        ++checked;
        if (2 * wrong > votes) {
          bad[slot(i, j)] = 1;
          ++inconsistent;
        }
      }
    }
    result->checked_squares = checked;
    result->inconsistent_squares = inconsistent;
    if (checked > 0 && inconsistent > kMaxInconsistentFraction * checked) return false;
    // A corner whose every complete square is inconsistent is not part of this checkerboard.
    for (const Eigen::Vector2i& q : grid.Positions()) {
      int squares = 0, bad_squares = 0;
      for (const auto& [di, dj] : {std::pair{0, 0}, {-1, 0}, {0, -1}, {-1, -1}}) {
        const int i = q.x() + di, j = q.y() + dj;
        if (!in(i, j) || std::isnan(value[slot(i, j)])) continue;
        ++squares;
        bad_squares += bad[slot(i, j)];
      }
      if (squares > 0 && bad_squares == squares) {
        owner_[grid.Candidate(q.x(), q.y())] = -1;
        grid.Erase(q.x(), q.y());
      }
    }
    RemoveIsolated(&grid);
    return true;
  }

  const std::vector<SaddleCandidate>& candidates_;
  const CandidateIndex& index_;
  const cv::Mat& smoothed_;
  const cell::Board& board_;
  const CheckerboardDetectorOptions& options_;
  std::vector<int>& owner_;
  const double tolerance_;
  int id_ = 0;
  int polarity_ = 0;
  bool seed_ok_ = false;

 public:
  // Whether the last Grow() call found a seed cross (seeds without one are cheap, not counted).
  bool last_seed_ok() const { return seed_ok_; }
};

}  // namespace

std::optional<GrownGrid> GridFromOrderedCorners(const std::vector<Eigen::Vector2d>& pixels,
                                                int cols, int rows, const cv::Mat& smoothed) {
  if (cols < 2 || rows < 2 || static_cast<int>(pixels.size()) != cols * rows) return std::nullopt;
  const Eigen::Vector2d e_i = pixels[1] - pixels[0];
  const Eigen::Vector2d e_j = pixels[cols] - pixels[0];
  const bool flip = Cross(e_i, e_j) < 0;
  GrownGrid out;
  out.grid = CornerGrid(std::max(cols, rows));
  for (int k = 0; k < cols * rows; ++k) {
    const int i = k % cols;
    const int j = flip ? rows - 1 - k / cols : k / cols;
    out.grid.Set(i, j, pixels[k], k);
  }
  // Dark squares: compare the mean of the two parities of square centres.
  double sum[2] = {0.0, 0.0};
  int count[2] = {0, 0};
  for (int j = 0; j + 1 < rows; ++j) {
    for (int i = 0; i + 1 < cols; ++i) {
      const Eigen::Vector2d c = 0.25 * (out.grid.Pixel(i, j) + out.grid.Pixel(i + 1, j) +
                                        out.grid.Pixel(i, j + 1) + out.grid.Pixel(i + 1, j + 1));
      if (!InsideForSampling(smoothed, c.x(), c.y())) continue;
      sum[(i + j) & 1] += SampleBilinear(smoothed, c);
      ++count[(i + j) & 1];
    }
  }
  if (count[0] == 0 || count[1] == 0) return std::nullopt;
  const double m0 = sum[0] / count[0], m1 = sum[1] / count[1];
  if (m0 == m1) return std::nullopt;
  out.dark_parity = m0 < m1 ? 0 : 1;
  return out;
}

double LineAngle(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::acos(std::min(1.0, std::abs(a.dot(b))));
}

std::vector<GrownGrid> GrowGrids(const std::vector<SaddleCandidate>& candidates,
                                 const cv::Mat& smoothed, const cell::Board& board,
                                 const CheckerboardDetectorOptions& options) {
  const CandidateIndex index(candidates, smoothed.cols, smoothed.rows);
  std::vector<int> owner(candidates.size(), -1);
  GridGrower grower(candidates, index, smoothed, board, options, &owner);
  std::vector<GrownGrid> grids;
  int seeds_tried = 0;
  for (int seed = 0; seed < static_cast<int>(candidates.size()) && seeds_tried < options.max_seeds;
       ++seed) {
    if (owner[seed] >= 0) continue;
    std::optional<GrownGrid> grid = grower.Grow(seed);
    if (grower.last_seed_ok()) ++seeds_tried;
    if (grid) grids.push_back(std::move(*grid));
  }
  auto by_size = [](const GrownGrid& a, const GrownGrid& b) {
    return a.grid.size() > b.grid.size();
  };
  std::stable_sort(grids.begin(), grids.end(), by_size);
  if (grids.size() > 1) {
    // Let the largest grid take over the others' corners where it reaches them.
    for (size_t k = 1; k < grids.size(); ++k) {
      for (const Eigen::Vector2i& q : grids[k].grid.Positions()) {
        owner[grids[k].grid.Candidate(q.x(), q.y())] = -1;
      }
    }
    grower.Absorb(&grids[0]);
    std::vector<GrownGrid> kept = {std::move(grids[0])};
    for (size_t k = 1; k < grids.size(); ++k) {
      bool absorbed = false;
      for (const Eigen::Vector2i& q : grids[k].grid.Positions()) {
        absorbed = absorbed || owner[grids[k].grid.Candidate(q.x(), q.y())] >= 0;
      }
      if (absorbed) continue;
      for (const Eigen::Vector2i& q : grids[k].grid.Positions()) {
        owner[grids[k].grid.Candidate(q.x(), q.y())] = grids[k].id;
      }
      kept.push_back(std::move(grids[k]));
    }
    grids = std::move(kept);
    std::stable_sort(grids.begin(), grids.end(), by_size);
  }
  return grids;
}

}  // namespace pickplace::calib::internal
