// The cell's solids: every part of the lab cell is there once, where the cell file puts it, and
// shapes move between frames without changing.
#include "pickplace/cell/cell_solids.h"

#include <gtest/gtest.h>

#include <random>

#include "pickplace/testing/test_support.h"

namespace pickplace::cell {
namespace {

using Eigen::Vector3d;

TEST(CellSolidsTest, EveryBinIsAFloorFourWallsAndALabel) {
  const WorkCell cell = LoadWorkCell("");
  const std::vector<CellSolid> solids = CellSolids(cell);
  ASSERT_FALSE(cell.bins.empty());
  for (int b = 0; b < static_cast<int>(cell.bins.size()); ++b) {
    int floors = 0, walls = 0, labels = 0;
    for (const CellSolid& s : solids) {
      if (s.bin != b) continue;
      floors += s.kind == SolidKind::kBinFloor;
      walls += s.kind == SolidKind::kBinWall;
      labels += s.kind == SolidKind::kBinLabel;
      // Every part stands on the table, inside the bin's footprint grown by the label.
      const Eigen::AlignedBox3d box = BoundingBox(s.shape);
      const Bin& bin = cell.bins[b];
      const double reach = 0.5 * bin.size_mm.head<2>().maxCoeff() + kBinLabelThicknessMm;
      EXPECT_GE(box.min().z(), cell.table_z_mm - 1e-9) << s.name;
      EXPECT_LE(box.max().z(), cell.table_z_mm + bin.size_mm.z() + 1e-9) << s.name;
      EXPECT_LE((box.center().head<2>() - bin.center_mm).norm(), reach + 1e-9) << s.name;
    }
    EXPECT_EQ(floors, 1);
    EXPECT_EQ(walls, 4);
    EXPECT_EQ(labels, 1);
  }
  int tables = 0, plates = 0, obstacles = 0;
  for (const CellSolid& s : solids) {
    tables += s.kind == SolidKind::kTable;
    plates += s.kind == SolidKind::kPlate;
    obstacles += s.kind == SolidKind::kObstacle;
  }
  EXPECT_EQ(tables, 1);
  EXPECT_EQ(plates, 1);
  EXPECT_EQ(obstacles, static_cast<int>(cell.obstacles.size()));
}

TEST(CellSolidsTest, LabelsFaceTheCamera) {
  const WorkCell cell = LoadWorkCell("");
  for (const CellSolid& s : CellSolids(cell)) {
    if (s.kind != SolidKind::kBinLabel) continue;
    const Bin& bin = cell.bins[s.bin];
    const Vector3d label = std::get<Box>(s.shape).frame_T_box.translation();
    const Eigen::Vector2d out = label.head<2>() - bin.center_mm;
    const Eigen::Vector2d to_camera = cell.base_T_camera.translation().head<2>() - bin.center_mm;
    EXPECT_GT(out.dot(to_camera), 0.0) << s.name;
  }
}

TEST(ShapesTest, TransformedShapesKeepTheirPointsAndRoundTrip) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    t.translation() = 100.0 * Vector3d(u(rng), u(rng), u(rng));
    const Vector3d a = 50.0 * Vector3d(u(rng), u(rng), u(rng));
    const Vector3d b = 50.0 * Vector3d(u(rng), u(rng), u(rng));
    const Cylinder cyl = Cylinder::Between(a, b, 5.0);
    EXPECT_LT((cyl.EndA() - a).norm(), 1e-9);
    EXPECT_LT((cyl.EndB() - b).norm(), 1e-9);
    const auto moved = std::get<Cylinder>(Transformed(t, cyl));
    EXPECT_LT((moved.EndA() - t * a).norm(), 1e-9);
    EXPECT_LT((moved.EndB() - t * b).norm(), 1e-9);
    const HalfSpace h{Vector3d(u(rng), u(rng), u(rng)).normalized(), 10.0 * u(rng)};
    const auto h2 = std::get<HalfSpace>(Transformed(t.inverse(), Transformed(t, h)));
    EXPECT_LT((h2.normal - h.normal).norm(), 1e-12);
    EXPECT_NEAR(h2.offset, h.offset, 1e-9);
    // A point on the plane stays on it.
    const Vector3d on = h.offset * h.normal;
    const auto h1 = std::get<HalfSpace>(Transformed(t, h));
    EXPECT_NEAR(h1.normal.dot(t * on), h1.offset, 1e-9);
  }
}

}  // namespace
}  // namespace pickplace::cell
