#!/usr/bin/env bash
# Quick-start command 1: set up, build, run the demo scenario and write its report
# (results/demo/report.html).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${LIMO_BUILD_DIR:-$root/build}"
bash "$root/scripts/build.sh"
# limo run exits 1 when the scenario's pass criteria fail: the demo still ran and its report
# says why; only bad input (2) or a crash makes this command fail.
rc=0
"$build/bin/limo" run "$root/scenarios/demo.yaml" --out "$root/results/demo" --report "$@" || rc=$?
if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ]; then exit "$rc"; fi
echo "open $root/results/demo/report.html"
