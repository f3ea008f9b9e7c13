#include "pickplace/sim/twin_link.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

#include "pickplace/core/units.h"

namespace pickplace::sim {
namespace {

// Attempts at one question before the server counts as silent, and the wait for each [s].
constexpr int kAttempts = 5;
constexpr double kReplyTimeoutS = 0.05;

driver::Packet Make(uint32_t id, std::span<const float> values) {
  driver::Packet p{};
  std::memcpy(p.data(), &id, sizeof(id));
  std::memcpy(p.data() + driver::kPayloadOffset, values.data(), values.size() * sizeof(float));
  return p;
}

float FloatAt(std::span<const uint8_t> bytes, int i) {
  float v = 0.0f;
  std::memcpy(&v, bytes.data() + driver::kPayloadOffset + i * sizeof(float), sizeof(float));
  return v;
}

}  // namespace

bool HandleTwinQuery(const SimulatedArm& arm, std::span<const uint8_t> request,
                     driver::Packet* reply) {
  if (request.size() != driver::kPacketSize) return false;
  const uint32_t id = driver::PacketId(request);
  if (id == kTwinBallId) {
    const float index = FloatAt(request, 0);
    const int n = static_cast<int>(arm.balls().size());
    const int i = std::isfinite(index) ? static_cast<int>(index) : -1;
    std::array<float, 6> v{index, static_cast<float>(n), 0, 0, 0, 0};
    if (i >= 0 && i < n) {
      const Eigen::Vector3d& p = arm.balls()[i].p_base;
      v = {index,
           static_cast<float>(n),
           static_cast<float>(p.x()),
           static_cast<float>(p.y()),
           static_cast<float>(p.z()),
           arm.held_ball() == i ? 1.0f : 0.0f};
    }
    *reply = Make(id, v);
    return true;
  }
  if (id == kTwinJointsId) {
    const JointVector& q = arm.position();
    const std::array<float, 4> v{
        static_cast<float>(RadToDeg(q[0])), static_cast<float>(RadToDeg(q[1])),
        static_cast<float>(RadToDeg(q[2])), static_cast<float>(arm.time_s())};
    *reply = Make(id, v);
    return true;
  }
  return false;
}

RemoteTwin::RemoteTwin(const std::string& host, int port, const motion::RobotModel& model)
    : link_(host, port), arm_(model) {}

bool RemoteTwin::Ask(const driver::Packet& request, driver::Packet* reply, std::string* why) {
  const uint32_t id = driver::PacketId(request);
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    std::array<driver::Exchange, 1> x;
    x[0].request = request;
    if (driver::Transact(link_, x, link_.clock().NowS() + kReplyTimeoutS) ==
            driver::LinkStatus::kOk &&
        driver::PacketId(x[0].reply) == id) {
      *reply = x[0].reply;
      return true;
    }
  }
  if (why) {
    *why = fmt::format(
        "{}: the simulated arm does not answer the twin's question {} (is it "
        "pickplace armsim?)",
        link_.Describe(), id);
  }
  return false;
}

bool RemoteTwin::PoseScene(Scene* scene, std::string* why) {
  driver::Packet reply;
  if (!Ask(Make(kTwinJointsId, {}), &reply, why)) return false;
  JointVector q;
  for (int j = 0; j < motion::kNumJoints; ++j) q[j] = DegToRad(FloatAt(reply, j));
  time_s_ = FloatAt(reply, 3);
  scene->joint_angles = q;
  scene->arm = arm_.Pose(q);
  for (int i = 0; i < static_cast<int>(scene->balls.size()); ++i) {
    const std::array<float, 1> index{static_cast<float>(i)};
    if (!Ask(Make(kTwinBallId, index), &reply, why)) return false;
    const int count = static_cast<int>(FloatAt(reply, 1));
    if (count != static_cast<int>(scene->balls.size())) {
      if (why) {
        *why = fmt::format(
            "the simulated arm holds {} balls, this scene {}: give both the same "
            "scene (--seed and --balls, or --scene)",
            count, scene->balls.size());
      }
      return false;
    }
    scene->balls[i].p_base =
        Eigen::Vector3d(FloatAt(reply, 2), FloatAt(reply, 3), FloatAt(reply, 4));
    scene->balls[i].in_gripper = FloatAt(reply, 5) > 0.5f;
  }
  return true;
}

}  // namespace pickplace::sim
