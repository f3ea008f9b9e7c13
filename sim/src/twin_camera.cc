#include "pickplace/sim/twin_camera.h"

#include <fmt/format.h>

#include "pickplace/core/error.h"

namespace pickplace::sim {

TwinCamera::TwinCamera(const Twin& twin, Scene scene, const SimulatedArm* arm,
                       TwinCameraOptions options)
    : twin_(&twin), scene_(std::move(scene)), arm_(arm), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("TwinCameraOptions: " + why);
  if (arm_ == nullptr) throw Error("TwinCamera: needs the simulated arm");
}

vision::FrameStatus TwinCamera::Grab(vision::Frame* frame, std::string* why) {
  (void)why;
  arm_->PoseScene(&scene_);
  // The image alone: the truth a task needs is the scene itself.
  const RenderOutput shot =
      twin_->renderer().Render(scene_, options_.render, options_.seed + frames_);
  frame->image_bgr = shot.image;
  frame->capture_time_s = arm_->time_s();
  frame->index = frames_++;
  frame->name = fmt::format("photo_{:03d}", frame->index);
  return vision::FrameStatus::kOk;
}

}  // namespace pickplace::sim
