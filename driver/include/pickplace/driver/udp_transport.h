// The arm's packets over UDP: one 64-byte datagram per packet, to a simulated arm served by
// `pickplace armsim --listen HOST:PORT` (sim/arm_server.h) or anything else that speaks the
// protocol. The socket is connected, so only the arm's datagrams are received; an ICMP "port
// unreachable" (no server) surfaces as an I/O error on the next receive.
//
//   UdpTransport udp("127.0.0.1", 5000);     // throws pickplace::Error for a bad address
//   ArmDriver driver(udp, model);
#pragma once

#include <string>

#include "pickplace/driver/clock.h"
#include "pickplace/driver/transport.h"

namespace pickplace::driver {

class UdpTransport : public Transport {
 public:
  // `host` is an IPv4 address or a name resolving to one; `port` in 1..65535. Throws
  // pickplace::Error naming the address when it cannot be resolved or the socket not made.
  UdpTransport(const std::string& host, int port);
  ~UdpTransport() override;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  LinkStatus Send(const Packet& packet) override;
  LinkStatus Receive(Packet* packet, double deadline_s) override;
  void Flush() override;
  Clock& clock() override { return clock_; }
  std::string Describe() const override;

  // Datagrams of the wrong size discarded so far.
  int discarded() const { return discarded_; }

 private:
  int fd_ = -1;
  std::string address_;  // "host:port" for messages
  SteadyClock clock_;
  int discarded_ = 0;
};

}  // namespace pickplace::driver
