#!/usr/bin/env bash
# Installs what is missing, configures, builds and runs every test.
#   scripts/test.sh             Release build in build/, all tests
#   scripts/test.sh --sanitize  ASan + UBSan build in build-sanitize/: libraries and unit tests
#   scripts/test.sh --fuzz      clang build in build-fuzz/: the libFuzzer targets, a few seconds
#                               each from the seed corpus (PICKPLACE_FUZZ_SECONDS, default 5)
# Environment: PICKPLACE_REAL_DATA (folder with the real datasets, default ../shared/datasets
# next to the repository; tests that need it skip when it is absent), PICKPLACE_SEED (seed for the
# randomised tests), JOBS (parallel jobs, default: number of cores).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

sanitize=0
fuzz=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    --fuzz) fuzz=1 ;;
    *) echo "usage: scripts/test.sh [--sanitize | --fuzz]" >&2; exit 2 ;;
  esac
done

scripts/setup.sh

jobs=${JOBS:-$(nproc)}
ctest_args=()
if [ -z "${PICKPLACE_REAL_DATA:-}" ] && [ -d "$root/../shared/datasets" ]; then
  export PICKPLACE_REAL_DATA="$root/../shared/datasets"
fi

if [ "$fuzz" -eq 1 ]; then
  build=build-fuzz
elif [ "$sanitize" -eq 1 ]; then
  build=build-sanitize
else
  build=build
fi
# Ninja schedules the two cores better than make; an existing build folder keeps its generator.
generator=()
if [ ! -f "$build/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then
  generator=(-G Ninja)
fi

if [ "$fuzz" -eq 1 ]; then
  # The fuzz targets and the libraries they read with, instrumented for coverage; nothing else.
  cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DPICKPLACE_FUZZ=ON \
    -DPICKPLACE_BUILD_BENCHMARKS=OFF -DPICKPLACE_BUILD_APPS=OFF \
    -DPICKPLACE_FUZZ_SECONDS="${PICKPLACE_FUZZ_SECONDS:-5}"
  cmake --build "$build" -j "$jobs" --target fuzzers
  ctest --test-dir "$build" --output-on-failure -j "$jobs" -L fuzz
  exit 0
elif [ "$sanitize" -eq 1 ]; then
  # -O1 with minimal debug info: fast enough to run, much cheaper to compile than -O2 -g. The
  # libraries and their tests only: the command-line tests run in the Release build.
  cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DPICKPLACE_SANITIZE=ON \
    -DPICKPLACE_BUILD_BENCHMARKS=OFF -DPICKPLACE_BUILD_APPS=OFF
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  # The tracker's runs per motion render a hundred twin frames each (over 2 min apiece under
  # ASan); one tracker case stays here and all of them run in the Release build.
  ctest_args=(-E "TrackerMotionTest|TrackerTest.TheSeedsCubicTrailsTheIntercept")
else
  cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs" "${ctest_args[@]}"
