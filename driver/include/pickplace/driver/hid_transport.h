// The arm's packets over USB HID (hidapi), the way the lab arms are connected: vendor 0x16C0,
// product 0x0486, 64-byte reports without report ids. hidapi's hid_write() takes the report id
// as the first byte, so a packet goes out as 65 bytes with a 0 in front; hid_read() returns the
// 64 report bytes alone (some platforms' backends put the 0 in front there too: both are read).
//
//   std::string why;
//   std::unique_ptr<HidDevice> device = OpenHidDevice(kArmVendorId, kArmProductId, &why);
//   if (!device) throw Error("hid: " + why);
//   HidTransport hid(std::move(device));
//
// The device I/O sits behind HidDevice (a small seam), so the framing is tested without a device.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "pickplace/driver/clock.h"
#include "pickplace/driver/transport.h"

namespace pickplace::driver {

inline constexpr uint16_t kArmVendorId = 0x16C0;
inline constexpr uint16_t kArmProductId = 0x0486;
// The report id hidapi expects in front of a report of a device without numbered reports.
inline constexpr uint8_t kHidReportId = 0;
inline constexpr size_t kHidWriteSize = kPacketSize + 1;

// What HidTransport needs from a device: hid_write() and hid_read_timeout() semantics (bytes
// transferred, -1 on error; a read returns 0 on timeout).
class HidDevice {
 public:
  virtual ~HidDevice() = default;
  virtual int Write(std::span<const uint8_t> report) = 0;
  virtual int Read(std::span<uint8_t> buffer, int timeout_ms) = 0;
  virtual std::string LastError() = 0;
};

// A packet framed for hid_write(): the report id, then the 64 bytes.
std::array<uint8_t, kHidWriteSize> FrameReport(const Packet& packet);
// The packet in what hid_read() returned (`n` bytes): 64 bytes, or 65 starting with the report
// id. False for any other size or a leading byte that is not the report id.
bool UnframeReport(std::span<const uint8_t> bytes, Packet* packet);

// Opens the first device with these ids through hidapi; nullptr and the reason otherwise.
std::unique_ptr<HidDevice> OpenHidDevice(uint16_t vendor_id, uint16_t product_id, std::string* why);

class HidTransport : public Transport {
 public:
  explicit HidTransport(std::unique_ptr<HidDevice> device);

  LinkStatus Send(const Packet& packet) override;
  LinkStatus Receive(Packet* packet, double deadline_s) override;
  void Flush() override;
  Clock& clock() override { return clock_; }
  std::string Describe() const override;

  // Reports of the wrong size discarded so far.
  int discarded() const { return discarded_; }

 private:
  std::unique_ptr<HidDevice> device_;
  SteadyClock clock_;
  int discarded_ = 0;
};

}  // namespace pickplace::driver
