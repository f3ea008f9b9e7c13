// Where released balls land in the lab cell: known answers for the documented cases (into a bin,
// off a rim either way, onto the board or the table) and, over many random release points, the
// invariant that a resting ball lies on a surface and never in a bin's wall.
#include "pickplace/sim/ball_drop.h"

#include <gtest/gtest.h>

#include <random>

#include "arm_test_support.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::sim {
namespace {

constexpr double kR = 10.0;     // the lab's balls [mm]
constexpr double kHigh = 60.0;  // release height, above every rim [mm]

const cell::WorkCell& Cell() { return testing::Cell(); }
const cell::Bin& Red() { return *Cell().FindBin("red"); }

double FloorZ(const cell::Bin& bin) { return Cell().table_z_mm + bin.wall_mm + kR; }

// Whether the disc of radius r at c overlaps the rectangle centre +- half.
bool Overlaps(const Eigen::Vector2d& c, double r, const Eigen::Vector2d& center,
              const Eigen::Vector2d& half) {
  const Eigen::Vector2d d = (c - center).cwiseAbs() - half;
  return d.cwiseMax(0.0).squaredNorm() < r * r - 1e-9;
}

TEST(BallDropTest, IntoABinWhenItFits) {
  const Eigen::Vector3d p(Red().center_mm.x() + 3.0, Red().center_mm.y() - 2.0, kHigh);
  const BallRest rest = DropBall(Cell(), p, kR);
  EXPECT_EQ(rest.landing, Landing::kBin);
  EXPECT_EQ(Cell().bins[rest.bin].color, "red");
  EXPECT_FALSE(rest.rolled_in);
  EXPECT_EQ(rest.p_base.head<2>(), p.head<2>());
  EXPECT_DOUBLE_EQ(rest.p_base.z(), FloorZ(Red()));
  EXPECT_EQ(rest.Describe(Cell()), "bin red");
}

TEST(BallDropTest, OverTheRimItRollsToTheSideItIsMostlyOver) {
  const cell::Bin& bin = Red();
  const double inner = 0.5 * bin.size_mm.y() - bin.wall_mm;  // 14 mm
  // Centre 10 mm in from the centre towards -y: the ball overhangs the -y wall's top but is
  // mostly inside: it rolls in, just clear of the wall.
  const Eigen::Vector3d in(bin.center_mm.x(), bin.center_mm.y() - 10.0, kHigh);
  const BallRest a = DropBall(Cell(), in, kR);
  EXPECT_EQ(a.landing, Landing::kBin);
  EXPECT_TRUE(a.rolled_in);
  EXPECT_NEAR(a.p_base.y(), bin.center_mm.y() - (inner - kR), 1e-9);
  EXPECT_DOUBLE_EQ(a.p_base.z(), FloorZ(bin));
  EXPECT_EQ(a.Describe(Cell()), "bin red (rolled in off its rim)");
  // Centre just beyond the -y wall's midline: off to the outside, onto the table.
  const double outer = 0.5 * bin.size_mm.y();
  const Eigen::Vector3d out(bin.center_mm.x(), bin.center_mm.y() - outer + 0.4 * bin.wall_mm,
                            kHigh);
  const BallRest b = DropBall(Cell(), out, kR);
  EXPECT_EQ(b.landing, Landing::kTable);
  EXPECT_EQ(Cell().bins[b.rolled_off_bin].color, "red");
  EXPECT_NEAR(b.p_base.y(), bin.center_mm.y() - outer - kR, 1e-9);
  EXPECT_DOUBLE_EQ(b.p_base.z(), Cell().table_z_mm + kR);
  EXPECT_EQ(b.Describe(Cell()), "table (rolled off bin red's rim)");
  // Off the +y wall (towards the board) it lands on the board.
  const Eigen::Vector3d board_side(bin.center_mm.x(), bin.center_mm.y() + outer - 0.4 * bin.wall_mm,
                                   kHigh);
  const BallRest c = DropBall(Cell(), board_side, kR);
  EXPECT_EQ(c.landing, Landing::kBoard);
  EXPECT_NEAR(c.p_base.z(), kR, 1e-9);  // the board's face is z = 0
}

TEST(BallDropTest, BetweenTwoBinsItEndsInOne) {
  // The red and orange bins stand 1 mm apart; a ball over the gap ends inside one of them.
  const cell::Bin& orange = *Cell().FindBin("orange");
  const double gap_x = 0.5 * (Red().center_mm.x() + 0.5 * Red().size_mm.x() + orange.center_mm.x() -
                              0.5 * orange.size_mm.x());
  const BallRest rest = DropBall(Cell(), Eigen::Vector3d(gap_x, Red().center_mm.y(), kHigh), kR);
  ASSERT_EQ(rest.landing, Landing::kBin);
  EXPECT_TRUE(rest.rolled_in);
  EXPECT_DOUBLE_EQ(rest.p_base.z(), FloorZ(Cell().bins[rest.bin]));
}

TEST(BallDropTest, OntoTheBoardOrTheTable) {
  const Eigen::Vector3d over_board =
      Cell().BallOnBoard(100.0, 80.0, kR) + Eigen::Vector3d(0, 0, 40);
  const BallRest a = DropBall(Cell(), over_board, kR);
  EXPECT_EQ(a.landing, Landing::kBoard);
  EXPECT_LT((a.p_base - Cell().BallOnBoard(100.0, 80.0, kR)).norm(), 1e-9);
  const Eigen::Vector3d beyond(-120.0, 0.0, 50.0);  // behind the base, off the plate
  const BallRest b = DropBall(Cell(), beyond, kR);
  EXPECT_EQ(b.landing, Landing::kTable);
  EXPECT_EQ(b.p_base, Eigen::Vector3d(-120.0, 0.0, Cell().table_z_mm + kR));
}

TEST(BallDropTest, RestingBallsLieOnASurfaceAndNeverInAWall) {
  const uint64_t seed = pickplace::testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(-80.0, 220.0), y(-210.0, 210.0), z(40.0, 100.0);
  const Eigen::Isometry3d board_T_base = Cell().base_T_board.inverse();
  int in_bins = 0, rolled = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    const BallRest rest = DropBall(Cell(), p, kR);
    const Eigen::Vector2d c = rest.p_base.head<2>();
    if (rest.landing == Landing::kBin) {
      ++in_bins;
      const cell::Bin& bin = Cell().bins[rest.bin];
      const Eigen::Vector2d inner_half =
          0.5 * bin.size_mm.head<2>() - Eigen::Vector2d::Constant(bin.wall_mm);
      EXPECT_TRUE(((c - bin.center_mm).cwiseAbs().array() <= inner_half.array() - kR + 1e-9).all());
      EXPECT_DOUBLE_EQ(rest.p_base.z(), FloorZ(bin));
    } else {
      for (const cell::Bin& bin : Cell().bins) {
        EXPECT_FALSE(Overlaps(c, kR, bin.center_mm, 0.5 * bin.size_mm.head<2>())) << bin.color;
      }
      const Eigen::Vector3d q = board_T_base * rest.p_base;
      const bool over_plate = (q.head<2>().array() > Cell().plate.min_mm.array()).all() &&
                              (q.head<2>().array() < Cell().plate.max_mm.array()).all();
      EXPECT_EQ(rest.landing == Landing::kBoard, over_plate);
      EXPECT_NEAR(rest.p_base.z(), over_plate ? kR : Cell().table_z_mm + kR, 1e-9);
    }
    rolled += rest.rolled_in || rest.rolled_off_bin >= 0;
    // A ball that fits inside a bin's walls falls straight down.
    for (int b = 0; b < static_cast<int>(Cell().bins.size()); ++b) {
      const cell::Bin& bin = Cell().bins[b];
      const Eigen::Vector2d inner_half =
          0.5 * bin.size_mm.head<2>() - Eigen::Vector2d::Constant(bin.wall_mm);
      if (((p.head<2>() - bin.center_mm).cwiseAbs().array() <= inner_half.array() - kR).all()) {
        EXPECT_EQ(rest.bin, b);
        EXPECT_EQ(c, p.head<2>());
      }
    }
  }
  // The random points covered the bins and their rims.
  EXPECT_GT(in_bins, 20);
  EXPECT_GT(rolled, 20);
}

}  // namespace
}  // namespace pickplace::sim
