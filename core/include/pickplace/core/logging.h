// Logging goes to stderr through spdlog, so stdout stays clean for results and --json.
#pragma once

#include <mutex>
#include <string>
#include <vector>

namespace pickplace {

// Installs a stderr logger as spdlog's default, writing at once: info and up, debug too when
// `verbose` (benchmarks and tools that show progress).
void ConfigureLogging(bool verbose);

// The command-line program's logging. Verbose: debug and up, written at once. Otherwise info and
// debug are dropped, and warnings and errors are held rather than written, so that a failing
// command prints one line: the command writes the held lines at its end when it succeeds
// (WriteHeldLogs) and only counts them when it fails (DiscardHeldLogs).
void ConfigureCommandLogging(bool verbose);
// Writes the held lines to stderr, in order, and forgets them.
void WriteHeldLogs();
// Forgets the held lines; returns how many there were.
int DiscardHeldLogs();

// Held by whoever writes to or redirects stderr (the loggers, the image decoders while their
// messages are captured), so that the two never interleave.
std::mutex& StderrMutex();

}  // namespace pickplace
