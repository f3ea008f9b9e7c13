// libFuzzer target for the packet decoders (clang only; see CMakeLists.txt): any bytes either
// fail with a status or decode to a value that re-encodes to a packet decoding to the same value.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "pickplace/driver/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pickplace::driver;
  const std::span<const uint8_t> bytes(data, size);
  Request request;
  if (DecodeRequest(bytes, &request) == DecodeStatus::kOk) {
    Request again;
    if (size != kPacketSize || DecodeRequest(Encode(request), &again) != DecodeStatus::kOk ||
        !(again == request)) {
      std::abort();
    }
  }
  Reply reply;
  if (DecodeReply(bytes, &reply) == DecodeStatus::kOk) {
    Reply again;
    if (size != kPacketSize || DecodeReply(Encode(reply), &again) != DecodeStatus::kOk ||
        !(again == reply)) {
      std::abort();
    }
  }
  (void)Answers(bytes, PacketId(bytes));
  return 0;
}
