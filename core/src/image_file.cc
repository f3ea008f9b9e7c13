#include "pickplace/core/image_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <fmt/format.h>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <mutex>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"
#include "pickplace/core/logging.h"

namespace pickplace {
namespace {

namespace fs = std::filesystem;

// The decoder's chatter quoted in a reason, at most this long.
constexpr size_t kMaxQuotedChatter = 120;
// 16-bit samples scale to 8 bits by 255 / 65535.
constexpr double kSixteenToEightBits = 255.0 / 65535.0;

uint32_t BigEndian32(std::span<const unsigned char> b, size_t at) {
  return (uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) |
         uint32_t{b[at + 3]};
}
uint32_t BigEndian16(std::span<const unsigned char> b, size_t at) {
  return (uint32_t{b[at]} << 8) | uint32_t{b[at + 1]};
}
uint32_t LittleEndian32(std::span<const unsigned char> b, size_t at) {
  return uint32_t{b[at]} | (uint32_t{b[at + 1]} << 8) | (uint32_t{b[at + 2]} << 16) |
         (uint32_t{b[at + 3]} << 24);
}
uint32_t LittleEndian24(std::span<const unsigned char> b, size_t at) {
  return uint32_t{b[at]} | (uint32_t{b[at + 1]} << 8) | (uint32_t{b[at + 2]} << 16);
}
uint32_t LittleEndian16(std::span<const unsigned char> b, size_t at) {
  return uint32_t{b[at]} | (uint32_t{b[at + 1]} << 8);
}

bool StartsWith(std::span<const unsigned char> b, std::string_view magic, size_t at = 0) {
  if (b.size() < at + magic.size()) return false;
  return std::equal(magic.begin(), magic.end(), b.begin() + static_cast<std::ptrdiff_t>(at),
                    [](char m, unsigned char c) { return static_cast<unsigned char>(m) == c; });
}

std::optional<cv::Size> Size(uint64_t width, uint64_t height) {
  // Reported as is (the caller compares the product with the bound); clamped so it fits an int.
  constexpr uint64_t kIntMax = 0x7fffffff;
  return cv::Size(static_cast<int>(std::min(width, kIntMax)),
                  static_cast<int>(std::min(height, kIntMax)));
}

std::optional<cv::Size> JpegSize(std::span<const unsigned char> b) {
  size_t at = 2;
  while (at + 4 <= b.size()) {
    if (b[at] != 0xFF) return std::nullopt;
    const unsigned char marker = b[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9)) {  // no length
      at += 2;
      continue;
    }
    const uint32_t length = BigEndian16(b, at + 2);
    const bool start_of_frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      if (at + 9 > b.size()) return std::nullopt;
      return Size(BigEndian16(b, at + 7), BigEndian16(b, at + 5));
    }
    if (length < 2) return std::nullopt;
    at += 2 + length;
  }
  return std::nullopt;
}

std::optional<cv::Size> TiffSize(std::span<const unsigned char> b) {
  const bool little = b[0] == 'I';
  const auto u16 = [&](size_t at) { return little ? LittleEndian16(b, at) : BigEndian16(b, at); };
  const auto u32 = [&](size_t at) { return little ? LittleEndian32(b, at) : BigEndian32(b, at); };
  const uint32_t ifd = u32(4);
  if (uint64_t{ifd} + 2 > b.size()) return std::nullopt;
  const uint32_t entries = u16(ifd);
  uint64_t width = 0, height = 0;
  for (uint32_t e = 0; e < entries; ++e) {
    const uint64_t at = uint64_t{ifd} + 2 + 12ull * e;
    if (at + 12 > b.size()) return std::nullopt;
    const uint32_t tag = u16(at), type = u16(at + 2);
    const uint64_t value = type == 3 ? u16(at + 8) : type == 4 ? u32(at + 8) : 0;
    if (tag == 256) width = value;
    if (tag == 257) height = value;
  }
  if (width == 0 || height == 0) return std::nullopt;
  return Size(width, height);
}

std::optional<cv::Size> WebpSize(std::span<const unsigned char> b) {
  if (b.size() < 30) return std::nullopt;
  if (StartsWith(b, "VP8X", 12)) return Size(LittleEndian24(b, 24) + 1, LittleEndian24(b, 27) + 1);
  if (StartsWith(b, "VP8L", 12)) {
    const uint32_t bits = LittleEndian32(b, 21);
    return Size((bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1);
  }
  if (StartsWith(b, "VP8 ", 12)) {
    return Size(LittleEndian16(b, 26) & 0x3FFF, LittleEndian16(b, 28) & 0x3FFF);
  }
  return std::nullopt;
}

bool IsKnownFormat(std::span<const unsigned char> b) {
  return StartsWith(b, "\x89PNG\r\n\x1a\n") || StartsWith(b, "\xff\xd8") || StartsWith(b, "BM") ||
         StartsWith(b, "II*\0") || StartsWith(b, "MM\0*") ||
         (StartsWith(b, "RIFF") && StartsWith(b, "WEBP", 8));
}

// fd 2 goes to an anonymous file while a decoder runs, so what libpng and libjpeg print
// themselves can be read back and quoted instead of reaching the terminal. StderrMutex() keeps
// the project's own log lines (other threads) out of the window.
class StderrCapture {
 public:
  StderrCapture() : lock_(StderrMutex()) {
    std::fflush(stderr);
    capture_ = ::memfd_create("pickplace-decoder-messages", MFD_CLOEXEC);
    if (capture_ < 0) return;
    saved_ = ::dup(STDERR_FILENO);
    if (saved_ < 0 || ::dup2(capture_, STDERR_FILENO) < 0) {
      Restore();
    }
  }
  ~StderrCapture() { Restore(); }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  // Restores fd 2 and returns what was written meanwhile.
  std::string Finish() {
    std::string text;
    if (capture_ >= 0 && saved_ >= 0) {
      std::fflush(stderr);
      const off_t size = ::lseek(capture_, 0, SEEK_END);
      if (size > 0) {
        text.resize(static_cast<size_t>(std::min<off_t>(size, 4096)));
        const ssize_t n = ::pread(capture_, text.data(), text.size(), 0);
        text.resize(n > 0 ? static_cast<size_t>(n) : 0);
      }
    }
    Restore();
    return text;
  }

 private:
  void Restore() {
    if (saved_ >= 0) {
      std::fflush(stderr);
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
      saved_ = -1;
    }
    if (capture_ >= 0) {
      ::close(capture_);
      capture_ = -1;
    }
  }

  std::unique_lock<std::mutex> lock_;
  int capture_ = -1;
  int saved_ = -1;
};

// The first line of a decoder's messages, trimmed, for a reason.
std::string FirstLine(const std::string& text) {
  size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) return "";
  size_t end = text.find_first_of("\r\n", start);
  std::string line = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
  if (line.size() > kMaxQuotedChatter) line = line.substr(0, kMaxQuotedChatter) + "...";
  return line;
}

// The decoder's words without its name ("libpng error: Read Error" -> "Read Error"): the reason
// is ours, the library an implementation detail.
std::string WithoutDecoderPrefix(std::string line) {
  for (const std::string_view prefix : {"libpng error: ", "libpng warning: "}) {
    if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
  }
  return line;
}

void SilenceOpenCvLogging() {
  static std::once_flag once;
  std::call_once(once,
                 [] { cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT); });
}

std::optional<cv::Mat> Normalise(cv::Mat image, ImageUse use, std::string* why) {
  if (image.depth() == CV_16U) {
    cv::Mat eight;
    image.convertTo(eight, CV_8U, kSixteenToEightBits);
    image = eight;
  } else if (image.depth() != CV_8U) {
    *why = fmt::format(
        "{}-bit {} samples; pickplace reads images of 8 or 16 bits per sample",
        8 * static_cast<int>(image.elemSize1()),
        image.depth() == CV_32F || image.depth() == CV_64F ? "floating-point" : "signed");
    return std::nullopt;
  }
  const int channels = image.channels();
  if (channels == 3) return image;
  if (channels == 1 || channels == 2) {
    if (use == ImageUse::kColour) {
      *why = "grayscale image; colour classification needs a colour image";
      return std::nullopt;
    }
    cv::Mat bgr(image.size(), CV_8UC3);
    const int from_to[] = {0, 0, 0, 1, 0, 2};
    cv::mixChannels(&image, 1, &bgr, 1, from_to, 3);
    return bgr;
  }
  if (channels == 4) {
    cv::Mat bgr(image.size(), CV_8UC3);
    const int from_to[] = {0, 0, 1, 1, 2, 2};
    cv::mixChannels(&image, 1, &bgr, 1, from_to, 3);
    return bgr;
  }
  *why = fmt::format("{} channels; pickplace reads gray, BGR and BGRA images", channels);
  return std::nullopt;
}

}  // namespace

std::optional<cv::Size> ImageHeaderSize(std::span<const unsigned char> b) {
  if (StartsWith(b, "\x89PNG\r\n\x1a\n")) {
    if (b.size() < 24 || !StartsWith(b, "IHDR", 12)) return std::nullopt;
    return Size(BigEndian32(b, 16), BigEndian32(b, 20));
  }
  if (StartsWith(b, "\xff\xd8")) return JpegSize(b);
  if (StartsWith(b, "BM")) {
    if (b.size() < 26) return std::nullopt;
    const auto w = static_cast<int32_t>(LittleEndian32(b, 18));
    const auto h = static_cast<int32_t>(LittleEndian32(b, 22));
    return Size(static_cast<uint64_t>(std::abs(static_cast<int64_t>(w))),
                static_cast<uint64_t>(std::abs(static_cast<int64_t>(h))));
  }
  if (StartsWith(b, "II*\0") || StartsWith(b, "MM\0*")) {
    if (b.size() < 8) return std::nullopt;
    return TiffSize(b);
  }
  if (StartsWith(b, "RIFF") && StartsWith(b, "WEBP", 8)) return WebpSize(b);
  return std::nullopt;
}

std::optional<cv::Mat> TryDecodeImage(std::span<const unsigned char> bytes, ImageUse use,
                                      std::string* why) {
  SilenceOpenCvLogging();
  if (bytes.empty()) {
    *why = "empty file";
    return std::nullopt;
  }
  if (!IsKnownFormat(bytes)) {
    *why = "not an image pickplace reads (PNG, JPEG, BMP, TIFF or WebP)";
    return std::nullopt;
  }
  const std::optional<cv::Size> stated = ImageHeaderSize(bytes);
  if (stated) {
    const int64_t pixels = int64_t{stated->width} * int64_t{stated->height};
    if (stated->width <= 0 || stated->height <= 0) {
      *why = fmt::format("the header states a {}x{} image", stated->width, stated->height);
      return std::nullopt;
    }
    if (pixels > kMaxImagePixels) {
      *why = fmt::format("the header states {}x{} px, more than the {} pixels pickplace reads",
                         stated->width, stated->height, kMaxImagePixels);
      return std::nullopt;
    }
  }
  cv::Mat image;
  std::string chatter;
  std::string exception;
  {
    StderrCapture capture;
    try {
      const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                           const_cast<unsigned char*>(bytes.data()));
      image = cv::imdecode(buffer, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    } catch (const cv::Exception& e) {
      exception = FirstLine(e.err);
    } catch (const std::exception& e) {
      exception = FirstLine(e.what());
    }
    chatter = WithoutDecoderPrefix(FirstLine(capture.Finish()));
  }
  if (image.empty()) {
    const std::string detail = !chatter.empty() ? chatter : exception;
    *why = detail.empty() ? "not a decodable image (truncated or corrupt)"
                          : fmt::format("not a decodable image ({})", detail);
    return std::nullopt;
  }
  if (static_cast<int64_t>(image.total()) > kMaxImagePixels) {
    *why = fmt::format("{}x{} px, more than the {} pixels pickplace reads", image.cols, image.rows,
                       kMaxImagePixels);
    return std::nullopt;
  }
  return Normalise(std::move(image), use, why);
}

std::optional<cv::Mat> TryReadImage(const fs::path& path, ImageUse use, std::string* why) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    *why = "file not found";
    return std::nullopt;
  }
  if (fs::is_directory(status)) {
    *why = "is a folder, expected an image file";
    return std::nullopt;
  }
  if (!fs::is_regular_file(status)) {
    *why = "not a regular file";
    return std::nullopt;
  }
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    *why = fmt::format("cannot read: {}", ec.message());
    return std::nullopt;
  }
  if (size > kMaxImageFileBytes) {
    *why = fmt::format("{} bytes, more than the {} MB pickplace reads as an image", size,
                       kMaxImageFileBytes >> 20);
    return std::nullopt;
  }
  std::string bytes;
  try {
    bytes = ReadFileToString(path);
  } catch (const Error&) {
    *why = "cannot open for reading";
    return std::nullopt;
  }
  return TryDecodeImage(std::span<const unsigned char>(
                            reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size()),
                        use, why);
}

cv::Mat ReadImage(const fs::path& path, ImageUse use) {
  std::string why;
  std::optional<cv::Mat> image = TryReadImage(path, use, &why);
  if (!image) throw Error(fmt::format("{}: {}", path.string(), why));
  return std::move(*image);
}

std::vector<unsigned char> EncodePng(const cv::Mat& image, const fs::path& path_for_messages) {
  std::vector<unsigned char> png;
  bool ok = false;
  try {
    ok = !image.empty() && cv::imencode(".png", image, png);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok)
    throw Error(fmt::format("{}: cannot encode the image as PNG", path_for_messages.string()));
  return png;
}

}  // namespace pickplace
