// Transact(): requests sent together, each matched to its own reply by id, late and foreign
// packets dropped, and a lost reply reported as a timeout at the deadline.
#include "pickplace/driver/transport.h"

#include <gtest/gtest.h>

#include "fake_transport.h"

namespace pickplace::driver {
namespace {

using testing::FakeTransport;

const Packet kQuery = Encode(Request{PositionsQuery{}});
const Packet kSetpoint = Encode(Request{SetpointCommand{5.0f, SetpointMode::kLinear, {1, 2, 3}}});

Packet PositionsAt(float q1) {
  PositionsReport r;
  r.position_deg = {q1, 0, 0};
  return Encode(Reply{r});
}

TEST(TransportTest, RepliesAreMatchedToTheirRequestsById) {
  // The device answers the query first and the setpoint after it.
  FakeTransport* link_ptr = nullptr;
  FakeTransport link([&](const Packet& request) -> std::optional<Packet> {
    if (PacketId(request) == 1848) return std::nullopt;
    link_ptr->inbox.push_back(PositionsAt(7.0f));
    return Encode(Reply{SetpointAck{}});
  });
  link_ptr = &link;
  std::array<Exchange, 2> x;
  x[0].request = kSetpoint;
  x[1].request = kQuery;
  EXPECT_EQ(Transact(link, x, 1.0), LinkStatus::kOk);
  ASSERT_TRUE(x[0].answered && x[1].answered);
  EXPECT_EQ(PacketId(x[0].reply), 1848u);
  Reply reply;
  ASSERT_EQ(DecodeReply(x[1].reply, &reply), DecodeStatus::kOk);
  EXPECT_EQ(std::get<PositionsReport>(reply).position_deg[0], 7.0f);
  ASSERT_EQ(link.sent.size(), 2u);
  EXPECT_EQ(PacketId(link.sent[0]), 1848u);  // sent in order
  EXPECT_EQ(PacketId(link.sent[1]), 1910u);
}

TEST(TransportTest, ALostReplyTimesOutAtTheDeadline) {
  FakeTransport link([](const Packet& request) -> std::optional<Packet> {
    if (PacketId(request) == 1848) return std::nullopt;
    return PositionsAt(7.0f);
  });
  std::array<Exchange, 2> x;
  x[0].request = kSetpoint;
  x[1].request = kQuery;
  EXPECT_EQ(Transact(link, x, 0.25), LinkStatus::kTimeout);
  EXPECT_FALSE(x[0].answered);
  EXPECT_TRUE(x[1].answered);
  EXPECT_DOUBLE_EQ(link.clock().NowS(), 0.25);  // waited to the deadline for the ack
}

TEST(TransportTest, ForeignAndLatePacketsAreDropped) {
  FakeTransport link([&](const Packet& request) -> std::optional<Packet> {
    if (PacketId(request) == 1910) return PositionsAt(3.0f);
    return Encode(Reply{SetpointAck{}});
  });
  // A stale reply waiting in the inbox is flushed before sending.
  link.inbox.push_back(PositionsAt(-5.0f));
  std::array<Exchange, 2> x;
  x[0].request = kSetpoint;
  x[1].request = kQuery;
  EXPECT_EQ(Transact(link, x, 1.0), LinkStatus::kOk);
  Reply reply;
  ASSERT_EQ(DecodeReply(x[1].reply, &reply), DecodeStatus::kOk);
  EXPECT_EQ(std::get<PositionsReport>(reply).position_deg[0], 3.0f);
  EXPECT_EQ(PacketId(x[0].reply), 1848u);
  EXPECT_DOUBLE_EQ(link.clock().NowS(), 0.0);  // no waiting when everything answered
}

TEST(TransportTest, AnUnknownCommandAnswerMatchesItsRequest) {
  FakeTransport link([](const Packet& request) -> std::optional<Packet> {
    return UnknownCommandReply(PacketId(request));
  });
  std::array<Exchange, 1> x;
  x[0].request = kQuery;
  EXPECT_EQ(Transact(link, x, 1.0), LinkStatus::kOk);
  EXPECT_EQ(PacketId(x[0].reply), 99u);
}

}  // namespace
}  // namespace pickplace::driver
