#include "pickplace/sim/twin_camera.h"

#include <fmt/format.h>

#include "pickplace/core/error.h"

namespace pickplace::sim {

TwinCamera::Poser TwinCamera::Watching(const SimulatedArm* arm) {
  return [arm](Scene* scene, double* time_s, std::string*) {
    arm->PoseScene(scene);
    *time_s = arm->time_s();
    return true;
  };
}

TwinCamera::Poser TwinCamera::Asking(RemoteTwin* remote) {
  return [remote](Scene* scene, double* time_s, std::string* why) {
    if (!remote->PoseScene(scene, why)) return false;
    *time_s = remote->time_s();
    return true;
  };
}

TwinCamera::TwinCamera(const Twin& twin, Scene scene, Poser poser, TwinCameraOptions options)
    : twin_(&twin), scene_(std::move(scene)), poser_(std::move(poser)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("TwinCameraOptions: " + why);
  if (!poser_) throw Error("TwinCamera: needs the arm it watches");
}

vision::FrameStatus TwinCamera::Grab(vision::Frame* frame, std::string* why) {
  double time_s = 0.0;
  if (!poser_(&scene_, &time_s, why)) return vision::FrameStatus::kNoFrame;
  // The image alone: the truth a task needs is the scene itself.
  const RenderOutput shot =
      twin_->renderer().Render(scene_, options_.render, options_.seed + frames_);
  frame->image_bgr = shot.image;
  frame->capture_time_s = time_s;
  frame->index = frames_++;
  frame->name = fmt::format("photo_{:03d}", frame->index);
  return vision::FrameStatus::kOk;
}

}  // namespace pickplace::sim
