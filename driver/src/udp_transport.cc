#include "pickplace/driver/udp_transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "pickplace/core/error.h"

namespace pickplace::driver {
namespace {

constexpr int kMaxPort = 65535;
// Receive buffer larger than a packet, so an oversized datagram is seen whole and discarded.
constexpr size_t kReceiveBufferSize = 2048;

std::string ErrnoText(const char* what) {
  return fmt::format("{}: {}", what, std::strerror(errno));
}

}  // namespace

UdpTransport::UdpTransport(const std::string& host, int port)
    : address_(fmt::format("{}:{}", host, port)) {
  if (port < 1 || port > kMaxPort) {
    throw Error(fmt::format("udp: port {} of '{}' is not in 1..{}", port, address_, kMaxPort));
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (rc != 0 || found == nullptr) {
    throw Error(fmt::format("udp: cannot resolve '{}': {}", address_, gai_strerror(rc)));
  }
  sockaddr_in addr{};
  std::memcpy(&addr, found->ai_addr, sizeof(addr));
  freeaddrinfo(found);
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw Error(fmt::format("udp {}: {}", address_, ErrnoText("socket")));
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string why = ErrnoText("connect");
    close(fd_);
    throw Error(fmt::format("udp {}: {}", address_, why));
  }
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) close(fd_);
}

LinkStatus UdpTransport::Send(const Packet& packet) {
  const ssize_t n = send(fd_, packet.data(), packet.size(), 0);
  if (n == static_cast<ssize_t>(packet.size())) return LinkStatus::kOk;
  last_error_ = n < 0 ? ErrnoText("send") : fmt::format("send: {} of {} bytes", n, packet.size());
  return LinkStatus::kIoError;
}

LinkStatus UdpTransport::Receive(Packet* packet, double deadline_s) {
  uint8_t buffer[kReceiveBufferSize];
  for (;;) {
    const ssize_t n = recv(fd_, buffer, sizeof(buffer), 0);
    if (n == static_cast<ssize_t>(kPacketSize)) {
      std::memcpy(packet->data(), buffer, kPacketSize);
      return LinkStatus::kOk;
    }
    if (n >= 0) {
      ++discarded_;
      continue;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      last_error_ = ErrnoText("recv");
      return LinkStatus::kIoError;
    }
    const double remaining_s = deadline_s - clock_.NowS();
    if (remaining_s <= 0.0) return LinkStatus::kTimeout;
    pollfd pfd{fd_, POLLIN, 0};
    const timespec timeout{static_cast<time_t>(remaining_s),
                           static_cast<long>(std::fmod(remaining_s, 1.0) * 1e9)};
    if (ppoll(&pfd, 1, &timeout, nullptr) < 0 && errno != EINTR) {
      last_error_ = ErrnoText("poll");
      return LinkStatus::kIoError;
    }
  }
}

void UdpTransport::Flush() {
  uint8_t buffer[kReceiveBufferSize];
  while (recv(fd_, buffer, sizeof(buffer), 0) >= 0) {
  }
  // No server at the address: keep the reason for the watchdog's message.
  if (errno == ECONNREFUSED) last_error_ = ErrnoText("recv");
}

std::string UdpTransport::Describe() const { return "udp " + address_; }

}  // namespace pickplace::driver
