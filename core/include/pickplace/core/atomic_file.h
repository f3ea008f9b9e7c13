// Writing output files so a reader never sees half a file, and a command's outputs are written all
// or none: each file goes to a temporary file next to its target first, and only when every one
// is complete are they renamed over their targets (rename is atomic within one file system).
//
//   OutputTransaction out;
//   out.Stage("camera.yaml", CameraToYaml(camera));   // a failure here changes nothing
//   out.Stage("report.json", report.dump(2));
//   out.Commit();                                      // both, or (on an exception) neither
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pickplace {

class OutputTransaction {
 public:
  OutputTransaction() = default;
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  // Removes the temporary files of a transaction that was not committed.
  ~OutputTransaction();

  // Writes `contents` to a temporary file in `path`'s directory and remembers it for Commit().
  // Throws pickplace::Error naming the path when the directory is missing, the path is a
  // directory, the same path was staged before, or the write fails.
  void Stage(const std::filesystem::path& path, std::string_view contents);
  void Stage(const std::filesystem::path& path, std::span<const unsigned char> bytes);
  // Renames every staged file over its target, in the order staged. Throws pickplace::Error
  // naming the path if a rename fails (the files renamed before it stay replaced: renames within
  // one directory fail only on a file system fault).
  void Commit();

  bool empty() const { return staged_.empty(); }
  // The staged targets, in order.
  std::vector<std::filesystem::path> targets() const;

 private:
  struct Staged {
    std::filesystem::path target;
    std::filesystem::path temporary;
  };
  std::vector<Staged> staged_;
};

// Writes `contents` to `path` atomically (a transaction of one file). Throws pickplace::Error
// naming the path on failure; on failure the target is untouched and the temporary file removed.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);
void WriteFileAtomically(const std::filesystem::path& path, std::span<const unsigned char> bytes);

// Reads a whole file. Throws pickplace::Error naming the path when it is missing or unreadable.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace pickplace
