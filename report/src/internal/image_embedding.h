// Photos in the page: an image file scaled down and stored as a JPEG data URL, so the page needs
// no other file.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "pickplace/report/html_report.h"

namespace pickplace::report::internal {

struct EmbeddedImage {
  std::string data_url;  // "data:image/jpeg;base64,..."
  int width_px = 0;      // of the original image (plots use its pixel coordinates)
  int height_px = 0;
};

// The image at `path`, at most options.image_max_width_px wide; nullopt with the reason in *why
// when it cannot be read.
std::optional<EmbeddedImage> EmbedImage(const std::filesystem::path& path,
                                        const ReportOptions& options, std::string* why);

std::string Base64(std::string_view bytes);

// `path` as written in a document: absolute as is, else relative to the document's folder, else
// (when nothing is there) to the current folder, where the command that wrote it may have run.
std::filesystem::path ResolvePath(const std::filesystem::path& base_dir, const std::string& path);

}  // namespace pickplace::report::internal
