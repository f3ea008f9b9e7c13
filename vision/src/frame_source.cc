#include "pickplace/vision/frame_source.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "pickplace/core/error.h"

namespace pickplace::vision {
namespace {

namespace fs = std::filesystem;

double SteadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

}  // namespace

const char* ToString(FrameStatus status) {
  switch (status) {
    case FrameStatus::kOk:
      return "ok";
    case FrameStatus::kEnd:
      return "end of frames";
    case FrameStatus::kNoFrame:
      return "no frame";
  }
  return "?";
}

struct VideoCaptureSource::Impl {
  std::string device;
  cv::VideoCapture capture;
  int grabbed = 0;
};

VideoCaptureSource::VideoCaptureSource(const std::string& device, int width_px, int height_px)
    : impl_(std::make_unique<Impl>()) {
  impl_->device = device;
  if (!impl_->capture.open(device, cv::CAP_V4L2) || !impl_->capture.isOpened()) {
    throw Error(
        fmt::format("{}: cannot open the camera (no V4L2 device there, or it is busy)", device));
  }
  if (width_px > 0 && height_px > 0) {
    impl_->capture.set(cv::CAP_PROP_FRAME_WIDTH, width_px);
    impl_->capture.set(cv::CAP_PROP_FRAME_HEIGHT, height_px);
  }
}

VideoCaptureSource::~VideoCaptureSource() = default;

FrameStatus VideoCaptureSource::Grab(Frame* frame, std::string* why) {
  cv::Mat image;
  const double t = SteadyNowS();
  if (!impl_->capture.read(image) || image.empty()) {
    if (why) *why = fmt::format("{}: the camera gave no frame", impl_->device);
    return FrameStatus::kNoFrame;
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  frame->image_bgr = image;
  frame->capture_time_s = t;
  frame->index = impl_->grabbed++;
  frame->name = fmt::format("frame {}", frame->index);
  return FrameStatus::kOk;
}

std::string VideoCaptureSource::Describe() const {
  return fmt::format("v4l2:{} ({}x{})", impl_->device,
                     static_cast<int>(impl_->capture.get(cv::CAP_PROP_FRAME_WIDTH)),
                     static_cast<int>(impl_->capture.get(cv::CAP_PROP_FRAME_HEIGHT)));
}

DirectorySource::DirectorySource(const fs::path& folder) : folder_(folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw Error(fmt::format("{}: not a folder of frames", folder.string()));
  }
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec) && IsImageFile(entry.path())) files_.push_back(entry.path());
  }
  std::sort(files_.begin(), files_.end());
  if (files_.empty()) throw Error(fmt::format("{}: no images (.png, .jpg, .bmp)", folder.string()));
}

FrameStatus DirectorySource::Grab(Frame* frame, std::string* why) {
  if (next_ >= size()) {
    if (why) *why = fmt::format("{}: all {} frames used", folder_.string(), size());
    return FrameStatus::kEnd;
  }
  const fs::path& file = files_[next_];
  cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (image.empty()) {
    if (why) *why = fmt::format("{}: not a readable image", file.string());
    return FrameStatus::kNoFrame;
  }
  frame->image_bgr = image;
  frame->capture_time_s = SteadyNowS();
  frame->index = next_++;
  frame->name = file.filename().string();
  return FrameStatus::kOk;
}

std::string DirectorySource::Describe() const {
  return fmt::format("dir:{} ({} frames)", folder_.string(), size());
}

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& spec) {
  if (spec.rfind("v4l2:", 0) == 0 && spec.size() > 5) {
    return std::make_unique<VideoCaptureSource>(spec.substr(5));
  }
  if (spec.rfind("dir:", 0) == 0 && spec.size() > 4) {
    return std::make_unique<DirectorySource>(spec.substr(4));
  }
  throw Error(fmt::format("camera '{}': expected sim, v4l2:/dev/videoN or dir:PATH", spec));
}

}  // namespace pickplace::vision
