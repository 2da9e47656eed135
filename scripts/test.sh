#!/usr/bin/env bash
# Quick-start command 2: set up, build, run the whole test suite (unit + scenarios).
# Extra arguments go to ctest (e.g. -L unit, -R Ikd).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${LIMO_BUILD_DIR:-$root/build}"
bash "$root/scripts/build.sh"
cd "$build"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
