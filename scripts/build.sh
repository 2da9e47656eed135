#!/usr/bin/env bash
# Set up (Debian packages), configure and build into build/ (or $LIMO_BUILD_DIR).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${LIMO_BUILD_DIR:-$root/build}"
bash "$root/scripts/setup.sh"
jobs="$(nproc 2>/dev/null || echo 2)"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" ${LIMO_CMAKE_FLAGS:-}
fi
cmake --build "$build" -j "$jobs"
