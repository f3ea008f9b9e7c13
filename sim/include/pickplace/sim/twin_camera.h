// The twin's camera as a frame source: each photo renders the cell as the simulated arm has it
// now (its joints and the balls where they lie, held or dropped), under the scene's light, with
// a fresh noise seed per frame; the capture time is the simulation's.
//
//   SimulatedArm arm(model, cell, scene.balls);
//   TwinCamera camera(twin, scene, TwinCamera::Watching(&arm));  // scene: light, board pose
//   vision::Frame frame;
//   camera.Grab(&frame, &why);                   // camera.last_scene() holds the truth
//
// The arm may run in this process (Watching) or be served by pickplace armsim (Asking: the
// twin's questions of twin_link.h).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "pickplace/sim/scene.h"
#include "pickplace/sim/simulated_arm.h"
#include "pickplace/sim/twin.h"
#include "pickplace/sim/twin_link.h"
#include "pickplace/vision/frame_source.h"

namespace pickplace::sim {

struct TwinCameraOptions {
  RenderOptions render;  // supersampling, blur, noise
  uint64_t seed = 1;     // the first frame's noise seed; each frame takes the next
  bool IsValid(std::string* why) const { return render.IsValid(why); }
};

class TwinCamera : public vision::FrameSource {
 public:
  // Poses the arm and the balls of a scene as they are now, and gives the arm's time [s]; false
  // with *why when it cannot.
  using Poser = std::function<bool(Scene* scene, double* time_s, std::string* why)>;
  static Poser Watching(const SimulatedArm* arm);
  static Poser Asking(RemoteTwin* remote);

  // `twin` must outlive the camera. Throws pickplace::Error on invalid options.
  TwinCamera(const Twin& twin, Scene scene, Poser poser, TwinCameraOptions options = {});

  vision::FrameStatus Grab(vision::Frame* frame, std::string* why) override;
  std::string Describe() const override { return "sim (the twin's camera)"; }

  // The scene of the last frame: where everything was when it was taken.
  const Scene& last_scene() const { return scene_; }
  int frames() const { return frames_; }

 private:
  const Twin* twin_;
  Scene scene_;
  Poser poser_;
  TwinCameraOptions options_;
  int frames_ = 0;
};

}  // namespace pickplace::sim
