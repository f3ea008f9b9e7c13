// The output format a Google Benchmark binary was asked for, so that a program printing more
// than the framework's results (a study, a comparison) keeps stdout to that format.
#pragma once

#include <string>
#include <string_view>

namespace pickplace::motion::bench {

// The value of --benchmark_format (the framework reads it but has no accessor): "console",
// "json" or "csv"; "console" when it is not given. Call before benchmark::Initialize().
inline std::string BenchmarkFormat(int argc, char** argv) {
  constexpr std::string_view kFlag = "--benchmark_format=";
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.substr(0, kFlag.size()) == kFlag) return std::string(arg.substr(kFlag.size()));
  }
  return "console";
}

}  // namespace pickplace::motion::bench
