// The simulated arm as a transport, called directly on a simulated clock: the driver's sleeps
// advance the simulation, so a run takes the arm's time, not the wall's (a 2 s trajectory runs in
// milliseconds), and is deterministic for a seed. The twin's default arm.
//
//   SimulatedArm arm(model, cell, balls);
//   InProcessTransport link(&arm);
//   driver::ArmDriver driver(link, model);
//   driver.Execute(trajectory, checker);          // arm.time_s() has advanced by ~ its duration
//
// Packets can be dropped at random (requests and replies independently) to exercise the driver's
// watchdog and retries without a network; a reply is otherwise there at once.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "pickplace/driver/clock.h"
#include "pickplace/driver/transport.h"
#include "pickplace/sim/simulated_arm.h"

namespace pickplace::sim {

struct InProcessOptions {
  double drop_probability = 0.0;  // chance of losing each request and each reply, [0, 1]
  uint64_t seed = 1;              // of the drops

  bool IsValid(std::string* why) const;
};

// The simulation's time as a driver::Clock: sleeping runs the arm up to the wake-up time.
class SimulatedClock : public driver::Clock {
 public:
  explicit SimulatedClock(SimulatedArm* arm) : arm_(arm) {}
  double NowS() override { return arm_->time_s(); }
  void SleepUntilS(double t_s) override { arm_->AdvanceTo(t_s); }

 private:
  SimulatedArm* arm_;
};

class InProcessTransport : public driver::Transport {
 public:
  // `arm` must outlive the transport. Throws pickplace::Error on invalid options.
  explicit InProcessTransport(SimulatedArm* arm, InProcessOptions options = {});

  driver::LinkStatus Send(const driver::Packet& packet) override;
  // A reply waiting is returned at once; otherwise the simulation runs to the deadline.
  driver::LinkStatus Receive(driver::Packet* packet, double deadline_s) override;
  void Flush() override { count_ = 0; }
  driver::Clock& clock() override { return clock_; }
  std::string Describe() const override { return "sim (in-process)"; }

  int dropped() const { return dropped_; }

 private:
  static constexpr int kQueueSize = 8;  // replies waiting to be read (the driver reads each cycle)

  bool Drop();

  SimulatedArm* arm_;
  InProcessOptions options_;
  SimulatedClock clock_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::array<driver::Packet, kQueueSize> queue_{};
  int first_ = 0;
  int count_ = 0;
  int dropped_ = 0;
};

}  // namespace pickplace::sim
