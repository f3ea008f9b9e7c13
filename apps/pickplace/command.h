// What every `pickplace` subcommand shares: the global options and the exit-code contract.
//
// A subcommand is one file, commands/<name>_command.cc, defining Register<Name>Command(). It adds
// itself to the parent app with its options and a callback; results go to stdout (as JSON with
// --json), logs go to stderr (warnings are held and written at the end of a successful run; info
// only with -v). Bad input throws pickplace::Error, which main() prints as one line on stderr and
// turns into kExitError. An expected failure (IK has no solution, no path, no board found, a
// result that fails its quality gate) is reported by the command through NoResult(), which main()
// prints as one line on stderr and turns into kExitNoResult. The parser's own refusals (an
// unknown flag, a missing argument, a value that is not a number or outside its flag's range) are
// one line too, and kExitUsage.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace pickplace::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;     // bad input, bad configuration, I/O failure
inline constexpr int kExitUsage = 2;     // the command line does not parse
inline constexpr int kExitNoResult = 3;  // valid request without a usable result

struct GlobalOptions {
  bool json = false;     // machine-readable output on stdout
  bool verbose = false;  // debug logging on stderr
};

struct CommandContext {
  const GlobalOptions* global = nullptr;
  int* exit_code = nullptr;          // the callback sets it; main returns it
  std::string* no_result = nullptr;  // why there is no result (kExitNoResult)
};

// A valid request without a usable result: exit status 3, and `reason` as the one line main()
// writes on stderr ("pickplace: no result: <reason>"). The first reason given is kept.
inline void NoResult(const CommandContext& ctx, const std::string& reason) {
  *ctx.exit_code = kExitNoResult;
  if (ctx.no_result != nullptr && ctx.no_result->empty()) *ctx.no_result = reason;
}

// Prints a JSON value on stdout (pretty, one document per command run).
void PrintJson(const nlohmann::json& value);

}  // namespace pickplace::app
