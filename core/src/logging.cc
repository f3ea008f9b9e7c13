#include "pickplace/core/logging.h"

#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

namespace pickplace {
namespace {

// Held lines kept at most (a runaway loop of warnings must not grow without bound); the rest
// are counted.
constexpr size_t kMaxHeldLines = 200;
constexpr const char* kPattern = "[%H:%M:%S.%e] [%l] %v";

// Writes each formatted line to stderr under StderrMutex().
class StderrSink : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    std::lock_guard<std::mutex> lock(StderrMutex());
    std::fwrite(line.data(), 1, line.size(), stderr);
  }
  void flush_() override {
    std::lock_guard<std::mutex> lock(StderrMutex());
    std::fflush(stderr);
  }
};

// Keeps the formatted lines for WriteHeldLogs / DiscardHeldLogs.
class HoldingSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::vector<std::string> Take(int* total) {
    std::lock_guard<std::mutex> lock(mutex_);
    *total = total_;
    total_ = 0;
    return std::exchange(lines_, {});
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    ++total_;
    if (lines_.size() >= kMaxHeldLines) return;
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    lines_.emplace_back(line.data(), line.size());
  }
  void flush_() override {}

 private:
  std::vector<std::string> lines_;
  int total_ = 0;
};

std::shared_ptr<HoldingSink>& Holding() {
  static std::shared_ptr<HoldingSink> sink;
  return sink;
}

void Install(std::shared_ptr<spdlog::sinks::sink> sink, spdlog::level::level_enum level) {
  auto logger = std::make_shared<spdlog::logger>("pickplace", std::move(sink));
  logger->set_pattern(kPattern);
  logger->set_level(level);
  spdlog::set_default_logger(logger);
}

}  // namespace

std::mutex& StderrMutex() {
  static std::mutex mutex;
  return mutex;
}

void ConfigureLogging(bool verbose) {
  Holding().reset();
  Install(std::make_shared<StderrSink>(), verbose ? spdlog::level::debug : spdlog::level::info);
}

void ConfigureCommandLogging(bool verbose) {
  if (verbose) {
    ConfigureLogging(true);
    return;
  }
  Holding() = std::make_shared<HoldingSink>();
  Install(Holding(), spdlog::level::warn);
}

void WriteHeldLogs() {
  if (!Holding()) return;
  int total = 0;
  const std::vector<std::string> lines = Holding()->Take(&total);
  std::lock_guard<std::mutex> lock(StderrMutex());
  for (const std::string& line : lines) std::fwrite(line.data(), 1, line.size(), stderr);
  if (total > static_cast<int>(lines.size())) {
    std::fprintf(stderr, "(%d more warnings; -v shows every line)\n",
                 total - static_cast<int>(lines.size()));
  }
}

int DiscardHeldLogs() {
  if (!Holding()) return 0;
  int total = 0;
  Holding()->Take(&total);
  return total;
}

}  // namespace pickplace
