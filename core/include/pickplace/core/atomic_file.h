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
  // Checks before any work that `path` can be staged: a non-empty name, no longer than the file
  // system allows, in an existing writable directory, not itself a directory. Throws
  // pickplace::Error naming `what` (e.g. "--report") and the path otherwise.
  static void CheckTarget(const std::filesystem::path& path, std::string_view what);
  // The staged targets, in order.
  std::vector<std::filesystem::path> targets() const;

 private:
  struct Staged {
    std::filesystem::path target;
    std::filesystem::path temporary;
  };
  std::vector<Staged> staged_;
};

// A folder of outputs written all or none: the files go into a hidden temporary folder beside
// the target, and Commit() moves them in. The target must not exist, or be an empty folder, or be
// the caller's own earlier output (`replace_owned`): Commit() then removes the stale files named
// and moves the new ones in (files it does not own stay). Missing parent folders are made at
// Commit(). A folder that is not committed is removed with everything in it.
class OutputFolder {
 public:
  // Throws pickplace::Error naming `what` and the target when the target is a file, a non-empty
  // folder while `allow_non_empty` is false, or the temporary folder cannot be made.
  OutputFolder(const std::filesystem::path& target, std::string_view what, bool allow_non_empty);
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();

  // Where to write the files (the temporary folder).
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  // Moves the staged files in, after removing `stale` (paths relative to the target) that the
  // new set does not replace. Throws pickplace::Error naming the path on a file system fault.
  void Commit(const std::vector<std::filesystem::path>& stale = {});

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

// Writes `contents` to `path` atomically (a transaction of one file). Throws pickplace::Error
// naming the path on failure; on failure the target is untouched and the temporary file removed.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);
void WriteFileAtomically(const std::filesystem::path& path, std::span<const unsigned char> bytes);

// Reads a whole file. Throws pickplace::Error naming the path when it is missing or unreadable.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace pickplace
