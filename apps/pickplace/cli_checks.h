// Checks of command-line values made by the parser, so that a bad number is refused with the
// flag's name before any work: every numeric option gets them (AddNumberChecks), and bounded
// flags add a range (InRange) that names the bound. Text values must not be empty.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace pickplace::app {

// Most threads a command runs (--threads): more than any workstation has cores; each thread holds
// an image and its detector's buffers.
inline constexpr int kMaxThreads = 64;
// Control rates of the arm [Hz]: a position read at least every 10 s and at most every 0.1 ms
// (the arm's own loop runs at 1 kHz).
inline constexpr double kMinControlRateHz = 0.1;
inline constexpr double kMaxControlRateHz = 10000.0;
// Most balls in a random twin scene (sort, armsim): more than the lab's 7x10 board holds on its
// inner corners.
inline constexpr int kMaxSceneBalls = 100;

// Adds to every option of `app` and of its subcommands, whoever added them: the value must be a
// whole number for integer options (an empty string is not 0), finite for real ones (no nan,
// inf), not negative for unsigned ones (the parser would wrap -1 to 2^64 - 1), and not empty for
// text (a file name "" writes or reads nothing). Call once every command is registered.
void AddValueChecks(CLI::App* app);

// The value must lie in [lo, hi]; the message names both bounds and the unit (e.g. "px").
CLI::Validator InRange(double lo, double hi, std::string_view unit = {});
// The value must be > 0 and <= hi.
CLI::Validator PositiveUpTo(double hi, std::string_view unit = {});

// A token the parser would take for a flag although it is a number that is not finite ("-inf",
// "-nan"): the one-line message naming it (and the flag before it), or "" when there is none.
std::string NonFiniteNegativeToken(const std::vector<std::string>& args);

}  // namespace pickplace::app
