// Helpers shared by the tests and benchmarks: where the real datasets are, and the seed for
// randomised tests. The library does not link GoogleTest (benchmarks use it too):
// PICKPLACE_REQUIRE_REAL_DATA expands to GTEST_SKIP, so only a test may use it.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "pickplace/core/random.h"

namespace pickplace::testing {

// The folder holding the real datasets (../shared/datasets): PICKPLACE_REAL_DATA when set, else
// ../shared/datasets next to the source tree; nullopt when neither exists.
inline std::optional<std::filesystem::path> RealDataDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const char* env = std::getenv("PICKPLACE_REAL_DATA"); env != nullptr && *env != '\0') {
    if (fs::is_directory(env, ec)) return fs::path(env);
    return std::nullopt;
  }
  const fs::path fallback = fs::path(PICKPLACE_SOURCE_DIR) / ".." / "shared" / "datasets";
  if (fs::is_directory(fallback, ec)) return fs::canonical(fallback, ec);
  return std::nullopt;
}

// The seed for a randomised test: `default_seed` unless PICKPLACE_SEED overrides it. Tests print
// it on failure via SCOPED_TRACE so a failing case can be replayed.
inline uint64_t TestSeed(uint64_t default_seed = 20261213) {
  return SeedFromEnvironment(default_seed);
}

// An ASan + UBSan build runs several times slower: tests with wall-clock budgets (planners that
// stop at a deadline) multiply them by kTimeScale so that the budget, not the build, decides.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitizedBuild = true;
inline constexpr double kTimeScale = 10.0;
#else
inline constexpr bool kSanitizedBuild = false;
inline constexpr double kTimeScale = 1.0;
#endif

}  // namespace pickplace::testing

// Skips the current test when the real datasets are absent; binds `dir` to their folder.
#define PICKPLACE_REQUIRE_REAL_DATA(dir)                                            \
  const auto dir##_opt = ::pickplace::testing::RealDataDir();                       \
  if (!dir##_opt) GTEST_SKIP() << "real datasets absent (set PICKPLACE_REAL_DATA)"; \
  const std::filesystem::path dir = *dir##_opt
