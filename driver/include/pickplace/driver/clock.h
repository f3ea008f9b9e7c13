// The time base a driver runs on: the wall clock for a real arm (or the simulated arm served over
// UDP), a simulated clock for the simulated arm called in-process (sim/in_process_transport.h),
// where sleeping advances the simulation instead of waiting.
#pragma once

namespace pickplace::driver {

class Clock {
 public:
  virtual ~Clock() = default;
  // Seconds from the clock's own origin; never decreases.
  virtual double NowS() = 0;
  // Returns once NowS() >= t_s (at once when it already is).
  virtual void SleepUntilS(double t_s) = 0;
};

// std::chrono::steady_clock, from the moment of construction; sleeps with an absolute
// clock_nanosleep (the kernel's timer slack, tens of microseconds, is the jitter).
class SteadyClock : public Clock {
 public:
  SteadyClock();
  double NowS() override;
  void SleepUntilS(double t_s) override;

 private:
  long long origin_ns_ = 0;  // CLOCK_MONOTONIC at construction [ns]
};

}  // namespace pickplace::driver
