#include "pickplace/core/atomic_file.h"

#include <fcntl.h>
#include <limits.h>
#include <unistd.h>

#include <fmt/format.h>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "pickplace/core/error.h"

namespace pickplace {

namespace {

namespace fs = std::filesystem;

// Temporary names are short and independent of the target's (a target name near the file
// system's limit must still work), unique per process and call, and hidden.
fs::path TemporaryName(const fs::path& dir) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  return dir / fmt::format(".pickplace-{}-{}-{:08x}.tmp", getpid(), counter++, rd());
}

// A hidden name for a temporary folder in `dir`.
fs::path TemporaryFolderName(const fs::path& dir) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  return dir / fmt::format(".pickplace-{}-{}-{:08x}.tmp.d", getpid(), counter++, rd());
}

// The nearest existing ancestor folder of `path` (its parent, or "." for a bare name).
fs::path ExistingAncestor(const fs::path& path) {
  std::error_code ec;
  fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  while (!dir.empty() && !fs::is_directory(dir, ec)) {
    if (!dir.has_parent_path() || dir.parent_path() == dir) return fs::path(".");
    dir = dir.parent_path();
  }
  return dir.empty() ? fs::path(".") : dir;
}

}  // namespace

void OutputTransaction::CheckTarget(const fs::path& path, std::string_view what) {
  if (path.empty()) throw Error(fmt::format("{}: the file name is empty", what));
  const std::string name = path.filename().string();
  if (name.empty() || name == "." || name == "..") {
    throw Error(fmt::format("{} '{}': names a folder, expected a file name", what, path.string()));
  }
  if (name.size() > NAME_MAX) {
    throw Error(
        fmt::format("{}: the file name is {} characters, more than the {} the file "
                    "system allows",
                    what, name.size(), NAME_MAX));
  }
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw Error(
        fmt::format("{} '{}': folder '{}' does not exist", what, path.string(), dir.string()));
  }
  if (fs::is_directory(path, ec)) {
    throw Error(fmt::format("{} '{}': is a folder, expected a file name", what, path.string()));
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw Error(fmt::format("{} '{}': cannot write in folder '{}': {}", what, path.string(),
                            dir.string(), std::strerror(errno)));
  }
}

OutputFolder::OutputFolder(const fs::path& target, std::string_view what, bool allow_non_empty)
    : target_(target) {
  if (target.empty()) throw Error(fmt::format("{}: the folder name is empty", what));
  std::error_code ec;
  const fs::file_status status = fs::status(target, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      throw Error(fmt::format("{} '{}': is a file, expected a folder", what, target.string()));
    }
    if (!allow_non_empty && !fs::is_empty(target, ec)) {
      throw Error(
          fmt::format("{} '{}': the folder is not empty (choose a new folder, or "
                      "--overwrite to replace a dataset written there before)",
                      what, target.string()));
    }
  }
  const fs::path ancestor = ExistingAncestor(target);
  staging_ = TemporaryFolderName(ancestor);
  if (!fs::create_directory(staging_, ec) || ec) {
    throw Error(fmt::format("{} '{}': cannot write in '{}': {}", what, target.string(),
                            ancestor.string(), ec ? ec.message() : "exists"));
  }
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void OutputFolder::Commit(const std::vector<fs::path>& stale) {
  std::error_code ec;
  const auto fail = [&](const fs::path& p, const std::error_code& e) {
    throw Error(fmt::format("{}: cannot write: {}", p.string(), e.message()));
  };
  if (!fs::exists(target_, ec)) {
    if (target_.has_parent_path()) {
      fs::create_directories(target_.parent_path(), ec);
      if (ec) fail(target_.parent_path(), ec);
    }
    fs::rename(staging_, target_, ec);
    if (ec) fail(target_, ec);
    committed_ = true;
    return;
  }
  if (fs::is_empty(target_, ec)) {
    fs::rename(staging_, target_, ec);  // rename(2) replaces an empty folder
    if (!ec) {
      committed_ = true;
      return;
    }
  }
  for (const fs::path& s : stale) {
    const fs::path p = target_ / s;
    if (fs::exists(staging_ / s, ec)) continue;  // replaced by a new file below
    fs::remove(p, ec);
  }
  // Listed first (parents before children), then moved: renaming while iterating is unspecified.
  std::vector<std::pair<fs::path, bool>> entries;  // relative path, is a folder
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(staging_, ec)) {
    entries.emplace_back(fs::relative(e.path(), staging_), e.is_directory());
  }
  if (ec) fail(staging_, ec);
  for (const auto& [relative, is_folder] : entries) {
    const fs::path to = target_ / relative;
    if (is_folder) {
      fs::create_directories(to, ec);
    } else {
      fs::rename(staging_ / relative, to, ec);
    }
    if (ec) fail(to, ec);
  }
  fs::remove_all(staging_, ec);
  committed_ = true;
}

OutputTransaction::~OutputTransaction() {
  for (const Staged& s : staged_) ::unlink(s.temporary.c_str());
}

void OutputTransaction::Stage(const fs::path& path, std::string_view contents) {
  Stage(path, std::span<const unsigned char>(
                  reinterpret_cast<const unsigned char*>(contents.data()), contents.size()));
}

void OutputTransaction::Stage(const fs::path& path, std::span<const unsigned char> bytes) {
  if (path.empty()) throw Error("output file name is empty");
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw Error(fmt::format("{}: cannot write: directory '{}' does not exist", path.string(),
                            dir.string()));
  }
  if (fs::is_directory(path, ec)) {
    throw Error(fmt::format("{}: cannot write: is a directory", path.string()));
  }
  for (const Staged& s : staged_) {
    if (fs::weakly_canonical(s.target, ec) == fs::weakly_canonical(path, ec)) {
      throw Error(fmt::format("{}: named for two outputs of one command", path.string()));
    }
  }
  const fs::path tmp = TemporaryName(dir);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw Error(fmt::format("{}: cannot write: {}", path.string(), std::strerror(errno)));
  }
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error(fmt::format("{}: write failed: {}", path.string(), std::strerror(err)));
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw Error(fmt::format("{}: write failed: {}", path.string(), std::strerror(err)));
  }
  staged_.push_back({path, tmp});
}

void OutputTransaction::Commit() {
  while (!staged_.empty()) {
    const Staged s = staged_.front();
    if (::rename(s.temporary.c_str(), s.target.c_str()) != 0) {
      const int err = errno;
      throw Error(fmt::format("{}: cannot replace: {}", s.target.string(), std::strerror(err)));
    }
    staged_.erase(staged_.begin());
  }
}

std::vector<fs::path> OutputTransaction::targets() const {
  std::vector<fs::path> out;
  for (const Staged& s : staged_) out.push_back(s.target);
  return out;
}

void WriteFileAtomically(const fs::path& path, std::span<const unsigned char> bytes) {
  OutputTransaction out;
  out.Stage(path, bytes);
  out.Commit();
}

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
  OutputTransaction out;
  out.Stage(path, contents);
  out.Commit();
}

std::string ReadFileToString(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw Error(fmt::format("{}: file not found", path.string()));
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(fmt::format("{}: is a directory, expected a file", path.string()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open for reading", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(fmt::format("{}: read failed", path.string()));
  return ss.str();
}

}  // namespace pickplace
