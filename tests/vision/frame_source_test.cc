// Frame sources: a folder replays its images in name order and then ends; a missing device or
// folder is an error naming it.
#include "pickplace/vision/frame_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "pickplace/core/error.h"

namespace pickplace::vision {
namespace {

namespace fs = std::filesystem;

TEST(FrameSourceTest, AFolderReplaysItsImagesInNameOrderThenEnds) {
  const fs::path dir = fs::temp_directory_path() / "pickplace_frame_source_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int i : {2, 0, 1}) {
    cv::Mat image(8, 12, CV_8UC3, cv::Scalar(10 * i, 0, 0));
    cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(), image);
  }
  std::ofstream(dir / "notes.txt") << "not an image";
  const std::unique_ptr<FrameSource> source = OpenFrameSource("dir:" + dir.string());
  Frame frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source->Grab(&frame, nullptr), FrameStatus::kOk);
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.name, "f" + std::to_string(i) + ".png");
    EXPECT_EQ(frame.image_bgr.at<cv::Vec3b>(0, 0)[0], 10 * i);
  }
  std::string why;
  EXPECT_EQ(source->Grab(&frame, &why), FrameStatus::kEnd);
  EXPECT_NE(why.find("3 frames"), std::string::npos);
  fs::remove_all(dir);
}

TEST(FrameSourceTest, BadSpecsAndMissingSourcesAreErrorsNamingThem) {
  try {
    OpenFrameSource("dir:/no/such/folder");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/folder"), std::string::npos);
  }
  EXPECT_THROW(OpenFrameSource("usb:3"), Error);
  EXPECT_THROW(OpenFrameSource("v4l2:/dev/no_such_video_device"), Error);
}

}  // namespace
}  // namespace pickplace::vision
