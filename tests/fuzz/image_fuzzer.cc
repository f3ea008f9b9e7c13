// libFuzzer target for the image loader (clang only; see CMakeLists.txt): any bytes either
// decode to an 8-bit BGR image within the size bound or are refused with a reason; the decoders'
// own messages never escape (they are captured into the reason).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "pickplace/core/image_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  for (const pickplace::ImageUse use :
       {pickplace::ImageUse::kGeometry, pickplace::ImageUse::kColour}) {
    std::string why;
    const std::optional<cv::Mat> image = pickplace::TryDecodeImage(bytes, use, &why);
    if (image) {
      if (image->type() != CV_8UC3 || image->empty() ||
          static_cast<int64_t>(image->total()) > pickplace::kMaxImagePixels) {
        std::abort();
      }
    } else if (why.empty()) {
      std::abort();  // a refusal always says why
    }
  }
  (void)pickplace::ImageHeaderSize(bytes);
  return 0;
}
