// The HID report framing behind a fake device (hidapi cannot open a device here): the report id
// hidapi expects in front of the 64 bytes on writes, reads with and without it, short, long and
// failed transfers, and timeouts.
#include "pickplace/driver/hid_transport.h"

#include <gtest/gtest.h>

#include <deque>
#include <vector>

namespace pickplace::driver {
namespace {

class FakeHidDevice : public HidDevice {
 public:
  int Write(std::span<const uint8_t> report) override {
    writes.emplace_back(report.begin(), report.end());
    return write_result < 0 ? write_result : static_cast<int>(report.size());
  }
  int Read(std::span<uint8_t> buffer, int timeout_ms) override {
    timeouts_ms.push_back(timeout_ms);
    if (fail_reads) return -1;
    if (reads.empty()) return 0;
    const std::vector<uint8_t> r = reads.front();
    reads.pop_front();
    const size_t n = std::min(r.size(), buffer.size());
    std::copy(r.begin(), r.begin() + n, buffer.begin());
    return static_cast<int>(n);
  }
  std::string LastError() override { return "device gone"; }

  std::vector<std::vector<uint8_t>> writes;
  std::deque<std::vector<uint8_t>> reads;
  std::vector<int> timeouts_ms;
  int write_result = 0;
  bool fail_reads = false;
};

std::vector<uint8_t> Bytes(const Packet& p) { return {p.begin(), p.end()}; }

TEST(HidTransportTest, WritesPutTheReportIdInFront) {
  const Packet p = Encode(Request{SetpointCommand{2.0f, SetpointMode::kLinear, {1, 2, 3}}});
  const std::array<uint8_t, kHidWriteSize> framed = FrameReport(p);
  EXPECT_EQ(framed[0], kHidReportId);
  EXPECT_TRUE(std::equal(p.begin(), p.end(), framed.begin() + 1));

  auto device = std::make_unique<FakeHidDevice>();
  FakeHidDevice* fake = device.get();
  HidTransport hid(std::move(device));
  EXPECT_EQ(hid.Send(p), LinkStatus::kOk);
  ASSERT_EQ(fake->writes.size(), 1u);
  ASSERT_EQ(fake->writes[0].size(), 65u);
  EXPECT_EQ(fake->writes[0][0], 0);
  EXPECT_EQ(fake->writes[0][1], 0x38);  // 1848's low byte follows the report id
  EXPECT_EQ(fake->writes[0][2], 0x07);
}

TEST(HidTransportTest, ReadsTakeTheBareReportOrOneWithItsId) {
  const Packet p = Encode(Reply{PositionsReport{{1, 2, 3}, {4, 5, 6}}});
  Packet out;
  EXPECT_TRUE(UnframeReport(Bytes(p), &out));
  EXPECT_EQ(out, p);
  std::vector<uint8_t> with_id = Bytes(p);
  with_id.insert(with_id.begin(), kHidReportId);
  out = {};
  EXPECT_TRUE(UnframeReport(with_id, &out));
  EXPECT_EQ(out, p);
  with_id[0] = 2;  // a numbered report this device does not send
  EXPECT_FALSE(UnframeReport(with_id, &out));
  EXPECT_FALSE(UnframeReport(std::vector<uint8_t>(63, 0), &out));
  EXPECT_FALSE(UnframeReport(std::vector<uint8_t>(66, 0), &out));
}

TEST(HidTransportTest, ReceiveDiscardsOddReportsAndTimesOut) {
  auto device = std::make_unique<FakeHidDevice>();
  FakeHidDevice* fake = device.get();
  HidTransport hid(std::move(device));
  const Packet p = Encode(Reply{SetpointAck{}});
  fake->reads.push_back(std::vector<uint8_t>(10, 1));  // short: discarded
  std::vector<uint8_t> framed = Bytes(p);
  framed.insert(framed.begin(), kHidReportId);
  fake->reads.push_back(framed);
  Packet out;
  const double deadline = hid.clock().NowS() + 0.5;
  ASSERT_EQ(hid.Receive(&out, deadline), LinkStatus::kOk);
  EXPECT_EQ(out, p);
  EXPECT_EQ(hid.discarded(), 1);
  // hidapi's timeout is the time left, in whole milliseconds, rounded up.
  ASSERT_FALSE(fake->timeouts_ms.empty());
  EXPECT_GT(fake->timeouts_ms[0], 0);
  EXPECT_LE(fake->timeouts_ms[0], 500);
  // Nothing more: a timeout once the deadline has passed.
  EXPECT_EQ(hid.Receive(&out, hid.clock().NowS() - 1.0), LinkStatus::kTimeout);
  EXPECT_EQ(fake->timeouts_ms.back(), 0);
}

TEST(HidTransportTest, DeviceErrorsAreReported) {
  auto device = std::make_unique<FakeHidDevice>();
  FakeHidDevice* fake = device.get();
  HidTransport hid(std::move(device));
  fake->write_result = -1;
  EXPECT_EQ(hid.Send(Packet{}), LinkStatus::kIoError);
  EXPECT_NE(hid.last_error().find("device gone"), std::string::npos);
  fake->fail_reads = true;
  Packet out;
  EXPECT_EQ(hid.Receive(&out, hid.clock().NowS() + 1.0), LinkStatus::kIoError);
  EXPECT_NE(hid.last_error().find("hid_read"), std::string::npos);
}

}  // namespace
}  // namespace pickplace::driver
