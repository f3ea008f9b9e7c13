// The UDP transport against a responder on loopback: packets both ways, wrong-sized datagrams
// discarded, timeouts, flushing, and addresses that cannot work.
#include "pickplace/driver/udp_transport.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "pickplace/core/error.h"

namespace pickplace::driver {
namespace {

// A UDP socket on 127.0.0.1 that answers each datagram with `extra` first (if not empty), then
// with the datagram itself.
class EchoServer {
 public:
  explicit EchoServer(std::vector<uint8_t> extra = {}) : extra_(std::move(extra)) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    socklen_t len = sizeof(addr);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~EchoServer() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  int port() const { return port_; }

 private:
  void Serve() {
    uint8_t buffer[256];
    while (!stop_) {
      pollfd pfd{fd_, POLLIN, 0};
      if (poll(&pfd, 1, 10) <= 0) continue;
      sockaddr_in from{};
      socklen_t len = sizeof(from);
      const ssize_t n =
          recvfrom(fd_, buffer, sizeof(buffer), 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n < 0) continue;
      const auto* to = reinterpret_cast<const sockaddr*>(&from);
      if (!extra_.empty()) sendto(fd_, extra_.data(), extra_.size(), 0, to, len);
      sendto(fd_, buffer, static_cast<size_t>(n), 0, to, len);
    }
  }
  std::vector<uint8_t> extra_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(UdpTransportTest, PacketsGoBothWays) {
  EchoServer server;
  UdpTransport udp("127.0.0.1", server.port());
  EXPECT_EQ(udp.Describe(), "udp 127.0.0.1:" + std::to_string(server.port()));
  const Packet p = Encode(Request{SetpointCommand{5.0f, SetpointMode::kLinear, {1, 2, 3}}});
  ASSERT_EQ(udp.Send(p), LinkStatus::kOk);
  Packet back{};
  ASSERT_EQ(udp.Receive(&back, udp.clock().NowS() + 2.0), LinkStatus::kOk);
  EXPECT_EQ(back, p);
}

TEST(UdpTransportTest, WrongSizedDatagramsAreDiscarded) {
  EchoServer server(std::vector<uint8_t>(20, 7));
  UdpTransport udp("localhost", server.port());
  const Packet p = Encode(Request{PositionsQuery{}});
  ASSERT_EQ(udp.Send(p), LinkStatus::kOk);
  Packet back{};
  ASSERT_EQ(udp.Receive(&back, udp.clock().NowS() + 2.0), LinkStatus::kOk);
  EXPECT_EQ(back, p);
  EXPECT_EQ(udp.discarded(), 1);
}

TEST(UdpTransportTest, NothingArrivingTimesOut) {
  EchoServer server;
  UdpTransport udp("127.0.0.1", server.port());
  Packet back{};
  const double start = udp.clock().NowS();
  EXPECT_EQ(udp.Receive(&back, start + 0.02), LinkStatus::kTimeout);
  EXPECT_GE(udp.clock().NowS(), start + 0.02);
}

TEST(UdpTransportTest, FlushDropsWhatIsWaiting) {
  EchoServer server;
  UdpTransport udp("127.0.0.1", server.port());
  ASSERT_EQ(udp.Send(Encode(Request{PositionsQuery{}})), LinkStatus::kOk);
  // Let the echo arrive, then flush it.
  udp.clock().SleepUntilS(udp.clock().NowS() + 0.2);
  udp.Flush();
  Packet back{};
  EXPECT_EQ(udp.Receive(&back, udp.clock().NowS() + 0.01), LinkStatus::kTimeout);
}

TEST(UdpTransportTest, BadAddressesThrowNamingThem) {
  EXPECT_THROW(UdpTransport("127.0.0.1", 0), Error);
  EXPECT_THROW(UdpTransport("127.0.0.1", 70000), Error);
  try {
    UdpTransport("no such host.invalid", 5000);
    FAIL() << "resolved an invalid name";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no such host.invalid"), std::string::npos);
  }
}

}  // namespace
}  // namespace pickplace::driver
