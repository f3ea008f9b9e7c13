#include "pickplace/driver/hid_transport.h"

#include <fmt/format.h>
#include <hidapi.h>

#include <algorithm>
#include <cmath>
#include <cwchar>
#include <mutex>

namespace pickplace::driver {
namespace {

// Room for a report with its id and some slack, so an oversized report is seen and discarded.
constexpr size_t kReadBufferSize = 2 * kHidWriteSize;

std::string Narrow(const wchar_t* text) {
  if (text == nullptr) return "unknown hidapi error";
  std::string out;
  for (const wchar_t* c = text; *c != L'\0'; ++c) {
    out += (*c >= 0 && *c < 128) ? static_cast<char>(*c) : '?';
  }
  return out;
}

class HidapiDevice : public HidDevice {
 public:
  explicit HidapiDevice(hid_device* device) : device_(device) {}
  ~HidapiDevice() override { hid_close(device_); }
  HidapiDevice(const HidapiDevice&) = delete;
  HidapiDevice& operator=(const HidapiDevice&) = delete;

  int Write(std::span<const uint8_t> report) override {
    return hid_write(device_, report.data(), report.size());
  }
  int Read(std::span<uint8_t> buffer, int timeout_ms) override {
    return hid_read_timeout(device_, buffer.data(), buffer.size(), timeout_ms);
  }
  std::string LastError() override { return Narrow(hid_error(device_)); }

 private:
  hid_device* device_;
};

}  // namespace

std::array<uint8_t, kHidWriteSize> FrameReport(const Packet& packet) {
  std::array<uint8_t, kHidWriteSize> report{};
  report[0] = kHidReportId;
  std::copy(packet.begin(), packet.end(), report.begin() + 1);
  return report;
}

bool UnframeReport(std::span<const uint8_t> bytes, Packet* packet) {
  if (bytes.size() == kHidWriteSize && bytes[0] == kHidReportId) bytes = bytes.subspan(1);
  if (bytes.size() != kPacketSize) return false;
  std::copy(bytes.begin(), bytes.end(), packet->begin());
  return true;
}

std::unique_ptr<HidDevice> OpenHidDevice(uint16_t vendor_id, uint16_t product_id,
                                         std::string* why) {
  static std::once_flag init_once;
  static int init_result = 0;
  std::call_once(init_once, [] { init_result = hid_init(); });
  if (init_result != 0) {
    *why = "hid_init failed: " + Narrow(hid_error(nullptr));
    return nullptr;
  }
  hid_device* device = hid_open(vendor_id, product_id, nullptr);
  if (device == nullptr) {
    *why = fmt::format(
        "no HID device {:04x}:{:04x} could be opened ({}); is the arm plugged in, and may this "
        "user open /dev/hidraw*?",
        vendor_id, product_id, Narrow(hid_error(nullptr)));
    return nullptr;
  }
  return std::make_unique<HidapiDevice>(device);
}

HidTransport::HidTransport(std::unique_ptr<HidDevice> device) : device_(std::move(device)) {}

LinkStatus HidTransport::Send(const Packet& packet) {
  const std::array<uint8_t, kHidWriteSize> report = FrameReport(packet);
  const int n = device_->Write(report);
  if (n == static_cast<int>(report.size())) return LinkStatus::kOk;
  last_error_ = n < 0 ? "hid_write: " + device_->LastError()
                      : fmt::format("hid_write: {} of {} bytes", n, report.size());
  return LinkStatus::kIoError;
}

LinkStatus HidTransport::Receive(Packet* packet, double deadline_s) {
  uint8_t buffer[kReadBufferSize];
  for (;;) {
    const double remaining_s = deadline_s - clock_.NowS();
    // hid_read_timeout counts whole milliseconds; 0 polls without waiting.
    const int timeout_ms = remaining_s > 0.0 ? static_cast<int>(std::ceil(remaining_s * 1e3)) : 0;
    const int n = device_->Read(buffer, timeout_ms);
    if (n < 0) {
      last_error_ = "hid_read: " + device_->LastError();
      return LinkStatus::kIoError;
    }
    if (n == 0) {
      if (clock_.NowS() >= deadline_s) return LinkStatus::kTimeout;
      continue;
    }
    if (UnframeReport(std::span<const uint8_t>(buffer, static_cast<size_t>(n)), packet)) {
      return LinkStatus::kOk;
    }
    ++discarded_;
  }
}

void HidTransport::Flush() {
  uint8_t buffer[kReadBufferSize];
  while (device_->Read(buffer, 0) > 0) {
  }
}

std::string HidTransport::Describe() const {
  return fmt::format("hid {:04x}:{:04x}", kArmVendorId, kArmProductId);
}

}  // namespace pickplace::driver
