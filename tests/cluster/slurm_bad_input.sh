#!/usr/bin/env bash
# `limo sweep --slurm/--collect` bad input that needs no cluster (label `unit`): no sbatch on
# PATH, options that need --slurm, --collect on a folder never submitted, and a folder whose
# jobs.tsv belongs to another sweep. Each must exit 2 with a message saying what is wrong.
#
#   slurm_bad_input.sh LIMO_EXE SOURCE_DIR
set -euo pipefail
LIMO=$1
SWEEP="$2/tests/cluster/data/tiny_sweep.yaml"
TMP=$(mktemp -d /tmp/limo_slurm_bad.XXXXXX)
trap 'rm -rf "$TMP"' EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# expect CODE TEXT -- ARGS...: limo ARGS exits CODE with TEXT on stderr. NOPATH=1: with a
# PATH that has no sbatch (nor anything else).
expect() {
  local code=$1 text=$2 got
  shift 3
  set +e
  if [ -n "${NOPATH:-}" ]; then
    env PATH=/nonexistent "$LIMO" "$@" >"$TMP/out" 2>"$TMP/err"
  else
    "$LIMO" "$@" >"$TMP/out" 2>"$TMP/err"
  fi
  got=$?
  set -e
  [ "$got" = "$code" ] || { cat "$TMP/out" "$TMP/err" >&2; fail "limo $*: exit $got, expected $code"; }
  grep -qF -- "$text" "$TMP/err" || { cat "$TMP/err" >&2; fail "limo $*: no '$text' in stderr"; }
  echo "ok: limo $* -> $code: $(head -n 1 "$TMP/err")"
}

NOPATH=1 expect 2 "sbatch not found on PATH" -- sweep "$SWEEP" --slurm --out "$TMP/a"
NOPATH=1 expect 2 "Slurm isn't installed" -- sweep "$SWEEP" --slurm --out "$TMP/a"
[ ! -e "$TMP/a/jobs.tsv" ] || fail "job files were written although there is no sbatch"
expect 2 "need --slurm" -- sweep "$SWEEP" --wait --out "$TMP/b"
expect 2 "need --slurm" -- sweep "$SWEEP" --partition debug --out "$TMP/b"
expect 2 "takes no submission options" -- sweep "$SWEEP" --collect --array-limit 2 --out "$TMP/b"
expect 2 "separate steps" -- sweep "$SWEEP" --slurm --collect --out "$TMP/b"
expect 2 "not submitted with --slurm" -- sweep "$SWEEP" --collect --out "$TMP/b"
# A jobs.tsv of another grid (2 tasks instead of 4).
mkdir -p "$TMP/c"
printf '# header\n0\tx\t/bin/true\n1\ty\t/bin/true\n' >"$TMP/c/jobs.tsv"
expect 2 "written for another sweep" -- sweep "$SWEEP" --collect --out "$TMP/c"
printf '# header\n0\tx\t/bin/true\n' >"$TMP/c/jobs.tsv"
expect 2 "written for another sweep" -- sweep "$SWEEP" --slurm --resubmit-missing --out "$TMP/c"
echo "PASS"
