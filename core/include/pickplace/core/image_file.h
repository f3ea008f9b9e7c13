// Reading image files the same way in every command: one decoder, one set of rules, one line of
// reason when a file is not usable.
//
//   cv::Mat image = ReadImage("scene_0.png", ImageUse::kColour);   // 8-bit BGR, or throws
//   std::string why;
//   if (auto im = TryReadImage(path, ImageUse::kGeometry, &why)) ...   // nullopt with the reason
//
// The rules: the file is read into memory and decoded there; the decoders' own messages (libpng
// writes to stderr itself, OpenCV logs warnings) never reach the terminal but become the reason.
// A header that claims more than kMaxImagePixels is refused before anything is allocated. 16-bit
// images are scaled to 8 bits, an alpha channel is dropped, and grayscale images are expanded to
// BGR where only geometry is needed (corners) but refused where colours are classified.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pickplace {

// What a command does with an image.
enum class ImageUse {
  kGeometry,  // grey levels suffice (checkerboard corners): grayscale files are expanded
  kColour,    // colours are classified (balls): grayscale files are refused
};

// Largest image accepted: 64 M pixels (an 8K frame is 33 M); its BGR copy is 192 MB.
inline constexpr int64_t kMaxImagePixels = 64'000'000;
// Largest image file read [bytes]: a 64 M pixel BGR image uncompressed is 192 MB.
inline constexpr uintmax_t kMaxImageFileBytes = 256ull << 20;

// Reads an image file as 8-bit BGR under the rules above; nullopt with the reason in *why (one
// line, without the path: "file not found", "not a decodable image (libpng error: Read Error)",
// "grayscale image; ...").
std::optional<cv::Mat> TryReadImage(const std::filesystem::path& path, ImageUse use,
                                    std::string* why);
// The same from bytes already in memory.
std::optional<cv::Mat> TryDecodeImage(std::span<const unsigned char> bytes, ImageUse use,
                                      std::string* why);
// Throws pickplace::Error("<path>: <reason>").
cv::Mat ReadImage(const std::filesystem::path& path, ImageUse use);

// PNG bytes of an 8-bit image; throws pickplace::Error naming `path_for_messages` when OpenCV
// cannot encode it.
std::vector<unsigned char> EncodePng(const cv::Mat& image,
                                     const std::filesystem::path& path_for_messages);

// Width and height a PNG, JPEG, BMP or WebP header states, without decoding; nullopt for other
// formats or a header too short to tell.
std::optional<cv::Size> ImageHeaderSize(std::span<const unsigned char> bytes);

}  // namespace pickplace
