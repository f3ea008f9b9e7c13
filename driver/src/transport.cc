#include "pickplace/driver/transport.h"

namespace pickplace::driver {

const char* ToString(LinkStatus status) {
  switch (status) {
    case LinkStatus::kOk:
      return "ok";
    case LinkStatus::kTimeout:
      return "timeout";
    case LinkStatus::kIoError:
      return "i/o error";
  }
  return "?";
}

LinkStatus Transact(Transport& transport, std::span<Exchange> exchanges, double deadline_s) {
  transport.Flush();
  Clock& clock = transport.clock();
  int waiting = 0;
  bool io_error = false;
  for (Exchange& x : exchanges) {
    x.answered = false;
    x.sent_s = clock.NowS();
    if (transport.Send(x.request) == LinkStatus::kOk) {
      ++waiting;
    } else {
      io_error = true;
    }
  }
  Packet packet;
  while (waiting > 0) {
    const LinkStatus status = transport.Receive(&packet, deadline_s);
    if (status == LinkStatus::kTimeout) break;
    if (status == LinkStatus::kIoError) {
      io_error = true;
      break;
    }
    for (Exchange& x : exchanges) {
      if (!x.answered && Answers(packet, PacketId(x.request))) {
        x.reply = packet;
        x.answered = true;
        x.answered_s = clock.NowS();
        --waiting;
        break;
      }
    }
  }
  if (io_error) return LinkStatus::kIoError;
  for (const Exchange& x : exchanges) {
    if (!x.answered) return LinkStatus::kTimeout;
  }
  return LinkStatus::kOk;
}

}  // namespace pickplace::driver
