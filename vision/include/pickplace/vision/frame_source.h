// Where a task's photos come from: a camera, a folder of frames replayed in order, or the twin
// (sim::TwinCamera renders the simulated cell). One interface, so the sorting, tracking and
// tic-tac-toe tasks run the same code on each.
//
//   std::unique_ptr<FrameSource> camera = OpenFrameSource("v4l2:/dev/video0");  // or "dir:PATH"
//   Frame frame;
//   if (const FrameStatus s = camera->Grab(&frame); s != FrameStatus::kOk) ... ;
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace pickplace::vision {

struct Frame {
  cv::Mat image_bgr;          // 8-bit BGR
  double capture_time_s = 0;  // when the image was exposed, on the source's clock [s]
  int index = 0;              // 0, 1, ... in the order grabbed
  std::string name;           // a file name, or "frame 12"
};

enum class FrameStatus {
  kOk,
  kEnd,      // a replayed folder has no more frames
  kNoFrame,  // the device gave no frame (unplugged, busy, timed out)
};
const char* ToString(FrameStatus status);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; `why` (may be null) says what went wrong otherwise.
  virtual FrameStatus Grab(Frame* frame, std::string* why) = 0;
  // "v4l2:/dev/video0 (800x600)", "dir:frames (14 frames)", "sim".
  virtual std::string Describe() const = 0;
};

// A V4L2 camera through OpenCV's VideoCapture. Throws pickplace::Error naming the device when it
// cannot be opened.
class VideoCaptureSource : public FrameSource {
 public:
  // `width_px` / `height_px` > 0 ask the device for that size.
  explicit VideoCaptureSource(const std::string& device, int width_px = 0, int height_px = 0);
  ~VideoCaptureSource() override;
  FrameStatus Grab(Frame* frame, std::string* why) override;
  std::string Describe() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The images of a folder (.png, .jpg, .jpeg, .bmp) in name order, one per Grab. Throws
// pickplace::Error naming the folder when it is missing or holds no image.
class DirectorySource : public FrameSource {
 public:
  explicit DirectorySource(const std::filesystem::path& folder);
  FrameStatus Grab(Frame* frame, std::string* why) override;
  std::string Describe() const override;
  int size() const { return static_cast<int>(files_.size()); }

 private:
  std::filesystem::path folder_;
  std::vector<std::filesystem::path> files_;
  int next_ = 0;
};

// "v4l2:/dev/videoN" or "dir:PATH"; throws pickplace::Error for another form (the twin's "sim"
// is opened by the application, which owns the simulation).
std::unique_ptr<FrameSource> OpenFrameSource(const std::string& spec);

}  // namespace pickplace::vision
