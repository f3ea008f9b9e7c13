// A scripted transport on a manual clock for the driver's own tests: every packet sent is kept,
// and a responder decides what (if anything) comes back.
#pragma once

#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "pickplace/driver/clock.h"
#include "pickplace/driver/transport.h"

namespace pickplace::driver::testing {

// Time moves only when slept through (or by the transport's waits).
class ManualClock : public Clock {
 public:
  double NowS() override { return now_s; }
  void SleepUntilS(double t_s) override { now_s = std::max(now_s, t_s); }
  double now_s = 0.0;
};

class FakeTransport : public Transport {
 public:
  // The reply to a request, or none (lost).
  using Responder = std::function<std::optional<Packet>(const Packet& request)>;
  explicit FakeTransport(Responder responder) : responder_(std::move(responder)) {}

  LinkStatus Send(const Packet& packet) override {
    sent.push_back(packet);
    if (std::optional<Packet> reply = responder_(packet)) inbox.push_back(*reply);
    return LinkStatus::kOk;
  }
  LinkStatus Receive(Packet* packet, double deadline_s) override {
    if (inbox.empty()) {
      clock_.SleepUntilS(deadline_s);
      return LinkStatus::kTimeout;
    }
    *packet = inbox.front();
    inbox.pop_front();
    return LinkStatus::kOk;
  }
  void Flush() override { inbox.clear(); }
  Clock& clock() override { return clock_; }
  std::string Describe() const override { return "fake"; }

  std::vector<Packet> sent;
  std::deque<Packet> inbox;

 private:
  Responder responder_;
  ManualClock clock_;
};

}  // namespace pickplace::driver::testing
