// The twin's own questions to a simulated arm served over UDP (pickplace armsim): where its balls
// are and where its joints truly are, so a twin camera in another process renders what that arm
// is doing. Twin-only ids, outside the arm's protocol (a real arm answers them with 99):
//
// | id   | request payload (float32) | reply payload (float32)                                |
// | 7000 | ball index                | index, ball count, x, y, z [mm, base], held (0 / 1)     |
// | 7001 | none                      | q1, q2, q3 [deg] (no encoder noise), arm time [s]        |
//
//   RemoteTwin remote("127.0.0.1", 5000);
//   if (!remote.PoseScene(&scene, &why)) ...;   // scene.balls and the arm as the server has them
#pragma once

#include <memory>
#include <span>
#include <string>

#include "pickplace/driver/protocol.h"
#include "pickplace/driver/udp_transport.h"
#include "pickplace/sim/scene.h"
#include "pickplace/sim/simulated_arm.h"

namespace pickplace::sim {

inline constexpr uint32_t kTwinBallId = 7000;
inline constexpr uint32_t kTwinJointsId = 7001;

// The server side: answers a twin query from `arm` and returns true, or returns false for any
// other packet.
bool HandleTwinQuery(const SimulatedArm& arm, std::span<const uint8_t> request,
                     driver::Packet* reply);

// The client side, over its own socket to the server.
class RemoteTwin {
 public:
  // Throws pickplace::Error naming the address when the socket cannot be made.
  RemoteTwin(const std::string& host, int port, const motion::RobotModel& model);

  // Replaces the positions of scene->balls with the server's and poses the arm where its joints
  // are. The server must hold as many balls as the scene (the same scene on both sides); false
  // with *why when it does not answer or does not match.
  bool PoseScene(Scene* scene, std::string* why);
  // The server's arm time at the last PoseScene [s].
  double time_s() const { return time_s_; }

 private:
  bool Ask(const driver::Packet& request, driver::Packet* reply, std::string* why);

  driver::UdpTransport link_;
  motion::ArmCollisionModel arm_;
  double time_s_ = 0.0;
};

}  // namespace pickplace::sim
