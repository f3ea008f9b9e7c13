#include "pickplace/driver/clock.h"

#include <time.h>

#include <cerrno>
#include <cmath>

namespace pickplace::driver {
namespace {

constexpr long long kNsPerS = 1000000000LL;

long long MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<long long>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

}  // namespace

SteadyClock::SteadyClock() : origin_ns_(MonotonicNs()) {}

double SteadyClock::NowS() { return static_cast<double>(MonotonicNs() - origin_ns_) * 1e-9; }

void SteadyClock::SleepUntilS(double t_s) {
  if (!(t_s > NowS())) return;
  const long long target = origin_ns_ + static_cast<long long>(std::ceil(t_s * 1e9));
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(target / kNsPerS);
  ts.tv_nsec = static_cast<long>(target % kNsPerS);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace pickplace::driver
