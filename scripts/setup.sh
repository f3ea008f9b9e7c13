#!/usr/bin/env bash
# Installs every Debian package that building, testing and benchmarking pickplace needs.
# Non-interactive, idempotent (skips what is already installed), works as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libceres-dev libopencv-dev
  # OMPL's CMake config links Boost serialization/filesystem/system and ODE.
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev
  libnlopt-dev libnlopt-cxx-dev libfcl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev libspdlog-dev
  libhidapi-dev
  # The libFuzzer targets (scripts/test.sh --fuzz) build with clang only.
  clang
  # Only the KDL comparison benchmark uses KDL.
  liborocos-kdl-dev
  # The HTML reports embed Chart.js's browser build at build time; their tests render the page
  # in headless Chromium (and skip without it).
  libjs-chart.js chromium
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "setup: need root or sudo to install: ${missing[*]}" >&2
    exit 1
  fi
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
