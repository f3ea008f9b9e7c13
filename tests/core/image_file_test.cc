// Image files read one way: decodable images become 8-bit BGR, everything else is refused with
// one line of reason and nothing on stderr.
#include "pickplace/core/image_file.h"

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace pickplace {
namespace {

using ::testing::HasSubstr;

std::vector<unsigned char> Png(const cv::Mat& image) {
  std::vector<unsigned char> png;
  EXPECT_TRUE(cv::imencode(".png", image, png));
  return png;
}

std::optional<cv::Mat> Decode(const std::vector<unsigned char>& bytes, ImageUse use,
                              std::string* why) {
  return TryDecodeImage(std::span<const unsigned char>(bytes.data(), bytes.size()), use, why);
}

TEST(ImageFileTest, DecodesEveryDepthAndLayoutToBgr) {
  std::string why;
  const cv::Mat bgr(6, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  std::optional<cv::Mat> image = Decode(Png(bgr), ImageUse::kColour, &why);
  ASSERT_TRUE(image) << why;
  EXPECT_EQ(image->type(), CV_8UC3);
  EXPECT_EQ(cv::norm(*image, bgr, cv::NORM_INF), 0.0);

  const cv::Mat bgra(6, 8, CV_8UC4, cv::Scalar(10, 20, 30, 255));
  image = Decode(Png(bgra), ImageUse::kColour, &why);
  ASSERT_TRUE(image) << why;
  EXPECT_EQ(cv::norm(*image, bgr, cv::NORM_INF), 0.0);

  const cv::Mat grey16(6, 8, CV_16UC1, cv::Scalar(65535));
  image = Decode(Png(grey16), ImageUse::kGeometry, &why);
  ASSERT_TRUE(image) << why;
  EXPECT_EQ(image->type(), CV_8UC3);
  EXPECT_EQ(image->at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  EXPECT_FALSE(Decode(Png(grey16), ImageUse::kColour, &why));
  EXPECT_THAT(why, HasSubstr("grayscale"));
}

TEST(ImageFileTest, RefusesBrokenFilesWithAReasonAndNothingOnStderr) {
  const std::vector<unsigned char> png = Png(cv::Mat(60, 80, CV_8UC3, cv::Scalar(1, 2, 3)));
  const std::vector<unsigned char> half(png.begin(), png.begin() + png.size() / 2);
  std::vector<unsigned char> huge = png;
  // IHDR width and height (big-endian at bytes 16 and 20): 100000 x 100000.
  for (int at : {16, 20}) {
    huge[at] = 0x00;
    huge[at + 1] = 0x01;
    huge[at + 2] = 0x86;
    huge[at + 3] = 0xA0;
  }
  const std::string text = "not an image";
  const std::vector<unsigned char> random(text.begin(), text.end());

  // stderr goes to a file while decoding: libpng writes there itself unless it is captured.
  const std::filesystem::path log =
      std::filesystem::temp_directory_path() /
      ("pickplace_image_file_test_" + std::to_string(::getpid()) + ".log");
  std::fflush(stderr);
  const int saved = ::dup(2);
  FILE* f = std::fopen(log.c_str(), "w");
  ASSERT_NE(f, nullptr);
  ::dup2(::fileno(f), 2);
  std::string why_half, why_huge, why_random, why_empty;
  const bool half_ok = Decode(half, ImageUse::kColour, &why_half).has_value();
  const bool huge_ok = Decode(huge, ImageUse::kColour, &why_huge).has_value();
  const bool random_ok = Decode(random, ImageUse::kColour, &why_random).has_value();
  const bool empty_ok = Decode({}, ImageUse::kColour, &why_empty).has_value();
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::fclose(f);
  const auto stderr_bytes = std::filesystem::file_size(log);
  std::filesystem::remove(log);

  EXPECT_FALSE(half_ok);
  EXPECT_THAT(why_half, HasSubstr("not a decodable image"));
  EXPECT_FALSE(huge_ok);
  EXPECT_THAT(why_huge, HasSubstr("100000x100000"));
  EXPECT_FALSE(random_ok);
  EXPECT_THAT(why_random, HasSubstr("not an image"));
  EXPECT_FALSE(empty_ok);
  EXPECT_THAT(why_empty, HasSubstr("empty"));
  EXPECT_EQ(stderr_bytes, 0u);
}

TEST(ImageFileTest, HeaderSizeOfPng) {
  const std::vector<unsigned char> png = Png(cv::Mat(6, 8, CV_8UC3, cv::Scalar(0)));
  const std::optional<cv::Size> size =
      ImageHeaderSize(std::span<const unsigned char>(png.data(), png.size()));
  ASSERT_TRUE(size);
  EXPECT_EQ(*size, cv::Size(8, 6));
}

}  // namespace
}  // namespace pickplace
