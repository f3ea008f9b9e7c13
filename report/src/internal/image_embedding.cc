#include "internal/image_embedding.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <vector>

namespace pickplace::report::internal {

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::filesystem::path ResolvePath(const std::filesystem::path& base_dir, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute()) return p;
  std::error_code ec;
  const std::filesystem::path in_base = base_dir / p;
  if (std::filesystem::exists(in_base, ec)) return in_base;
  if (std::filesystem::exists(p, ec)) return p;
  return in_base;
}

std::optional<EmbeddedImage> EmbedImage(const std::filesystem::path& path,
                                        const ReportOptions& options, std::string* why) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    *why = fmt::format("{}: no such image", path.string());
    return std::nullopt;
  }
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (image.empty()) {
    *why = fmt::format("{}: not an image OpenCV can read", path.string());
    return std::nullopt;
  }
  cv::Mat scaled = image;
  if (image.cols > options.image_max_width_px) {
    const double f = static_cast<double>(options.image_max_width_px) / image.cols;
    cv::resize(image, scaled, cv::Size(), f, f, cv::INTER_AREA);
  }
  std::vector<unsigned char> jpeg;
  if (!cv::imencode(".jpg", scaled, jpeg, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
    *why = fmt::format("{}: JPEG encoding failed", path.string());
    return std::nullopt;
  }
  EmbeddedImage out;
  out.data_url = "data:image/jpeg;base64," +
                 Base64(std::string_view(reinterpret_cast<const char*>(jpeg.data()), jpeg.size()));
  out.width_px = image.cols;
  out.height_px = image.rows;
  return out;
}

}  // namespace pickplace::report::internal
