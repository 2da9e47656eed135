#!/usr/bin/env bash
# Quick-start command 1: set up, build, run the demo scenario and write its report
# (results/demo/report.html).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${LIMO_BUILD_DIR:-$root/build}"
bash "$root/scripts/build.sh"
"$build/bin/limo" run "$root/scenarios/demo.yaml" --out "$root/results/demo" --report "$@"
echo "report: $root/results/demo/report.html"
