#include "pickplace/cell/work_cell.h"

#include <fmt/format.h>
#include <cmath>
#include <functional>
#include <set>

#include "pickplace/camera/camera_io.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/embedded_files.h"
#include "pickplace/core/error.h"

namespace pickplace::cell {
namespace {

// Version 2: the radial correction's spline ends in implicit zero coefficients at
// max_radius_px (version 1 held it constant beyond). Version-1 files without a correction read
// the same, so they are still accepted.
constexpr int kFormatVersion = 2;
constexpr int kOldestReadableVersion = 1;
constexpr std::string_view kBuiltinCell = "lab_cell.yaml";
// Largest plausible length in a cell file [mm]; larger values are unit mistakes (m vs mm).
constexpr double kMaxLengthMm = 1e5;
// Largest plausible square index in a cell file.
constexpr double kMaxSquares = 1e4;

// Rejects keys of `node` not in `known`, naming the key and the valid ones.
void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    bool found = false;
    for (std::string_view k : known) found = found || key == k;
    if (!found) {
      node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
    }
  }
}

double Length(const YamlNode& node) { return node.AsDoubleInRange(-kMaxLengthMm, kMaxLengthMm); }
double PositiveLength(const YamlNode& node) {
  const double v = node.AsDoubleInRange(0.0, kMaxLengthMm);
  if (!(v > 0.0)) node.Fail(fmt::format("must be > 0, got {}", v));
  return v;
}

Eigen::Vector2d ReadVector2(const YamlNode& node) {
  const Eigen::Vector2d v = node.AsVector<2>();
  for (int i = 0; i < 2; ++i) {
    if (std::abs(v[i]) > kMaxLengthMm)
      node.Fail(fmt::format("value {} is not a length in mm", v[i]));
  }
  return v;
}

Eigen::Vector3d ReadPositive3(const YamlNode& node) {
  const Eigen::Vector3d v = node.AsVector<3>();
  for (int i = 0; i < 3; ++i) {
    if (!(v[i] > 0.0) || v[i] > kMaxLengthMm) {
      node.Fail(fmt::format("every size must be in (0, {}] mm, got {}", kMaxLengthMm, v[i]));
    }
  }
  return v;
}

// A board square [column, row]: two whole numbers.
Eigen::Vector2i ReadSquare(const YamlNode& node) {
  const Eigen::Vector2d v = node.AsVector<2>();
  Eigen::Vector2i square;
  for (int i = 0; i < 2; ++i) {
    if (v[i] != std::round(v[i]) || std::abs(v[i]) > kMaxSquares) {
      node.Fail(fmt::format("a square is [column, row] in whole squares, got {}", v[i]));
    }
    square[i] = static_cast<int>(v[i]);
  }
  return square;
}

void EmitSquare(YAML::Emitter& out, const Eigen::Vector2i& square) {
  out << YAML::Flow << YAML::BeginSeq << square.x() << square.y() << YAML::EndSeq;
}

// The centre of board square [c, r] in the board frame (board.h's square numbering) [mm].
Eigen::Vector2d SquareCenter(const Board& board, const Eigen::Vector2d& square) {
  return (square.array() - 0.5).matrix() * board.square_mm;
}

TicTacToeLayout ReadTicTacToe(const YamlNode& node) {
  CheckKeys(node,
            {"origin_square", "cell_squares", "person_color", "robot_color", "supply_squares"});
  TicTacToeLayout t;
  t.origin_square = ReadSquare(node["origin_square"]);
  t.cell_squares = node["cell_squares"].AsInt();
  t.person_color = node["person_color"].AsString();
  t.robot_color = node["robot_color"].AsString();
  const YamlNode supply = node["supply_squares"];
  for (size_t i = 0; i < supply.SequenceSize(); ++i) {
    t.supply_squares.push_back(ReadSquare(supply.At(i)));
  }
  return t;
}

void ValidateTicTacToe(const TicTacToeLayout& t, const Board& board,
                       const std::function<void(const std::string&)>& fail) {
  const auto sq = [](const Eigen::Vector2i& s) { return fmt::format("[{}, {}]", s.x(), s.y()); };
  if (t.cell_squares < 1) {
    fail(fmt::format("tictactoe.cell_squares must be >= 1, got {}", t.cell_squares));
  }
  const Eigen::Vector2i far = t.origin_square + Eigen::Vector2i::Constant(3 * t.cell_squares - 1);
  if ((t.origin_square.array() < 0).any() || far.x() >= board.squares_cols ||
      far.y() >= board.squares_rows) {
    fail(fmt::format(
        "tictactoe.origin_square {}: the grid's squares {}..{} must lie on the board's {} x {} "
        "squares (columns 0..{}, rows 0..{})",
        sq(t.origin_square), sq(t.origin_square), sq(far), board.squares_rows, board.squares_cols,
        board.squares_cols - 1, board.squares_rows - 1));
  }
  if (t.person_color.empty()) fail("tictactoe.person_color must name a colour class");
  if (t.robot_color.empty()) fail("tictactoe.robot_color must name a colour class");
  if (t.person_color == t.robot_color) {
    fail(fmt::format("tictactoe: person_color and robot_color are both '{}'", t.robot_color));
  }
  if (static_cast<int>(t.supply_squares.size()) < TicTacToeLayout::kMaxRobotPieces) {
    fail(fmt::format("tictactoe.supply_squares: {} squares, the robot places up to {} pieces",
                     t.supply_squares.size(), TicTacToeLayout::kMaxRobotPieces));
  }
  for (size_t i = 0; i < t.supply_squares.size(); ++i) {
    const Eigen::Vector2i& s = t.supply_squares[i];
    if ((s.array() < 0).any() || s.x() >= board.squares_cols || s.y() >= board.squares_rows) {
      fail(fmt::format("tictactoe.supply_squares[{}]: square {} is not on the board", i, sq(s)));
    }
    if (t.InGrid(s)) {
      fail(fmt::format("tictactoe.supply_squares[{}]: square {} lies in the grid ({}..{})", i,
                       sq(s), sq(t.origin_square), sq(far)));
    }
    for (size_t j = 0; j < i; ++j) {
      if (t.supply_squares[j] == s) {
        fail(fmt::format("tictactoe.supply_squares[{}]: square {} is listed twice", i, sq(s)));
      }
    }
  }
}

ObstacleShape ParseShape(const YamlNode& node) {
  const std::string s = node.AsString();
  for (ObstacleShape shape :
       {ObstacleShape::kBox, ObstacleShape::kCylinder, ObstacleShape::kSphere}) {
    if (s == ObstacleShapeName(shape)) return shape;
  }
  node.Fail(fmt::format("unknown shape '{}' (known: box, cylinder, sphere)", s));
}

camera::Camera ReadCameraEntry(const YamlNode& node, const std::filesystem::path& base_dir) {
  if (node.IsMap()) return camera::ReadCamera(node);
  const std::string name = node.AsString();
  std::error_code ec;
  const std::filesystem::path local = base_dir / name;
  if (!base_dir.empty() && std::filesystem::is_regular_file(local, ec)) {
    return camera::ReadCameraFile(local);
  }
  if (const auto text = FindBuiltinConfig(name)) {
    return camera::ReadCamera(YamlNode::LoadString(std::string(*text), "<builtin>/" + name));
  }
  node.Fail(fmt::format("camera file '{}' not found next to the cell file nor built in", name));
}

}  // namespace

std::string_view ObstacleShapeName(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::kBox:
      return "box";
    case ObstacleShape::kCylinder:
      return "cylinder";
    case ObstacleShape::kSphere:
      return "sphere";
  }
  return "unknown";
}

double WorkCell::BallRadius(std::string_view color) const {
  const auto it = ball_radius_mm.find(std::string(color));
  return it != ball_radius_mm.end() ? it->second : default_ball_radius_mm;
}

const Bin* WorkCell::FindBin(std::string_view color) const {
  for (const Bin& bin : bins) {
    if (bin.color == color) return &bin;
  }
  return nullptr;
}

bool WorkCell::IsOverBoard(const Eigen::Vector3d& p_base) const {
  const Eigen::Vector3d p_board = base_T_board.inverse() * p_base;
  // The squares span one square beyond the outer inner corners on every side.
  const double s = board.square_mm;
  return p_board.x() >= -s && p_board.x() <= board.InnerCols() * s && p_board.y() >= -s &&
         p_board.y() <= board.InnerRows() * s;
}

Eigen::Vector3d WorkCell::BallOnBoard(double x_mm, double y_mm, double radius_mm) const {
  // Board z runs into the board, so the ball's centre is at z = -radius.
  return base_T_board * Eigen::Vector3d(x_mm, y_mm, -radius_mm);
}

Eigen::Vector2d TicTacToeLayout::CellCenter(const Board& board, int cell) const {
  const Eigen::Vector2d offset((cell % 3 + 0.5) * cell_squares, (cell / 3 + 0.5) * cell_squares);
  return SquareCenter(board,
                      origin_square.cast<double>() + offset - Eigen::Vector2d::Constant(0.5));
}

int TicTacToeLayout::CellAt(const Board& board, const Eigen::Vector2d& p_board) const {
  // The grid's outer corner: the low corner of origin_square.
  const Eigen::Vector2d corner = SquareCenter(board, origin_square.cast<double>()) -
                                 Eigen::Vector2d::Constant(0.5 * board.square_mm);
  const Eigen::Vector2d u = (p_board - corner) / (cell_squares * board.square_mm);
  if (!(u.x() >= 0.0 && u.x() < 3.0 && u.y() >= 0.0 && u.y() < 3.0)) return -1;
  return static_cast<int>(u.y()) * 3 + static_cast<int>(u.x());
}

Eigen::Vector2d TicTacToeLayout::SupplyCenter(const Board& board, int slot) const {
  return SquareCenter(board, supply_squares.at(slot).cast<double>());
}

bool TicTacToeLayout::InGrid(const Eigen::Vector2i& square) const {
  const Eigen::Vector2i d = square - origin_square;
  return d.x() >= 0 && d.y() >= 0 && d.x() < 3 * cell_squares && d.y() < 3 * cell_squares;
}

void WorkCell::Validate(std::string_view source) const {
  board.Validate(source);
  auto fail = [source](const std::string& what) {
    throw Error(fmt::format("{}: {}", source, what));
  };
  if (!(plate.max_mm.array() > plate.min_mm.array()).all()) {
    fail(fmt::format("plate: max_mm [{}, {}] must exceed min_mm [{}, {}]", plate.max_mm.x(),
                     plate.max_mm.y(), plate.min_mm.x(), plate.min_mm.y()));
  }
  if (!(plate.thickness_mm >= 0.0))
    fail(fmt::format("plate: thickness_mm must be >= 0, got {}", plate.thickness_mm));
  const double half_min = 0.5 * (plate.max_mm - plate.min_mm).minCoeff();
  if (!(plate.corner_radius_mm >= 0.0 && plate.corner_radius_mm <= half_min)) {
    fail(fmt::format("plate: corner_radius_mm must be in [0, {}], got {}", half_min,
                     plate.corner_radius_mm));
  }
  const Eigen::Vector2d paper_lo = board.MinCorner();
  const Eigen::Vector2d paper_hi = board.MaxCorner();
  if ((paper_lo.array() < plate.min_mm.array()).any() ||
      (paper_hi.array() > plate.max_mm.array()).any()) {
    fail(fmt::format("plate: [{}, {}]..[{}, {}] must contain the printed board [{}, {}]..[{}, {}]",
                     plate.min_mm.x(), plate.min_mm.y(), plate.max_mm.x(), plate.max_mm.y(),
                     paper_lo.x(), paper_lo.y(), paper_hi.x(), paper_hi.y()));
  }
  if (!(default_ball_radius_mm > 0.0))
    fail(fmt::format("ball_radius_mm.default must be > 0, got {}", default_ball_radius_mm));
  for (const auto& [color, r] : ball_radius_mm) {
    if (!(r > 0.0)) fail(fmt::format("ball_radius_mm.{} must be > 0, got {}", color, r));
  }
  std::set<std::string> bin_colors;
  for (const Bin& bin : bins) {
    if (bin.color.empty()) fail("bins: every bin needs a colour");
    if (!bin_colors.insert(bin.color).second)
      fail(fmt::format("bins: two bins for colour '{}'", bin.color));
    if (!(2.0 * bin.wall_mm < bin.size_mm.head<2>().minCoeff() && bin.wall_mm > 0.0 &&
          bin.wall_mm < bin.size_mm.z())) {
      fail(fmt::format("bins ({}): wall_mm {} does not fit the size [{}, {}, {}]", bin.color,
                       bin.wall_mm, bin.size_mm.x(), bin.size_mm.y(), bin.size_mm.z()));
    }
  }
  if (!radial_correction.empty() && !camera.IsInImage(radial_correction.centre_px())) {
    // The correction was estimated for another image size (or another camera).
    fail(fmt::format("radial_correction: center_px [{}, {}] lies outside the camera's {}x{} image",
                     radial_correction.centre_px().x(), radial_correction.centre_px().y(),
                     camera.width(), camera.height()));
  }
  std::set<std::string> names;
  for (const Obstacle& o : obstacles) {
    if (o.name.empty()) fail("obstacles: every obstacle needs a name");
    if (!names.insert(o.name).second)
      fail(fmt::format("obstacles: two obstacles named '{}'", o.name));
  }
  if (tictactoe) ValidateTicTacToe(*tictactoe, board, fail);
}

Board ReadBoard(const YamlNode& node) {
  CheckKeys(node, {"squares_rows", "squares_cols", "square_mm", "margin_mm"});
  Board board;
  board.squares_rows = node["squares_rows"].AsInt();
  board.squares_cols = node["squares_cols"].AsInt();
  board.square_mm = node["square_mm"].AsDouble();
  if (const auto m = node.Find("margin_mm")) board.margin_mm = m->AsDouble();
  board.Validate(fmt::format("{}: field '{}'", node.source(), node.path()));
  return board;
}

void EmitBoard(YAML::Emitter& out, const Board& board) {
  out << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "squares_rows" << YAML::Value << board.squares_rows;
  out << YAML::Key << "squares_cols" << YAML::Value << board.squares_cols;
  out << YAML::Key << "square_mm" << YAML::Value << board.square_mm;
  out << YAML::Key << "margin_mm" << YAML::Value << board.margin_mm;
  out << YAML::EndMap;
}

WorkCell ReadWorkCell(const YamlNode& node, const std::filesystem::path& base_dir) {
  CheckKeys(node,
            {"version", "board", "base_T_board", "plate", "camera", "base_T_camera", "table_z_mm",
             "ball_radius_mm", "bins", "obstacles", "radial_correction", "tictactoe"});
  int version = kFormatVersion;
  if (const auto v = node.Find("version")) {
    version = v->AsInt();
    if (version < kOldestReadableVersion || version > kFormatVersion) {
      v->Fail(fmt::format("unsupported work-cell format version {} (this program reads {}..{})",
                          version, kOldestReadableVersion, kFormatVersion));
    }
  }
  WorkCell cell(ReadCameraEntry(node["camera"], base_dir));
  cell.board = ReadBoard(node["board"]);
  cell.base_T_board = node["base_T_board"].AsPose();
  cell.base_T_camera = node["base_T_camera"].AsPose();
  if (const auto p = node.Find("plate")) {
    CheckKeys(*p, {"min_mm", "max_mm", "thickness_mm", "corner_radius_mm"});
    cell.plate.min_mm = ReadVector2((*p)["min_mm"]);
    cell.plate.max_mm = ReadVector2((*p)["max_mm"]);
    if (const auto t = p->Find("thickness_mm"))
      cell.plate.thickness_mm = t->AsDoubleInRange(0, kMaxLengthMm);
    if (const auto r = p->Find("corner_radius_mm"))
      cell.plate.corner_radius_mm = r->AsDoubleInRange(0, kMaxLengthMm);
  }
  if (const auto t = node.Find("table_z_mm")) cell.table_z_mm = Length(*t);
  if (const auto radii = node.Find("ball_radius_mm")) {
    for (const std::string& key : radii->Keys()) {
      const double r = PositiveLength((*radii)[key]);
      if (key == "default") {
        cell.default_ball_radius_mm = r;
      } else {
        cell.ball_radius_mm[key] = r;
      }
    }
  }
  if (const auto bins = node.Find("bins")) {
    for (size_t i = 0; i < bins->SequenceSize(); ++i) {
      const YamlNode b = bins->At(i);
      CheckKeys(b, {"color", "center_mm", "size_mm", "wall_mm"});
      Bin bin;
      bin.color = b["color"].AsString();
      bin.center_mm = ReadVector2(b["center_mm"]);
      if (const auto s = b.Find("size_mm")) bin.size_mm = ReadPositive3(*s);
      if (const auto w = b.Find("wall_mm")) bin.wall_mm = PositiveLength(*w);
      cell.bins.push_back(bin);
    }
  }
  if (const auto obstacles = node.Find("obstacles")) {
    for (size_t i = 0; i < obstacles->SequenceSize(); ++i) {
      const YamlNode o = obstacles->At(i);
      Obstacle obstacle;
      obstacle.name = o["name"].AsString();
      obstacle.shape = ParseShape(o["shape"]);
      obstacle.base_T_obstacle = o["base_T_obstacle"].AsPose();
      switch (obstacle.shape) {
        case ObstacleShape::kBox:
          CheckKeys(o, {"name", "shape", "base_T_obstacle", "size_mm"});
          obstacle.size_mm = ReadPositive3(o["size_mm"]);
          break;
        case ObstacleShape::kCylinder:
          CheckKeys(o, {"name", "shape", "base_T_obstacle", "radius_mm", "length_mm"});
          obstacle.radius_mm = PositiveLength(o["radius_mm"]);
          obstacle.length_mm = PositiveLength(o["length_mm"]);
          break;
        case ObstacleShape::kSphere:
          CheckKeys(o, {"name", "shape", "base_T_obstacle", "radius_mm"});
          obstacle.radius_mm = PositiveLength(o["radius_mm"]);
          break;
      }
      cell.obstacles.push_back(obstacle);
    }
  }
  if (const auto rc = node.Find("radial_correction")) {
    if (version < 2) {
      rc->Fail(
          "a version-1 radial correction uses the old spline form; re-run `pickplace register "
          "--refine` to write a version-2 cell");
    }
    CheckKeys(*rc, {"center_px", "max_radius_px", "coefficients_px"});
    const std::vector<double> c = (*rc)["coefficients_px"].AsDoubles();
    cell.radial_correction = camera::RadialCorrection(
        (*rc)["center_px"].AsVector<2>(), (*rc)["max_radius_px"].AsDouble(),
        Eigen::Map<const Eigen::VectorXd>(c.data(), static_cast<Eigen::Index>(c.size())),
        fmt::format("{}: field '{}'", rc->source(), rc->path()));
  }
  if (const auto t = node.Find("tictactoe")) cell.tictactoe = ReadTicTacToe(*t);
  cell.Validate(node.source());
  return cell;
}

WorkCell ReadWorkCellFile(const std::filesystem::path& path) {
  return ReadWorkCell(YamlNode::LoadFile(path), path.parent_path());
}

WorkCell LoadWorkCell(const std::string& path) {
  if (!path.empty()) return ReadWorkCellFile(path);
  const ConfigText text = LoadConfigText("", kBuiltinCell);
  return ReadWorkCell(YamlNode::LoadString(text.text, text.source), {});
}

void EmitWorkCell(YAML::Emitter& out, const WorkCell& cell) {
  out << YAML::BeginMap;
  out << YAML::Key << "version" << YAML::Value << kFormatVersion;
  out << YAML::Key << "board" << YAML::Value;
  EmitBoard(out, cell.board);
  out << YAML::Key << "base_T_board" << YAML::Value;
  EmitPose(out, cell.base_T_board);
  out << YAML::Key << "plate" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "min_mm" << YAML::Value;
  EmitDoubles(out, cell.plate.min_mm.data(), 2);
  out << YAML::Key << "max_mm" << YAML::Value;
  EmitDoubles(out, cell.plate.max_mm.data(), 2);
  out << YAML::Key << "thickness_mm" << YAML::Value << cell.plate.thickness_mm;
  out << YAML::Key << "corner_radius_mm" << YAML::Value << cell.plate.corner_radius_mm;
  out << YAML::EndMap;
  out << YAML::Key << "camera" << YAML::Value;
  camera::EmitCamera(out, cell.camera);
  out << YAML::Key << "base_T_camera" << YAML::Value;
  EmitPose(out, cell.base_T_camera);
  out << YAML::Key << "table_z_mm" << YAML::Value << cell.table_z_mm;
  out << YAML::Key << "ball_radius_mm" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "default" << YAML::Value << cell.default_ball_radius_mm;
  for (const auto& [color, r] : cell.ball_radius_mm) out << YAML::Key << color << YAML::Value << r;
  out << YAML::EndMap;
  out << YAML::Key << "bins" << YAML::Value << YAML::BeginSeq;
  for (const Bin& bin : cell.bins) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "color" << YAML::Value << bin.color;
    out << YAML::Key << "center_mm" << YAML::Value;
    EmitDoubles(out, bin.center_mm.data(), 2);
    out << YAML::Key << "size_mm" << YAML::Value;
    EmitDoubles(out, bin.size_mm.data(), 3);
    out << YAML::Key << "wall_mm" << YAML::Value << bin.wall_mm;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "obstacles" << YAML::Value << YAML::BeginSeq;
  for (const Obstacle& o : cell.obstacles) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << o.name;
    out << YAML::Key << "shape" << YAML::Value << std::string(ObstacleShapeName(o.shape));
    out << YAML::Key << "base_T_obstacle" << YAML::Value;
    EmitPose(out, o.base_T_obstacle);
    switch (o.shape) {
      case ObstacleShape::kBox:
        out << YAML::Key << "size_mm" << YAML::Value;
        EmitDoubles(out, o.size_mm.data(), 3);
        break;
      case ObstacleShape::kCylinder:
        out << YAML::Key << "radius_mm" << YAML::Value << o.radius_mm;
        out << YAML::Key << "length_mm" << YAML::Value << o.length_mm;
        break;
      case ObstacleShape::kSphere:
        out << YAML::Key << "radius_mm" << YAML::Value << o.radius_mm;
        break;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (!cell.radial_correction.empty()) {
    const camera::RadialCorrection& rc = cell.radial_correction;
    out << YAML::Key << "radial_correction" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "center_px" << YAML::Value;
    EmitDoubles(out, rc.centre_px().data(), 2);
    out << YAML::Key << "max_radius_px" << YAML::Value << rc.max_radius_px();
    out << YAML::Key << "coefficients_px" << YAML::Value;
    EmitDoubles(out, rc.coefficients_px().data(), rc.num_coefficients());
    out << YAML::EndMap;
  }
  if (cell.tictactoe) {
    const TicTacToeLayout& t = *cell.tictactoe;
    out << YAML::Key << "tictactoe" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "origin_square" << YAML::Value;
    EmitSquare(out, t.origin_square);
    out << YAML::Key << "cell_squares" << YAML::Value << t.cell_squares;
    out << YAML::Key << "person_color" << YAML::Value << t.person_color;
    out << YAML::Key << "robot_color" << YAML::Value << t.robot_color;
    out << YAML::Key << "supply_squares" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const Eigen::Vector2i& s : t.supply_squares) EmitSquare(out, s);
    out << YAML::EndSeq;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

std::string WorkCellToYaml(const WorkCell& cell, std::string_view source) {
  cell.Validate(source);
  YAML::Emitter out;
  EmitWorkCell(out, cell);
  if (!out.good())
    throw Error(fmt::format("{}: cannot emit work cell: {}", source, out.GetLastError()));
  return std::string(out.c_str()) + "\n";
}

void WriteWorkCellFile(const std::filesystem::path& path, const WorkCell& cell) {
  WriteFileAtomically(path, WorkCellToYaml(cell, path.string()));
}

Eigen::Vector3d BinDropPoint(const WorkCell& cell, const Bin& bin, double ball_radius_mm,
                             double drop_height_mm) {
  return Eigen::Vector3d(bin.center_mm.x(), bin.center_mm.y(),
                         cell.table_z_mm + bin.size_mm.z() + drop_height_mm + ball_radius_mm);
}

}  // namespace pickplace::cell
