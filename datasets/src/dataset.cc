#include "pickplace/datasets/dataset.h"

#include <fmt/format.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/image_file.h"
#include "pickplace/core/units.h"
#include "pickplace/core/yaml.h"

namespace pickplace::datasets {
namespace {

namespace fs = std::filesystem;

constexpr int kFormatVersion = 1;
constexpr const char* kFormatName = "pickplace-dataset";
// camera_T_board must equal inverse(base_T_camera) * base_T_board to this tolerance, in mm and
// in rotation-matrix entries; the files carry ~15 significant digits.
constexpr double kPoseConsistencyTolerance = 1e-6;
constexpr std::array<std::string_view, 7> kImageExtensions = {".png", ".jpg",  ".jpeg", ".bmp",
                                                              ".tif", ".tiff", ".webp"};

void CheckKeys(const YamlNode& node, std::initializer_list<std::string_view> known) {
  for (const std::string& key : node.Keys()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      node.Fail(fmt::format("unknown key '{}' (known: {})", key, fmt::join(known, ", ")));
    }
  }
}

bool IsImageFile(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

// Natural order: digit runs compare by value, so Image81 < Image100.
bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

bool BoardsEqual(const cell::Board& a, const cell::Board& b) {
  return a.squares_rows == b.squares_rows && a.squares_cols == b.squares_cols &&
         a.square_mm == b.square_mm;
}

double PoseDifference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

// A relative path without "..": images stay inside the dataset folder.
void CheckRelativeFile(const YamlNode& node, const std::string& file) {
  const fs::path p(file);
  if (file.empty() || p.is_absolute()) node.Fail(fmt::format("'{}' must be a relative path", file));
  for (const fs::path& part : p) {
    if (part == "..") node.Fail(fmt::format("'{}' must stay inside the dataset folder", file));
  }
}

ImageTruth ReadImageTruth(const YamlNode& node, const cell::Board& board,
                          const std::optional<CameraTruth>& camera) {
  CheckKeys(node, {"camera_T_board", "base_T_board", "joint_angles_deg", "light_level", "tint_rgb",
                   "corners", "balls"});
  ImageTruth truth;
  truth.camera_T_board = node["camera_T_board"].AsPose();
  truth.base_T_board = node["base_T_board"].AsPose();
  if (camera) {
    const Eigen::Isometry3d expected = camera->base_T_camera.inverse() * truth.base_T_board;
    const double diff = PoseDifference(expected, truth.camera_T_board);
    if (diff > kPoseConsistencyTolerance) {
      node["camera_T_board"].Fail(fmt::format(
          "disagrees with inverse(truth.base_T_camera) * base_T_board by {:.3g}", diff));
    }
  }
  if (const auto q = node.Find("joint_angles_deg")) {
    const Eigen::Vector3d q_deg = q->AsVector<3>();
    truth.joint_angles = q_deg.unaryExpr([](double d) { return DegToRad(d); });
  }
  if (const auto l = node.Find("light_level")) truth.light_level = l->AsDoubleInRange(0.0, 100.0);
  if (const auto t = node.Find("tint_rgb")) truth.tint_rgb = t->AsVector<3>();
  const YamlNode corners = node["corners"];
  if (corners.SequenceSize() != static_cast<size_t>(board.NumInnerCorners())) {
    corners.Fail(fmt::format("must list all {} inner corners of the {} board, has {}",
                             board.NumInnerCorners(), board.ToString(), corners.SequenceSize()));
  }
  for (size_t i = 0; i < corners.SequenceSize(); ++i) {
    const YamlNode row = corners.At(i);
    const std::vector<double> v = row.AsDoubles(4);
    CornerTruth c;
    c.pixel = {v[0], v[1]};
    if ((v[2] != 0.0 && v[2] != 1.0) || (v[3] != 0.0 && v[3] != 1.0)) {
      row.Fail("in_image and visible must be 0 or 1");
    }
    c.in_image = v[2] == 1.0;
    c.visible = v[3] == 1.0;
    if (c.visible && !c.in_image) row.Fail("a visible corner must be in the image");
    truth.corners.push_back(c);
  }
  if (const auto balls = node.Find("balls")) {
    for (size_t i = 0; i < balls->SequenceSize(); ++i) {
      const YamlNode b = balls->At(i);
      CheckKeys(b, {"color", "radius_mm", "p_base_mm", "center_px", "silhouette_px",
                    "visible_fraction", "visible_silhouette_px", "on_board", "in_gripper"});
      BallTruth ball;
      ball.color = b["color"].AsString();
      ball.radius_mm = b["radius_mm"].AsDoubleInRange(0.0, 1e4);
      ball.p_base = b["p_base_mm"].AsVector<3>();
      ball.center_px = b["center_px"].AsVector<2>();
      ball.silhouette_px = b["silhouette_px"].AsVector<2>();
      ball.visible_fraction = b["visible_fraction"].AsDoubleInRange(0.0, 1.0);
      // Optional: manifests written before the field existed lack it.
      ball.visible_silhouette_px = ball.silhouette_px;
      if (const auto v = b.Find("visible_silhouette_px"))
        ball.visible_silhouette_px = v->AsVector<2>();
      ball.on_board = b["on_board"].AsBool();
      if (const auto g = b.Find("in_gripper")) ball.in_gripper = g->AsBool();
      truth.balls.push_back(ball);
    }
  }
  return truth;
}

void EmitVector(YAML::Emitter& out, const char* key, const double* v, int n) {
  out << YAML::Key << key << YAML::Value;
  EmitDoubles(out, v, n);
}

void EmitImageTruth(YAML::Emitter& out, const ImageTruth& t) {
  out << YAML::BeginMap;
  out << YAML::Key << "camera_T_board" << YAML::Value;
  EmitPose(out, t.camera_T_board);
  out << YAML::Key << "base_T_board" << YAML::Value;
  EmitPose(out, t.base_T_board);
  if (t.joint_angles) {
    const Eigen::Vector3d q_deg = t.joint_angles->unaryExpr([](double r) { return RadToDeg(r); });
    EmitVector(out, "joint_angles_deg", q_deg.data(), 3);
  }
  out << YAML::Key << "light_level" << YAML::Value << t.light_level;
  EmitVector(out, "tint_rgb", t.tint_rgb.data(), 3);
  out << YAML::Key << "corners" << YAML::Value << YAML::BeginSeq;
  for (const CornerTruth& c : t.corners) {
    const double row[4] = {c.pixel.x(), c.pixel.y(), c.in_image ? 1.0 : 0.0, c.visible ? 1.0 : 0.0};
    EmitDoubles(out, row, 4);
  }
  out << YAML::EndSeq;
  out << YAML::Key << "balls" << YAML::Value << YAML::BeginSeq;
  for (const BallTruth& b : t.balls) {
    out << YAML::BeginMap;
    out << YAML::Key << "color" << YAML::Value << b.color;
    out << YAML::Key << "radius_mm" << YAML::Value << b.radius_mm;
    EmitVector(out, "p_base_mm", b.p_base.data(), 3);
    EmitVector(out, "center_px", b.center_px.data(), 2);
    EmitVector(out, "silhouette_px", b.silhouette_px.data(), 2);
    out << YAML::Key << "visible_fraction" << YAML::Value << b.visible_fraction;
    EmitVector(out, "visible_silhouette_px", b.visible_silhouette_px.data(), 2);
    out << YAML::Key << "on_board" << YAML::Value << b.on_board;
    out << YAML::Key << "in_gripper" << YAML::Value << b.in_gripper;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
}

CameraTruth ReadCameraTruth(const YamlNode& node) {
  CheckKeys(node, {"camera", "lens_residual", "base_T_camera", "base_T_board", "cell_file"});
  camera::Camera camera = camera::ReadCamera(node["camera"]);
  LensResidual residual = LensResidual::Centered(camera.width(), camera.height(), 0.0, 300.0);
  if (const auto r = node.Find("lens_residual")) {
    CheckKeys(*r, {"amplitude_px", "period_px", "center_px"});
    residual.amplitude_px = (*r)["amplitude_px"].AsDouble();
    residual.period_px = (*r)["period_px"].AsDouble();
    residual.center_px = (*r)["center_px"].AsVector<2>();
    std::string why;
    if (!residual.IsValid(&why)) r->Fail(why);
  }
  CameraTruth truth(TrueLens(std::move(camera), residual));
  truth.base_T_camera = node["base_T_camera"].AsPose();
  truth.base_T_board = node["base_T_board"].AsPose();
  if (const auto c = node.Find("cell_file")) {
    truth.cell_file = c->AsString();
    CheckRelativeFile(*c, truth.cell_file);
  }
  return truth;
}

}  // namespace

int ImageTruth::NumVisibleCorners() const {
  return static_cast<int>(std::count_if(corners.begin(), corners.end(),
                                        [](const CornerTruth& c) { return c.visible; }));
}

Dataset ReadManifest(const fs::path& manifest_path) {
  const YamlNode root = YamlNode::LoadFile(manifest_path);
  CheckKeys(root, {"format", "version", "description", "generator", "board", "image_size", "truth",
                   "images"});
  if (root["format"].AsString() != kFormatName) {
    root["format"].Fail(fmt::format("must be '{}'", kFormatName));
  }
  if (root["version"].AsInt() != kFormatVersion) {
    root["version"].Fail(fmt::format("unsupported version {} (this program reads {})",
                                     root["version"].AsInt(), kFormatVersion));
  }
  Dataset d;
  d.dir = manifest_path.parent_path();
  d.board = cell::ReadBoard(root["board"]);
  if (const auto s = root.Find("description")) d.description = s->AsString();
  if (const auto s = root.Find("generator")) d.generator = s->AsString();
  if (const auto s = root.Find("image_size")) {
    const std::vector<double> v = s->AsDoubles(2);
    if (v[0] < 1 || v[1] < 1 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
      s->Fail("must be two positive integers [width, height]");
    }
    d.image_size = Eigen::Vector2i(static_cast<int>(v[0]), static_cast<int>(v[1]));
  }
  if (const auto t = root.Find("truth")) {
    d.truth = ReadCameraTruth(*t);
    const Eigen::Vector2i lens_size(d.truth->lens.width(), d.truth->lens.height());
    if (d.image_size && *d.image_size != lens_size) {
      (*t)["camera"].Fail(fmt::format("camera is {}x{} but image_size is {}x{}", lens_size.x(),
                                      lens_size.y(), d.image_size->x(), d.image_size->y()));
    }
    d.image_size = lens_size;
  }
  const YamlNode images = root["images"];
  std::set<std::string> seen;
  for (size_t i = 0; i < images.SequenceSize(); ++i) {
    const YamlNode entry = images.At(i);
    CheckKeys(entry, {"file", "truth"});
    DatasetImage image;
    image.file = entry["file"].AsString();
    CheckRelativeFile(entry["file"], image.file);
    if (!seen.insert(image.file).second) {
      entry["file"].Fail(fmt::format("'{}' is listed twice", image.file));
    }
    if (const auto t = entry.Find("truth")) image.truth = ReadImageTruth(*t, d.board, d.truth);
    d.images.push_back(std::move(image));
  }
  if (d.images.empty()) images.Fail("lists no images");
  return d;
}

void WriteManifest(const Dataset& d) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormatName;
  out << YAML::Key << "version" << YAML::Value << kFormatVersion;
  if (!d.description.empty()) out << YAML::Key << "description" << YAML::Value << d.description;
  if (!d.generator.empty()) out << YAML::Key << "generator" << YAML::Value << d.generator;
  out << YAML::Key << "board" << YAML::Value;
  cell::EmitBoard(out, d.board);
  if (d.image_size) {
    out << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq
        << d.image_size->x() << d.image_size->y() << YAML::EndSeq;
  }
  if (d.truth) {
    const CameraTruth& t = *d.truth;
    out << YAML::Key << "truth" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "camera" << YAML::Value;
    camera::EmitCamera(out, t.lens.camera());
    const LensResidual& r = t.lens.residual();
    out << YAML::Key << "lens_residual" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "amplitude_px" << YAML::Value << r.amplitude_px;
    out << YAML::Key << "period_px" << YAML::Value << r.period_px;
    EmitVector(out, "center_px", r.center_px.data(), 2);
    out << YAML::EndMap;
    out << YAML::Key << "base_T_camera" << YAML::Value;
    EmitPose(out, t.base_T_camera);
    out << YAML::Key << "base_T_board" << YAML::Value;
    EmitPose(out, t.base_T_board);
    if (!t.cell_file.empty()) out << YAML::Key << "cell_file" << YAML::Value << t.cell_file;
    out << YAML::EndMap;
  }
  out << YAML::Key << "images" << YAML::Value << YAML::BeginSeq;
  for (const DatasetImage& image : d.images) {
    out << YAML::BeginMap;
    out << YAML::Key << "file" << YAML::Value << image.file;
    if (image.truth) {
      out << YAML::Key << "truth" << YAML::Value;
      EmitImageTruth(out, *image.truth);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  const fs::path path = d.dir / kManifestName;
  if (!out.good()) {
    throw Error(fmt::format("{}: cannot emit manifest: {}", path.string(), out.GetLastError()));
  }
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

Dataset OpenDataset(const fs::path& dir, const std::optional<cell::Board>& board) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(fmt::format("{}: dataset folder not found", dir.string()));
  if (!fs::is_directory(dir, ec)) {
    throw Error(fmt::format("{}: a dataset is a folder (of images, optionally with {})",
                            dir.string(), kManifestName));
  }
  const fs::path manifest = dir / kManifestName;
  if (fs::is_regular_file(manifest, ec)) {
    Dataset d = ReadManifest(manifest);
    if (board && !BoardsEqual(*board, d.board)) {
      throw Error(fmt::format("{}: board {} given, but the manifest says {}", manifest.string(),
                              board->ToString(), d.board.ToString()));
    }
    return d;
  }
  if (!board) {
    throw Error(fmt::format(
        "{}: no {} in the folder; give the board (e.g. --board 7x10@25mm) to use it as a plain "
        "image folder",
        dir.string(), kManifestName));
  }
  Dataset d;
  d.dir = dir;
  d.board = *board;
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && IsImageFile(e.path()))
      files.push_back(e.path().filename().string());
  }
  if (ec) throw Error(fmt::format("{}: cannot list folder: {}", dir.string(), ec.message()));
  std::sort(files.begin(), files.end(), NaturalLess);
  if (files.empty()) {
    throw Error(fmt::format("{}: no images (expected files ending in {})", dir.string(),
                            fmt::join(kImageExtensions, ", ")));
  }
  for (std::string& f : files) d.images.push_back({std::move(f), std::nullopt});
  return d;
}

std::optional<cv::Mat> LoadImage(const Dataset& dataset, int index, std::string* why) {
  const fs::path path = dataset.dir / dataset.images.at(index).file;
  std::optional<cv::Mat> read = TryReadImage(path, ImageUse::kGeometry, why);
  if (!read) return std::nullopt;
  cv::Mat image = std::move(*read);
  if (dataset.image_size &&
      (image.cols != dataset.image_size->x() || image.rows != dataset.image_size->y())) {
    *why = fmt::format("is {}x{}, the dataset's images are {}x{}", image.cols, image.rows,
                       dataset.image_size->x(), dataset.image_size->y());
    return std::nullopt;
  }
  return image;
}

LoadedImages LoadImages(const Dataset& dataset) {
  LoadedImages result;
  // A plain folder has no stated size: the size most readable images have is its size, so that
  // one odd file cannot decide for the others.
  std::vector<LoadedImage> loaded;
  std::vector<std::pair<Eigen::Vector2i, int>> counts;
  for (int i = 0; i < static_cast<int>(dataset.images.size()); ++i) {
    std::string why;
    if (std::optional<cv::Mat> image = LoadImage(dataset, i, &why)) {
      const Eigen::Vector2i size(image->cols, image->rows);
      auto it = std::find_if(counts.begin(), counts.end(),
                             [&](const auto& c) { return c.first == size; });
      if (it == counts.end()) {
        counts.push_back({size, 1});
      } else {
        ++it->second;
      }
      loaded.push_back({i, std::move(*image)});
    } else {
      result.problems.push_back({dataset.images[i].file, why});
    }
  }
  if (!counts.empty()) {
    const Eigen::Vector2i size =
        std::max_element(counts.begin(), counts.end(), [](const auto& a, const auto& b) {
          return a.second < b.second;
        })->first;
    for (LoadedImage& im : loaded) {
      if (im.image.cols == size.x() && im.image.rows == size.y()) {
        result.images.push_back(std::move(im));
      } else {
        result.problems.push_back({dataset.images[im.index].file,
                                   fmt::format("is {}x{}, most of the dataset's images are {}x{}",
                                               im.image.cols, im.image.rows, size.x(), size.y())});
      }
    }
  }
  if (result.images.empty()) {
    std::string list;
    for (const ImageProblem& p : result.problems) list += fmt::format("; {}: {}", p.file, p.reason);
    throw Error(fmt::format("{}: no usable image in the dataset{}", dataset.dir.string(), list));
  }
  return result;
}

}  // namespace pickplace::datasets
