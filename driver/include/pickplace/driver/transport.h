// How packets reach an arm: one interface, three transports (USB HID, UDP, and the simulated arm
// in-process: sim/in_process_transport.h). A transport moves whole 64-byte packets and owns the
// clock its arm runs on; matching replies to requests is Transact()'s job.
//
//   std::array<Exchange, 2> x;
//   x[0].request = Encode(Request{SetpointCommand{...}});
//   x[1].request = Encode(Request{PositionsQuery{}});
//   Transact(transport, x, transport.clock().NowS() + 0.01);   // both sent, then both replies
#pragma once

#include <span>
#include <string>

#include "pickplace/driver/clock.h"
#include "pickplace/driver/protocol.h"

namespace pickplace::driver {

enum class LinkStatus {
  kOk,
  kTimeout,  // nothing arrived before the deadline
  kIoError,  // the operating system or hidapi reported an error (Transport::last_error())
};
const char* ToString(LinkStatus status);

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends one packet.
  virtual LinkStatus Send(const Packet& packet) = 0;
  // The next packet to arrive before clock().NowS() reaches `deadline_s`; packets that are not
  // kPacketSize long are discarded on the way.
  virtual LinkStatus Receive(Packet* packet, double deadline_s) = 0;
  // Discards whatever has arrived and not been read (late replies to earlier requests).
  virtual void Flush() = 0;
  // The time base of this arm (the wall clock, or the simulation's).
  virtual Clock& clock() = 0;
  // "udp 127.0.0.1:5000", "hid 16c0:0486", "sim (in-process)".
  virtual std::string Describe() const = 0;
  // The last I/O error's description.
  const std::string& last_error() const { return last_error_; }

 protected:
  std::string last_error_;
};

// One request and its reply.
struct Exchange {
  Packet request{};
  Packet reply{};
  bool answered = false;
  double sent_s = 0.0;      // clock time the request was sent [s]
  double answered_s = 0.0;  // clock time its reply was read [s]
};

// Flushes late packets, sends every request in order, then reads until each has its reply (the
// first packet that Answers() it; packets answering none are dropped) or the clock passes
// `deadline_s`. The requests must have distinct ids: the protocol carries no sequence number, so
// the id is all that matches a reply to its request. kOk when all were answered, kTimeout when
// some were not, kIoError when sending or receiving failed.
LinkStatus Transact(Transport& transport, std::span<Exchange> exchanges, double deadline_s);

}  // namespace pickplace::driver
