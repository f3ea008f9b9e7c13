#include "pickplace/sim/sort_scene.h"

#include <fmt/format.h>

#include "pickplace/core/error.h"
#include "pickplace/core/yaml.h"

namespace pickplace::sim {

BallSceneOptions SortSceneOptions(int balls) {
  // The lab's variety: real balls' colours and sizes, warm to bluish light, distractors.
  BallSceneOptions o = BallSceneOptions::LabVariety();
  o.balls = balls;
  o.off_board_fraction = 0.15;
  o.touching_fraction = 0.25;
  o.gripper_probability = 0.0;
  o.min_light = 0.6;
  o.max_light = 1.4;
  return o;
}

Scene SampleSortScene(const Twin& twin, int balls, uint64_t seed) {
  if (balls < 1 || balls > kMaxSortBalls) {
    throw Error(
        fmt::format("--balls {}: a sorting scene holds 1 to {} balls", balls, kMaxSortBalls));
  }
  return SampleBallScene(twin, SortSceneOptions(balls), seed);
}

Scene ReadSortScene(const Twin& twin, const std::filesystem::path& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  for (const std::string& key : root.Keys()) {
    if (key != "balls" && key != "light") root[key].Fail("unknown key (expected balls, light)");
  }
  Scene scene = twin.EmptyScene();
  scene.arm.reset();
  const YamlNode balls = root["balls"];
  const size_t n = balls.SequenceSize();
  if (n < 1 || n > static_cast<size_t>(kMaxSortBalls)) {
    balls.Fail(fmt::format("must list 1 to {} balls, got {}", kMaxSortBalls, n));
  }
  for (size_t i = 0; i < n; ++i) {
    const YamlNode b = balls.At(i);
    for (const std::string& key : b.Keys()) {
      if (key != "color" && key != "position_mm" && key != "radius_mm") {
        b[key].Fail("unknown key (expected color, position_mm, radius_mm)");
      }
    }
    Ball ball;
    ball.color = b["color"].AsString();
    if (!scene.appearance.balls.count(ball.color)) {
      b["color"].Fail(fmt::format("the twin has no ball colour '{}'", ball.color));
    }
    ball.p_base = b["position_mm"].AsVector<3>();
    ball.radius_mm = b.Has("radius_mm") ? b["radius_mm"].AsDoubleInRange(5.0, 30.0)
                                        : twin.cell().BallRadius(ball.color);
    scene.balls.push_back(ball);
  }
  if (root.Has("light")) scene.lighting.level = root["light"].AsDoubleInRange(0.2, 3.0);
  return scene;
}

}  // namespace pickplace::sim
