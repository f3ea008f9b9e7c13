#include "pickplace/cell/work_cell.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"

namespace pickplace::cell {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string BuiltinCellText() { return std::string(*FindBuiltinConfig("lab_cell.yaml")); }

WorkCell FromText(const std::string& text) {
  return ReadWorkCell(YamlNode::LoadString(text, "cell.yaml"), {});
}

TEST(WorkCellTest, BuiltinLabCellMatchesTheLabCodeAndMatlab) {
  const WorkCell cell = LoadWorkCell("");
  EXPECT_EQ(cell.board.ToString(), "7x10@25mm+15mm");
  // Our board origin is MATLAB's (0, -50): the lab code's (50, -100) shifted by two rows.
  EXPECT_TRUE(cell.base_T_board.translation().isApprox(Eigen::Vector3d(0, -100, 0)));
  EXPECT_TRUE(
      (cell.base_T_board.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(
      (cell.base_T_board.linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));
  // The camera is 262 mm above the board, beyond its far edge, looking down at the arm.
  EXPECT_NEAR(cell.base_T_camera.translation().z(), 262.17, 0.01);
  EXPECT_GT(cell.base_T_camera.translation().x(), 150.0);
  EXPECT_LT((cell.base_T_camera.linear() * Eigen::Vector3d::UnitZ()).z(), -0.85);
  EXPECT_EQ(cell.camera.width(), 800);
  EXPECT_EQ(cell.camera.model_name(), "scaramuzza");
  // The bins as the file lists them, read from its YAML alone: each one loaded, in order.
  const YamlNode file_bins = YamlNode::LoadString(BuiltinCellText(), "lab_cell.yaml")["bins"];
  ASSERT_EQ(cell.bins.size(), file_bins.SequenceSize());
  ASSERT_FALSE(cell.bins.empty());
  for (size_t i = 0; i < cell.bins.size(); ++i) {
    const Bin& bin = cell.bins[i];
    EXPECT_EQ(bin.color, file_bins.At(i)["color"].AsString());
    EXPECT_EQ(bin.center_mm, file_bins.At(i)["center_mm"].AsVector<2>()) << bin.color;
    EXPECT_FALSE(cell.IsOverBoard({bin.center_mm.x(), bin.center_mm.y(), 0.0})) << bin.color;
    EXPECT_EQ(cell.FindBin(bin.color), &bin) << bin.color << ": one bin per colour";
  }
  EXPECT_DOUBLE_EQ(cell.BallRadius("red"), 10.0);
  EXPECT_DOUBLE_EQ(cell.BallRadius("unknown colour"), cell.default_ball_radius_mm);
  EXPECT_EQ(cell.FindBin("black"), nullptr);
  // A ball on corner (8, 5) rests on the board, 10 mm up.
  const Eigen::Vector3d p = cell.BallOnBoard(200, 125, 10);
  EXPECT_TRUE(p.isApprox(Eigen::Vector3d(125, 100, 10)));
  EXPECT_TRUE(cell.IsOverBoard(p));
}

TEST(WorkCellTest, WriteThenReadGivesTheSameCell) {
  const WorkCell cell = LoadWorkCell("");
  const fs::path path =
      fs::temp_directory_path() / ("work_cell_test_" + std::to_string(::getpid()) + ".yaml");
  WriteWorkCellFile(path, cell);
  const WorkCell back = ReadWorkCellFile(path);
  fs::remove(path);
  EXPECT_EQ(back.camera.params(), cell.camera.params());
  EXPECT_TRUE(back.base_T_camera.isApprox(cell.base_T_camera, 1e-14));
  ASSERT_EQ(back.obstacles.size(), cell.obstacles.size());
  for (size_t i = 0; i < cell.obstacles.size(); ++i) {
    EXPECT_EQ(back.obstacles[i].name, cell.obstacles[i].name);
    EXPECT_EQ(back.obstacles[i].shape, cell.obstacles[i].shape);
    EXPECT_EQ(back.obstacles[i].size_mm, cell.obstacles[i].size_mm);
    EXPECT_EQ(back.obstacles[i].radius_mm, cell.obstacles[i].radius_mm);
  }
  EXPECT_EQ(back.bins.size(), cell.bins.size());
  EXPECT_EQ(back.plate.max_mm, cell.plate.max_mm);
  ASSERT_TRUE(cell.tictactoe.has_value());
  ASSERT_TRUE(back.tictactoe.has_value());
  EXPECT_EQ(back.tictactoe->origin_square, cell.tictactoe->origin_square);
  EXPECT_EQ(back.tictactoe->cell_squares, cell.tictactoe->cell_squares);
  EXPECT_EQ(back.tictactoe->person_color, cell.tictactoe->person_color);
  EXPECT_EQ(back.tictactoe->robot_color, cell.tictactoe->robot_color);
  EXPECT_EQ(back.tictactoe->supply_squares, cell.tictactoe->supply_squares);
}

TEST(WorkCellTest, TheTicTacToeGridMapsCellsToSquares) {
  const WorkCell cell = LoadWorkCell("");
  ASSERT_TRUE(cell.tictactoe.has_value());
  const TicTacToeLayout& t = *cell.tictactoe;
  const double s = cell.board.square_mm;
  // Cell 0 is square [4, 4] (board x and y 75..100), cell 8 square [6, 6].
  EXPECT_TRUE(t.CellCenter(cell.board, 0).isApprox(Eigen::Vector2d(87.5, 87.5)));
  EXPECT_TRUE(t.CellCenter(cell.board, 5).isApprox(Eigen::Vector2d(137.5, 112.5)));
  EXPECT_TRUE(t.CellCenter(cell.board, 8).isApprox(Eigen::Vector2d(137.5, 137.5)));
  for (int c = 0; c < 9; ++c) {
    const Eigen::Vector2d centre = t.CellCenter(cell.board, c);
    EXPECT_EQ(t.CellAt(cell.board, centre), c);
    // Anywhere inside the cell's square is that cell.
    EXPECT_EQ(t.CellAt(cell.board, centre + Eigen::Vector2d(0.49 * s, -0.49 * s)), c);
  }
  EXPECT_EQ(t.CellAt(cell.board, Eigen::Vector2d(74.9, 90.0)), -1);
  EXPECT_EQ(t.CellAt(cell.board, Eigen::Vector2d(150.0, 90.0)), -1);
  EXPECT_EQ(t.CellAt(cell.board, Eigen::Vector2d(100.0, 150.1)), -1);
  EXPECT_TRUE(t.InGrid({6, 6}));
  EXPECT_FALSE(t.InGrid({7, 6}));
  // Two squares per cell: cell 4 spans squares [6, 6]..[7, 7].
  TicTacToeLayout big = t;
  big.cell_squares = 2;
  EXPECT_TRUE(big.CellCenter(cell.board, 4).isApprox(Eigen::Vector2d(150.0, 150.0)));
  EXPECT_EQ(big.CellAt(cell.board, Eigen::Vector2d(126.0, 174.0)), 4);
  // Supply squares lie off the grid, on the board.
  ASSERT_GE(t.supply_squares.size(), 5u);
  for (int i = 0; i < static_cast<int>(t.supply_squares.size()); ++i) {
    const Eigen::Vector2d p = t.SupplyCenter(cell.board, i);
    EXPECT_EQ(t.CellAt(cell.board, p), -1) << i;
    EXPECT_TRUE(cell.IsOverBoard(cell.BallOnBoard(p.x(), p.y(), 10.0))) << i;
  }
}

TEST(WorkCellTest, BadFilesNameTheFieldAndValue) {
  const std::string good = BuiltinCellText();
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& what) {
    std::string text = good;
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try {
      FromText(text);
      ADD_FAILURE() << "no error for " << to;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
      EXPECT_THAT(e.what(), HasSubstr("cell.yaml"));
    }
  };
  expect_error("table_z_mm: -6", "table_z_mm: .nan", "table_z_mm");
  expect_error("table_z_mm: -6", "table_zz_mm: -6", "unknown key 'table_zz_mm'");
  expect_error("shape: cylinder", "shape: cone", "unknown shape 'cone'");
  expect_error("radius_mm: 12\n", "radius_mm: -12\n", "obstacles[1].radius_mm");
  expect_error("color: orange", "color: red", "two bins for colour 'red'");
  expect_error("camera: lab_camera.yaml", "camera: no_such_camera.yaml", "no_such_camera.yaml");
  expect_error("- [0, 0, -1, 0]", "- [0, 0, -2, 0]", "base_T_board");
  expect_error("max_mm: [275, 185]", "max_mm: [200, 185]", "must contain the printed board");
  expect_error("version: 2", "version: 3", "version");
  expect_error("version: 2", "version: 0", "version");
  // A version-1 correction used another spline form: refused, not reinterpreted.
  expect_error("version: 2",
               "version: 1\nradial_correction: {center_px: [400, 300], max_radius_px: 500, "
               "coefficients_px: [0.1, 0.2, 0.1, 0.0]}",
               "radial_correction");
  expect_error("{default: 10}", "{default: 10, red: 0}", "ball_radius_mm.red");
  expect_error("{default: 10}", "{default: .nan}", "ball_radius_mm.default");
  expect_error("origin_square: [4, 4]", "origin_square: [8, 4]", "tictactoe.origin_square [8, 4]");
  expect_error("origin_square: [4, 4]", "origin_square: [4.5, 4]", "tictactoe.origin_square");
  expect_error("cell_squares: 1", "cell_squares: 0", "tictactoe.cell_squares");
  expect_error("cell_squares: 1", "cell_squares: 2", "must lie on the board");
  expect_error("cell_squares: 1", "cell_square: 1", "unknown key 'cell_square'");
  expect_error("person_color: blue", "person_color: red", "both 'red'");
  expect_error("[[8, 5], [8, 3]", "[[5, 5], [8, 3]",
               "tictactoe.supply_squares[0]: square [5, 5] lies in the grid");
  expect_error("[[8, 5], [8, 3]", "[[8, 5], [8, 5]",
               "tictactoe.supply_squares[1]: square [8, 5] is listed twice");
  expect_error("[[8, 5], [8, 3]", "[[10, 5], [8, 3]",
               "tictactoe.supply_squares[0]: square [10, 5] is not on the board");
  expect_error("[[8, 5], [8, 3], ", "[[8, 5], ", "tictactoe.supply_squares: 4 squares");
}

TEST(WorkCellTest, CameraCanBeInlineOrNextToTheFile) {
  const WorkCell cell = LoadWorkCell("");
  const fs::path dir = fs::temp_directory_path() / ("work_cell_dir_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string text = BuiltinCellText();
  const std::string camera_line = "camera: lab_camera.yaml";
  text.replace(text.find(camera_line), camera_line.size(), "camera: my_camera.yaml");
  WriteFileAtomically(dir / "cell.yaml", text);
  WriteFileAtomically(dir / "my_camera.yaml", std::string(*FindBuiltinConfig("lab_camera.yaml")));
  EXPECT_EQ(ReadWorkCellFile(dir / "cell.yaml").camera.params(), cell.camera.params());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace pickplace::cell
