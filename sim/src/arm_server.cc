#include "pickplace/sim/arm_server.h"

#include "pickplace/sim/twin_link.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <time.h>
#include <cerrno>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <random>

#include "pickplace/core/error.h"
#include "pickplace/driver/clock.h"

namespace pickplace::sim {
namespace {

constexpr int kMaxPort = 65535;
// Larger than a packet, so an oversized datagram is seen whole and ignored.
constexpr size_t kReceiveBufferSize = 2048;

struct PendingReply {
  double due_s = 0.0;  // arm time to send it [s]
  driver::Packet packet{};
  sockaddr_in to{};
};

}  // namespace

bool ArmServerOptions::IsValid(std::string* why) const {
  if (port < 0 || port > kMaxPort) {
    *why = fmt::format("armsim: port must be in 0..{}, got {}", kMaxPort, port);
    return false;
  }
  if (!(drop_probability >= 0.0 && drop_probability <= 1.0)) {
    *why = fmt::format("armsim: drop probability must be in [0, 1], got {}", drop_probability);
    return false;
  }
  if (!(delay_s >= 0.0 && std::isfinite(delay_s))) {
    *why = fmt::format("armsim: delay must be >= 0 s, got {}", delay_s);
    return false;
  }
  return true;
}

ArmServer::ArmServer(SimulatedArm* arm, ArmServerOptions options)
    : arm_(arm), options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
  const std::string where = fmt::format("{}:{}", options_.host, options_.port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(options_.port));
  if (inet_pton(AF_INET, options_.host.c_str(), &addr.sin_addr) != 1) {
    throw Error(fmt::format("armsim: '{}' is not an IPv4 address", options_.host));
  }
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw Error(fmt::format("armsim {}: socket: {}", where, std::strerror(errno)));
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string reason = std::strerror(errno);
    close(fd_);
    throw Error(fmt::format("armsim: cannot listen on {}: {}", where, reason));
  }
  // Arrival time stamps for every datagram (see Run()).
  const int on = 1;
  setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
  socklen_t len = sizeof(addr);
  getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
}

ArmServer::~ArmServer() {
  if (fd_ >= 0) close(fd_);
}

std::string ArmServer::address() const { return fmt::format("{}:{}", options_.host, port_); }

void ArmServer::Run(const std::atomic<bool>& stop, double until_s) {
  driver::SteadyClock wall;
  const double offset = arm_->time_s();
  const double tick = arm_->options().tick_s;
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto drop = [&] {
    if (options_.drop_probability <= 0.0 || uniform(rng) >= options_.drop_probability) {
      return false;
    }
    ++stats_.dropped;
    return true;
  };
  std::deque<PendingReply> pending;
  const auto send = [&](const driver::Packet& p, const sockaddr_in& to) {
    if (sendto(fd_, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)) ==
        static_cast<ssize_t>(p.size())) {
      ++stats_.replied;
    }
  };
  uint8_t buffer[kReceiveBufferSize];
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  double last_arrival = 0.0;
  while (!stop.load() && arm_->time_s() < until_s) {
    double now = wall.NowS();
    double wake = now + tick;
    if (!pending.empty()) wake = std::min(wake, pending.front().due_s - offset);
    const double wait_s = std::max(0.0, wake - now);
    pollfd pfd{fd_, POLLIN, 0};
    const timespec timeout{static_cast<time_t>(wait_s),
                           static_cast<long>(std::fmod(wait_s, 1.0) * 1e9)};
    ppoll(&pfd, 1, &timeout, nullptr);
    // Each packet acts at its arrival (the kernel's time stamp), so a server that was not
    // scheduled for a while still runs the arm as a device would have; only its replies are late.
    for (;;) {
      sockaddr_in from{};
      iovec iov{buffer, sizeof(buffer)};
      msghdr msg{};
      msg.msg_name = &from;
      msg.msg_namelen = sizeof(from);
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof(control);
      const ssize_t n = recvmsg(fd_, &msg, 0);
      if (n < 0) break;
      ++stats_.received;
      now = wall.NowS();
      double arrival = now;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec stamp{};
          std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
          timespec real{};
          clock_gettime(CLOCK_REALTIME, &real);
          const double age = (real.tv_sec - stamp.tv_sec) + 1e-9 * (real.tv_nsec - stamp.tv_nsec);
          arrival = now - std::max(0.0, age);
        }
      }
      arrival = std::clamp(arrival, last_arrival, now);
      last_arrival = arrival;
      arm_->AdvanceTo(offset + arrival);
      driver::Packet reply;
      // The twin's questions are not the arm's traffic: never dropped or delayed.
      if (HandleTwinQuery(*arm_, std::span<const uint8_t>(buffer, static_cast<size_t>(n)),
                          &reply)) {
        send(reply, from);
        continue;
      }
      if (drop()) continue;
      if (!arm_->Handle(std::span<const uint8_t>(buffer, static_cast<size_t>(n)), &reply)) {
        ++stats_.ignored;
        continue;
      }
      if (drop()) continue;
      if (options_.delay_s > 0.0) {
        pending.push_back({offset + arrival + options_.delay_s, reply, from});
      } else {
        send(reply, from);
      }
    }
    now = wall.NowS();
    arm_->AdvanceTo(offset + now);
    while (!pending.empty() && pending.front().due_s <= offset + now) {
      send(pending.front().packet, pending.front().to);
      pending.pop_front();
    }
  }
}

}  // namespace pickplace::sim
