// The simulated arm served over UDP in real time, as a real arm answers (what
// `pickplace armsim --listen 127.0.0.1:PORT` runs): one 64-byte datagram per packet, each
// answered to its sender, with network faults to inject.
//
//   SimulatedArm arm(model, cell);
//   ArmServer server(&arm, ArmServerOptions{.port = 0, .drop_probability = 0.05});
//   std::atomic<bool> stop{false};
//   std::thread t([&] { server.Run(stop); });        // connect to server.port()
//
// The arm's time follows the wall clock from Run() on: the firmware and physics run every tick,
// and each packet acts at the tick it arrived in (the kernel's receive time stamp), also when the
// server itself was late to read it. Faults: each request and each reply is lost with
// drop_probability (independently); every reply leaves delay_s after its request arrived (the
// request acts at once). Datagrams that are not 64 bytes long are ignored.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <string>

#include "pickplace/sim/simulated_arm.h"

namespace pickplace::sim {

struct ArmServerOptions {
  std::string host = "127.0.0.1";  // IPv4 address to listen on
  int port = 0;                    // 0: a free port chosen by the system (port() says which)
  double drop_probability = 0.0;   // chance of losing each request and each reply, [0, 1]
  double delay_s = 0.0;            // every reply is sent this long after its request [s], >= 0
  uint64_t seed = 1;               // of the drops

  bool IsValid(std::string* why) const;
};

struct ArmServerStats {
  int received = 0;  // datagrams received
  int dropped = 0;   // requests and replies lost on purpose
  int ignored = 0;   // datagrams of the wrong size
  int replied = 0;   // replies sent
};

class ArmServer {
 public:
  // Binds the socket; throws pickplace::Error naming the address when it cannot. `arm` must
  // outlive the server and is used only from the thread that runs Run().
  ArmServer(SimulatedArm* arm, ArmServerOptions options);
  ~ArmServer();
  ArmServer(const ArmServer&) = delete;
  ArmServer& operator=(const ArmServer&) = delete;

  int port() const { return port_; }
  std::string address() const;  // "127.0.0.1:PORT"

  // Serves until `stop` is set (seen within a tick) or the arm's time reaches `until_s`.
  void Run(const std::atomic<bool>& stop, double until_s = std::numeric_limits<double>::infinity());
  const ArmServerStats& stats() const { return stats_; }

 private:
  SimulatedArm* arm_;
  ArmServerOptions options_;
  int fd_ = -1;
  int port_ = 0;
  ArmServerStats stats_;
};

}  // namespace pickplace::sim
