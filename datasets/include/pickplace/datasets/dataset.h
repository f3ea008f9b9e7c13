// A dataset: a folder of images, optionally with a manifest (`dataset.yaml`) that names the board
// and carries ground truth. The format is documented in datasets/README.md.
//
//   Dataset d = OpenDataset("twin_calib");                     // reads twin_calib/dataset.yaml
//   Dataset r = OpenDataset("captures", Board::Parse("7x10@25mm"));  // a plain image folder
//   LoadedImages images = LoadImages(d);  // problems listed by file; throws if none is usable
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pickplace/cell/board.h"
#include "pickplace/datasets/true_lens.h"

namespace pickplace::datasets {

inline constexpr const char* kManifestName = "dataset.yaml";

// The truth about one inner corner of the board (Board::CornerIndex order).
struct CornerTruth {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // true projection [px] (when in_image)
  bool in_image = false;  // projects inside the image through the true lens
  bool visible = false;   // in the image, seen from the printed side, and neither the corner nor
                          // its neighbourhood is hidden by the arm, a ball or the image border
};

struct BallTruth {
  std::string color;
  double radius_mm = 0.0;
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();         // centre in the base frame [mm]
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();      // projection of the centre [px]
  Eigen::Vector2d silhouette_px = Eigen::Vector2d::Zero();  // centroid of the full projected
                                                            // silhouette (not clipped) [px]
  double visible_fraction = 0.0;  // of the silhouette's area, in the image and not hidden
  // Centroid of the visible part of the silhouette (in the image, not hidden) [px]; equals
  // silhouette_px (to the truth's sampling accuracy) for a fully visible ball, undefined (set to
  // silhouette_px) when nothing is visible.
  Eigen::Vector2d visible_silhouette_px = Eigen::Vector2d::Zero();
  bool on_board = false;    // over the board's squares (to be sorted) vs off it
  bool in_gripper = false;  // held by the gripper
};

struct ImageTruth {
  Eigen::Isometry3d camera_T_board = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d base_T_board = Eigen::Isometry3d::Identity();
  std::vector<CornerTruth> corners;  // one per inner corner
  std::vector<BallTruth> balls;
  std::optional<Eigen::Vector3d> joint_angles;  // the arm's pose when drawn [rad]
  double light_level = 1.0;                     // relative light (1 = nominal)
  Eigen::Vector3d tint_rgb{1.0, 1.0, 1.0};      // light colour gains

  int NumVisibleCorners() const;
};

struct DatasetImage {
  std::string file;  // relative to the dataset folder
  std::optional<ImageTruth> truth;
};

// Truth shared by all images of a synthetic dataset.
struct CameraTruth {
  explicit CameraTruth(TrueLens true_lens) : lens(std::move(true_lens)) {}

  TrueLens lens;
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d base_T_board = Eigen::Isometry3d::Identity();  // the cell's nominal pose
  std::string cell_file;  // the true work cell, relative to the folder ("" when not written)
};

struct Dataset {
  std::filesystem::path dir;
  cell::Board board;
  std::vector<DatasetImage> images;
  std::string description;
  std::string generator;                      // how it was made, e.g. the synth command line
  std::optional<Eigen::Vector2i> image_size;  // width, height [px] when known
  std::optional<CameraTruth> truth;

  bool HasTruth() const { return truth.has_value(); }
};

// A dataset folder: reads DIR/dataset.yaml when present; otherwise DIR is a plain folder of
// images (png, jpg, jpeg, bmp, tif, tiff; natural order: img2 before img10) and `board` is
// required. With both a manifest and `board`, they must agree. Throws pickplace::Error naming the
// file and field for a malformed manifest, a missing folder, or a folder with no images.
Dataset OpenDataset(const std::filesystem::path& dir,
                    const std::optional<cell::Board>& board = std::nullopt);
Dataset ReadManifest(const std::filesystem::path& manifest_path);
// Writes dir/dataset.yaml atomically (the images are written by whoever made them).
void WriteManifest(const Dataset& dataset);

struct LoadedImage {
  int index = 0;  // into Dataset::images
  cv::Mat image;  // BGR, 8-bit
};
struct ImageProblem {
  std::string file;
  std::string reason;
};
struct LoadedImages {
  std::vector<LoadedImage> images;
  std::vector<ImageProblem> problems;  // missing, unreadable, wrong size
};

// Reads one image as 8-bit BGR (grayscale files are expanded); nullopt with `why` when it is
// missing, unreadable, or not of the dataset's image size.
std::optional<cv::Mat> LoadImage(const Dataset& dataset, int index, std::string* why);
// Reads every image, collecting problems by file name. Throws pickplace::Error (listing the
// problems) when no image is usable.
LoadedImages LoadImages(const Dataset& dataset);

}  // namespace pickplace::datasets
