#include "pickplace/sim/ball_drop.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace pickplace::sim {
namespace {

// A ball that rolls off one rim may land on a neighbour's: drops are followed this many times.
constexpr int kMaxDrops = 4;

// An axis-aligned rectangle in some x-y frame [mm].
struct Rect {
  Eigen::Vector2d lo, hi;
  bool Contains(const Eigen::Vector2d& p) const {
    return (p.array() > lo.array()).all() && (p.array() < hi.array()).all();
  }
  // Whether the disc of radius r at c overlaps the rectangle (open sets: touching is not).
  bool Overlaps(const Eigen::Vector2d& c, double r) const {
    const Eigen::Vector2d nearest = c.cwiseMax(lo).cwiseMin(hi);
    return (c - nearest).squaredNorm() < r * r;
  }
  // Whether the disc fits inside.
  bool Holds(const Eigen::Vector2d& c, double r) const {
    return (c.array() - r >= lo.array()).all() && (c.array() + r <= hi.array()).all();
  }
  // The disc's centre moved the shortest way so that it no longer overlaps (one axis).
  Eigen::Vector2d PushOut(const Eigen::Vector2d& c, double r) const {
    const std::array<double, 4> moves = {lo.x() - r - c.x(), hi.x() + r - c.x(), lo.y() - r - c.y(),
                                         hi.y() + r - c.y()};
    int best = 0;
    for (int i = 1; i < 4; ++i) {
      if (std::abs(moves[i]) < std::abs(moves[best])) best = i;
    }
    Eigen::Vector2d out = c;
    out[best / 2] += moves[best];
    return out;
  }
  // The centre moved so that the disc fits inside (the middle where it cannot).
  Eigen::Vector2d PullIn(const Eigen::Vector2d& c, double r) const {
    Eigen::Vector2d out;
    for (int i = 0; i < 2; ++i) {
      const double a = lo[i] + r, b = hi[i] - r;
      out[i] = a <= b ? std::clamp(c[i], a, b) : 0.5 * (lo[i] + hi[i]);
    }
    return out;
  }
};

Rect Outer(const cell::Bin& bin) {
  const Eigen::Vector2d half = 0.5 * bin.size_mm.head<2>();
  return {bin.center_mm - half, bin.center_mm + half};
}

Rect Shrunk(const Rect& r, double by) {
  return {r.lo + Eigen::Vector2d::Constant(by), r.hi - Eigen::Vector2d::Constant(by)};
}

// Lands on the board or the table below `p`, ignoring the bins.
BallRest Ground(const cell::WorkCell& cell, Eigen::Vector3d p, double r) {
  const Eigen::Vector3d q_board = cell.base_T_board.inverse() * p;
  const Rect plate{cell.plate.min_mm, cell.plate.max_mm};
  BallRest rest;
  if (plate.Contains(q_board.head<2>())) {
    rest.landing = Landing::kBoard;
    rest.p_base = cell.BallOnBoard(q_board.x(), q_board.y(), r);
    return rest;
  }
  if (plate.Overlaps(q_board.head<2>(), r)) {
    const Eigen::Vector2d off = plate.PushOut(q_board.head<2>(), r);
    p = cell.base_T_board * Eigen::Vector3d(off.x(), off.y(), q_board.z());
  }
  rest.landing = Landing::kTable;
  rest.p_base = Eigen::Vector3d(p.x(), p.y(), cell.table_z_mm + r);
  return rest;
}

}  // namespace

const char* ToString(Landing landing) {
  switch (landing) {
    case Landing::kBoard:
      return "board";
    case Landing::kTable:
      return "table";
    case Landing::kBin:
      return "bin";
  }
  return "?";
}

std::string BallRest::Describe(const cell::WorkCell& cell) const {
  const auto bin_name = [&](int b) {
    return b >= 0 && b < static_cast<int>(cell.bins.size()) ? "bin " + cell.bins[b].color
                                                            : std::string("bin ?");
  };
  std::string text = landing == Landing::kBin ? bin_name(bin) : ToString(landing);
  if (rolled_in) text += " (rolled in off its rim)";
  if (rolled_off_bin >= 0) text += fmt::format(" (rolled off {}'s rim)", bin_name(rolled_off_bin));
  return text;
}

BallRest DropBall(const cell::WorkCell& cell, const Eigen::Vector3d& p_release, double radius_mm) {
  const double r = radius_mm;
  Eigen::Vector3d p = p_release;
  int rolled_off = -1;
  for (int drop = 0; drop < kMaxDrops; ++drop) {
    int hit = -1;
    for (int b = 0; b < static_cast<int>(cell.bins.size()); ++b) {
      if (b != rolled_off && Outer(cell.bins[b]).Overlaps(p.head<2>(), r)) {
        hit = b;
        break;
      }
    }
    if (hit < 0) break;
    const cell::Bin& bin = cell.bins[hit];
    const Rect outer = Outer(bin);
    const Rect inner = Shrunk(outer, bin.wall_mm);
    const double floor_z = cell.table_z_mm + bin.wall_mm;
    const double rim_z = cell.table_z_mm + bin.size_mm.z();
    BallRest rest;
    rest.landing = Landing::kBin;
    rest.bin = hit;
    rest.rolled_off_bin = rolled_off;
    if (inner.Holds(p.head<2>(), r)) {
      rest.p_base = Eigen::Vector3d(p.x(), p.y(), floor_z + r);
      return rest;
    }
    if (Shrunk(outer, 0.5 * bin.wall_mm).Contains(p.head<2>())) {
      // Mostly inside the wall: in, just clear of the walls. Only a ball coming from above the
      // rim rolled over it; one already lower was inside and merely touched a wall.
      const Eigen::Vector2d in = inner.PullIn(p.head<2>(), r);
      rest.p_base = Eigen::Vector3d(in.x(), in.y(), floor_z + r);
      rest.rolled_in = p.z() - r >= rim_z;
      return rest;
    }
    // Mostly outside: off the rim, then down from there.
    const Eigen::Vector2d out = outer.PushOut(p.head<2>(), r);
    p = Eigen::Vector3d(out.x(), out.y(), std::max(p.z(), rim_z + r));
    rolled_off = hit;
  }
  BallRest rest = Ground(cell, p, r);
  rest.rolled_off_bin = rolled_off;
  return rest;
}

}  // namespace pickplace::sim
