#include "pickplace/sim/in_process_transport.h"

#include <fmt/format.h>

#include "pickplace/core/error.h"

namespace pickplace::sim {

bool InProcessOptions::IsValid(std::string* why) const {
  if (!(drop_probability >= 0.0 && drop_probability <= 1.0)) {
    *why =
        fmt::format("in-process arm: drop_probability must be in [0, 1], got {}", drop_probability);
    return false;
  }
  return true;
}

InProcessTransport::InProcessTransport(SimulatedArm* arm, InProcessOptions options)
    : arm_(arm), options_(options), clock_(arm), rng_(options.seed) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
}

bool InProcessTransport::Drop() {
  if (options_.drop_probability <= 0.0 || uniform_(rng_) >= options_.drop_probability) return false;
  ++dropped_;
  return true;
}

driver::LinkStatus InProcessTransport::Send(const driver::Packet& packet) {
  if (Drop()) return driver::LinkStatus::kOk;
  driver::Packet reply;
  if (!arm_->Handle(packet, &reply) || Drop()) return driver::LinkStatus::kOk;
  if (count_ == kQueueSize) {  // the oldest is lost, as a full device buffer would lose it
    first_ = (first_ + 1) % kQueueSize;
    --count_;
  }
  queue_[(first_ + count_) % kQueueSize] = reply;
  ++count_;
  return driver::LinkStatus::kOk;
}

driver::LinkStatus InProcessTransport::Receive(driver::Packet* packet, double deadline_s) {
  if (count_ == 0) {
    arm_->AdvanceTo(deadline_s);
    return driver::LinkStatus::kTimeout;
  }
  *packet = queue_[first_];
  first_ = (first_ + 1) % kQueueSize;
  --count_;
  return driver::LinkStatus::kOk;
}

}  // namespace pickplace::sim
