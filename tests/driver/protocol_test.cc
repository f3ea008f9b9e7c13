// The packet codec: exact bytes for each command (the protocol notes' layout), round trips of
// every request and reply, reply matching, and a property test over many random, truncated and
// oversized buffers that the decoder never misreads or reads out of bounds.
#include "pickplace/driver/protocol.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "pickplace/testing/test_support.h"

namespace pickplace::driver {
namespace {

uint32_t U32At(const Packet& p, size_t offset) {
  return p[offset] | (p[offset + 1] << 8) | (p[offset + 2] << 16) |
         (static_cast<uint32_t>(p[offset + 3]) << 24);
}

float FloatAt(const Packet& p, int slot) {
  return std::bit_cast<float>(U32At(p, kPayloadOffset + 4 * slot));
}

void ExpectZeroFrom(const Packet& p, size_t first) {
  for (size_t i = first; i < p.size(); ++i) EXPECT_EQ(p[i], 0) << "byte " << i;
}

void SetFloat(Packet* p, int slot, float v) {
  const uint32_t u = std::bit_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i)
    (*p)[kPayloadOffset + 4 * slot + i] = static_cast<uint8_t>(u >> (8 * i));
}

TEST(ProtocolTest, SetpointBytesAreTheNotesLayout) {
  const Packet p =
      Encode(Request{SetpointCommand{1000.0f, SetpointMode::kSinusoidal, {10.0f, -20.5f, 30.0f}}});
  // 1848 = 0x0738, little-endian.
  EXPECT_EQ(p[0], 0x38);
  EXPECT_EQ(p[1], 0x07);
  EXPECT_EQ(p[2], 0x00);
  EXPECT_EQ(p[3], 0x00);
  // 1000.0f = 0x447A0000, little-endian at bytes 4-7.
  EXPECT_EQ(p[4], 0x00);
  EXPECT_EQ(p[5], 0x00);
  EXPECT_EQ(p[6], 0x7A);
  EXPECT_EQ(p[7], 0x44);
  EXPECT_EQ(FloatAt(p, 1), 1.0f);  // mode
  EXPECT_EQ(FloatAt(p, 2), 10.0f);
  EXPECT_EQ(FloatAt(p, 3), -20.5f);
  EXPECT_EQ(FloatAt(p, 4), 30.0f);
  ExpectZeroFrom(p, kPayloadOffset + 5 * 4);
}

TEST(ProtocolTest, GripperIsOneRawByte) {
  const Packet p = Encode(Request{GripperCommand{180}});
  EXPECT_EQ(U32At(p, 0), 1962u);
  EXPECT_EQ(p[4], 180);  // the byte itself, not a float
  ExpectZeroFrom(p, 5);
  Request back;
  ASSERT_EQ(DecodeRequest(p, &back), DecodeStatus::kOk);
  EXPECT_EQ(std::get<GripperCommand>(back).command, 180);
}

TEST(ProtocolTest, QueriesCarryTheIdAlone) {
  const Packet positions = Encode(Request{PositionsQuery{}});
  EXPECT_EQ(U32At(positions, 0), 1910u);
  ExpectZeroFrom(positions, 4);
  const Packet velocities = Encode(Request{VelocitiesQuery{}});
  EXPECT_EQ(U32At(velocities, 0), 1822u);
  ExpectZeroFrom(velocities, 4);
}

TEST(ProtocolTest, RepliesAreMotorCountThenPerMotorValues) {
  PositionsReport r;
  r.setpoint_deg = {1.0f, 2.0f, 3.0f};
  r.position_deg = {-1.0f, -2.0f, -3.0f};
  const Packet p = Encode(Reply{r});
  EXPECT_EQ(U32At(p, 0), 1910u);
  EXPECT_EQ(FloatAt(p, 0), 3.0f);
  EXPECT_EQ(FloatAt(p, 1), 1.0f);   // motor 1 setpoint
  EXPECT_EQ(FloatAt(p, 2), -1.0f);  // motor 1 position
  EXPECT_EQ(FloatAt(p, 5), 3.0f);   // motor 3 setpoint
  EXPECT_EQ(FloatAt(p, 6), -3.0f);  // motor 3 position
  ExpectZeroFrom(p, kPayloadOffset + 7 * 4);

  VelocitiesReport v;
  v.velocity_setpoint_deg_s = {10, 20, 30};
  v.velocity_deg_s = {11, 21, 31};
  v.effort = {0.5f, 0.25f, 0.125f};
  const Packet q = Encode(Reply{v});
  EXPECT_EQ(U32At(q, 0), 1822u);
  EXPECT_EQ(FloatAt(q, 0), 3.0f);
  EXPECT_EQ(FloatAt(q, 4), 20.0f);   // motor 2 velocity setpoint
  EXPECT_EQ(FloatAt(q, 5), 21.0f);   // motor 2 velocity
  EXPECT_EQ(FloatAt(q, 9), 0.125f);  // motor 3 effort
  ExpectZeroFrom(q, kPayloadOffset + 10 * 4);

  const Packet ack = Encode(Reply{SetpointAck{}});
  EXPECT_EQ(U32At(ack, 0), 1848u);
  ExpectZeroFrom(ack, 4);
}

TEST(ProtocolTest, EveryCommandRoundTrips) {
  std::mt19937_64 rng(testing::TestSeed());
  std::uniform_real_distribution<float> deg(-180.0f, 180.0f);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<Request> requests = {
        SetpointCommand{std::abs(deg(rng)) * 10.0f,
                        trial % 2 ? SetpointMode::kLinear : SetpointMode::kSinusoidal,
                        {deg(rng), deg(rng), deg(rng)}},
        PositionsQuery{}, VelocitiesQuery{}, GripperCommand{static_cast<uint8_t>(byte(rng))}};
    for (const Request& request : requests) {
      Request back;
      ASSERT_EQ(DecodeRequest(Encode(request), &back), DecodeStatus::kOk);
      EXPECT_EQ(back, request);
      EXPECT_EQ(IdOf(back), IdOf(request));
    }
    const std::vector<Reply> replies = {
        SetpointAck{},
        PositionsReport{{deg(rng), deg(rng), deg(rng)}, {deg(rng), deg(rng), deg(rng)}},
        VelocitiesReport{{deg(rng), deg(rng), deg(rng)},
                         {deg(rng), deg(rng), deg(rng)},
                         {deg(rng), deg(rng), deg(rng)}},
        GripperAck{}, UnknownCommandReport{static_cast<uint32_t>(rng())}};
    for (const Reply& reply : replies) {
      Reply back;
      ASSERT_EQ(DecodeReply(Encode(reply), &back), DecodeStatus::kOk);
      EXPECT_EQ(back, reply);
    }
  }
}

TEST(ProtocolTest, UnknownIdsAreAnsweredWith99) {
  Packet p{};
  p[0] = 0x39;  // 1849, not a command
  p[1] = 0x07;
  Request request;
  EXPECT_EQ(DecodeRequest(p, &request), DecodeStatus::kUnknownId);
  const Packet reply = UnknownCommandReply(1849);
  EXPECT_EQ(U32At(reply, 0), 99u);
  EXPECT_EQ(U32At(reply, 4), 1849u);
  ExpectZeroFrom(reply, 8);
  EXPECT_TRUE(Answers(reply, 1849));
  EXPECT_FALSE(Answers(reply, 1848));
  Reply decoded;
  ASSERT_EQ(DecodeReply(reply, &decoded), DecodeStatus::kOk);
  EXPECT_EQ(std::get<UnknownCommandReport>(decoded).unknown_id, 1849u);
}

TEST(ProtocolTest, RepliesMatchTheirRequestById) {
  const Packet positions = Encode(Reply{PositionsReport{}});
  EXPECT_TRUE(Answers(positions, 1910));
  EXPECT_FALSE(Answers(positions, 1848));
  EXPECT_FALSE(Answers(positions, 1822));
  const std::array<uint8_t, 10> short_packet{0x76, 0x07};
  EXPECT_FALSE(Answers(short_packet, 1910));  // 1910 = 0x0776, but not a whole packet
}

TEST(ProtocolTest, MalformedPayloadsAreRejected) {
  const Packet good = Encode(Request{SetpointCommand{10.0f, SetpointMode::kLinear, {1, 2, 3}}});
  Request request;
  const auto with = [&](int slot, float v) {
    Packet p = good;
    SetFloat(&p, slot, v);
    return DecodeRequest(p, &request);
  };
  EXPECT_EQ(with(1, 2.0f), DecodeStatus::kBadField);   // mode 2
  EXPECT_EQ(with(1, 0.5f), DecodeStatus::kBadField);   // mode 0.5
  EXPECT_EQ(with(0, -1.0f), DecodeStatus::kBadField);  // negative duration
  EXPECT_EQ(with(0, std::numeric_limits<float>::infinity()), DecodeStatus::kNonFinite);
  EXPECT_EQ(with(3, std::nanf("")), DecodeStatus::kNonFinite);
  EXPECT_EQ(with(4, -std::numeric_limits<float>::infinity()), DecodeStatus::kNonFinite);

  Packet positions = Encode(Reply{PositionsReport{}});
  Reply reply;
  SetFloat(&positions, 0, 2.0f);  // two motors: not this arm
  EXPECT_EQ(DecodeReply(positions, &reply), DecodeStatus::kBadField);
  SetFloat(&positions, 0, 3.0f);
  SetFloat(&positions, 4, std::nanf(""));
  EXPECT_EQ(DecodeReply(positions, &reply), DecodeStatus::kNonFinite);
  // A rejected packet leaves the output alone.
  reply = GripperAck{};
  EXPECT_EQ(DecodeReply(positions, &reply), DecodeStatus::kNonFinite);
  EXPECT_TRUE(std::holds_alternative<GripperAck>(reply));
}

TEST(ProtocolTest, OnlyWholePacketsDecode) {
  const Packet good = Encode(Request{PositionsQuery{}});
  std::vector<uint8_t> bytes(good.begin(), good.end());
  Request request;
  Reply reply;
  for (size_t n : {size_t{0}, size_t{3}, size_t{4}, size_t{63}}) {
    EXPECT_EQ(DecodeRequest(std::span<const uint8_t>(bytes.data(), n), &request),
              DecodeStatus::kWrongSize);
    EXPECT_EQ(DecodeReply(std::span<const uint8_t>(bytes.data(), n), &reply),
              DecodeStatus::kWrongSize);
  }
  bytes.push_back(0);
  EXPECT_EQ(DecodeRequest(bytes, &request), DecodeStatus::kWrongSize);
  EXPECT_EQ(DecodeReply(bytes, &reply), DecodeStatus::kWrongSize);
}

// Random buffers of every length near a packet's, most with a real id so the payload parsers
// run: decoding never fails other than by its statuses, and whatever decodes re-encodes to a
// packet that decodes to the same value with zero unused bytes. (Run under ASan in the
// sanitizer build, this also shows no read outside the buffer.)
TEST(ProtocolTest, RandomBuffersNeverMisdecode) {
  const uint64_t seed = testing::TestSeed();
  SCOPED_TRACE(seed);
  std::mt19937_64 rng(seed);
  const uint32_t ids[] = {1848, 1910, 1822, 1962, 99, 0, 1849, 0xFFFFFFFFu};
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> length(0, 2 * static_cast<int>(kPacketSize));
  std::uniform_int_distribution<int> pick(0, 7);
  int decoded_requests = 0, decoded_replies = 0;
  constexpr int kBuffers = 50000;
  for (int trial = 0; trial < kBuffers; ++trial) {
    const size_t n = trial % 2 ? kPacketSize : static_cast<size_t>(length(rng));
    std::vector<uint8_t> buffer(n);
    for (uint8_t& b : buffer) b = static_cast<uint8_t>(byte(rng));
    if (n >= 4 && trial % 3 != 0) {
      const uint32_t id = ids[pick(rng)];
      for (int i = 0; i < 4; ++i) buffer[i] = static_cast<uint8_t>(id >> (8 * i));
    }
    // Payload floats that are small integers sometimes, so modes and motor counts pass.
    if (n == kPacketSize && trial % 5 == 0) {
      Packet p;
      std::copy(buffer.begin(), buffer.end(), p.begin());
      SetFloat(&p, 0, static_cast<float>(trial % 4));
      SetFloat(&p, 1, static_cast<float>(trial % 3 == 0));
      std::copy(p.begin(), p.end(), buffer.begin());
    }
    Request request;
    if (DecodeRequest(buffer, &request) == DecodeStatus::kOk) {
      ++decoded_requests;
      ASSERT_EQ(n, kPacketSize);
      const Packet again = Encode(request);
      EXPECT_EQ(PacketId(again), PacketId(buffer));
      Request twice;
      ASSERT_EQ(DecodeRequest(again, &twice), DecodeStatus::kOk);
      EXPECT_EQ(twice, request);
    }
    Reply reply;
    if (DecodeReply(buffer, &reply) == DecodeStatus::kOk) {
      ++decoded_replies;
      ASSERT_EQ(n, kPacketSize);
      const Packet again = Encode(reply);
      Reply twice;
      ASSERT_EQ(DecodeReply(again, &twice), DecodeStatus::kOk);
      EXPECT_EQ(twice, reply);
      // The meaningful bytes are the input's.
      if (std::holds_alternative<PositionsReport>(reply)) {
        for (size_t i = 0; i < kPayloadOffset + 7 * 4; ++i) EXPECT_EQ(again[i], buffer[i]);
      }
    }
  }
  // The property covered each kind, not only rejections.
  EXPECT_GT(decoded_requests, kBuffers / 20);
  EXPECT_GT(decoded_replies, kBuffers / 20);
}

}  // namespace
}  // namespace pickplace::driver
