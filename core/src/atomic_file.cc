#include "pickplace/core/atomic_file.h"

#include <fcntl.h>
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

}  // namespace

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
