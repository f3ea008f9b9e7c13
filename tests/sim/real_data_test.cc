// The twin against the real lab images: rendering the board at MATLAB's pose for a real image,
// through MATLAB's lens, must put every inner corner where MATLAB detected it. This pins down
// the board frame, the MATLAB-to-board offset of config/lab_cell.yaml and the pixel convention.
#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pickplace/cell/work_cell.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/sim/twin.h"
#include "pickplace/testing/test_support.h"

namespace pickplace::sim {
namespace {

// MATLAB's origin is our inner corner (0, 2): MATLAB (x, y) = board (x, y - 50 mm).
constexpr int kMatlabFirstRow = 2;
// MATLAB's reprojection (its detected corner plus its stored reprojection error) and ours agree
// to this: what is left is MATLAB's own rounding of the inverse polynomial.
constexpr double kMaxReprojectionDifferencePx = 0.01;

Eigen::Isometry3d PoseFromRvecTvec(const nlohmann::json& rvec, const nlohmann::json& tvec) {
  const Eigen::Vector3d r(rvec[0].get<double>(), rvec[1].get<double>(), rvec[2].get<double>());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (r.norm() > 0) t.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
  t.translation() << tvec[0].get<double>(), tvec[1].get<double>(), tvec[2].get<double>();
  return t;
}

TEST(RealDataTest, MatlabPosesPutCornersWhereMatlabFoundThem) {
  PICKPLACE_REQUIRE_REAL_DATA(data);
  const std::filesystem::path session = data / "rbe3001-2021-a" / "matlab_session.json";
  std::ifstream in(session);
  ASSERT_TRUE(in) << session;
  const nlohmann::json s = nlohmann::json::parse(in);

  const cell::WorkCell cell = cell::LoadWorkCell("");
  const Twin twin(cell, motion::RobotModel::Load());
  Eigen::Isometry3d board_T_matlab = Eigen::Isometry3d::Identity();
  board_T_matlab.translation() << 0, kMatlabFirstRow * cell.board.square_mm, 0;

  int images = 0;
  double worst = 0.0;
  for (const nlohmann::json& image : s["images"]) {
    const Eigen::Isometry3d camera_T_matlab =
        PoseFromRvecTvec(image["rotation_vector"], image["translation_vector_mm"]);
    // The real board lay on the table with the camera above it: keep the board where the cell
    // has it and put the camera where MATLAB saw it from.
    Scene scene = twin.EmptyScene();
    scene.cell.base_T_camera = cell.base_T_board * board_T_matlab * camera_T_matlab.inverse();
    const datasets::ImageTruth truth = ComputeTruth(scene, twin.lens());
    for (size_t k = 0; k < s["world_points"].size(); ++k) {
      const double x = s["world_points"][k][0].get<double>();
      const double y = s["world_points"][k][1].get<double>();
      const int col = static_cast<int>(std::lround(x / cell.board.square_mm));
      const int row = static_cast<int>(std::lround(y / cell.board.square_mm)) + kMatlabFirstRow;
      const datasets::CornerTruth& c = truth.corners[cell.board.CornerIndex(col, row)];
      // MATLAB pixels are 1-based; reprojection errors are reprojected minus detected.
      const Eigen::Vector2d matlab(image["image_points"][k][0].get<double>() - 1.0 +
                                       image["reprojection_errors"][k][0].get<double>(),
                                   image["image_points"][k][1].get<double>() - 1.0 +
                                       image["reprojection_errors"][k][1].get<double>());
      ASSERT_TRUE(c.in_image) << image["file"] << " corner " << k;
      const double d = (c.pixel - matlab).norm();
      EXPECT_LT(d, kMaxReprojectionDifferencePx) << image["file"] << " corner " << k;
      worst = std::max(worst, d);
    }
    ++images;
    // A side-by-side look: PICKPLACE_TWIN_COMPARE_DIR=dir writes the twin's render of the first
    // image's pose there.
    if (images == 1) {
      if (const char* out = std::getenv("PICKPLACE_TWIN_COMPARE_DIR")) {
        const SyntheticImage shot = twin.Render(scene, RenderOptions(), 1);
        cv::imwrite((std::filesystem::path(out) / "twin_Image81.png").string(), shot.image);
      }
    }
  }
  EXPECT_EQ(images, 53);
  RecordProperty("max_reprojection_difference_px", std::to_string(worst));
}

}  // namespace
}  // namespace pickplace::sim
