#!/usr/bin/env bash
# ctest `cluster`: a sweep on a real single-node Slurm (tests/cluster/slurm_local.sh) gives the
# same sweep.csv as the same sweep run locally. Along the way: a task that crashes (its
# `limo run` gets SIGSEGV) is listed by --collect with its logs, --resubmit-missing reruns just
# that task, and bad input (no sbatch on PATH, a partition Slurm refuses) exits 2 with a clear
# message. The daemons are always stopped (trap), every wait is bounded.
#
#   sweep_on_slurm.sh LIMO_EXE SOURCE_DIR
#
# Needs root and the Debian packages slurm-wlm and munge. Without them it prints SKIP and
# exits 77 (ctest: skipped), except under CI (CI set), where it fails instead.
set -euo pipefail

LIMO=$1
SRC=$2
HERE="$SRC/tests/cluster"
SWEEP="$HERE/data/tiny_sweep.yaml"
WAIT_S=${LIMO_CLUSTER_TIMEOUT:-300}

skip() {
  if [ -n "${CI:-}" ]; then
    echo "FAIL: cannot run the cluster test under CI: $*" >&2
    exit 1
  fi
  echo "SKIP: cluster test not run: $*"
  exit 77
}
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

[ "$(id -u)" -eq 0 ] || skip "needs root (slurmd runs jobs as their users)"
for exe in munged slurmctld slurmd sbatch squeue; do
  command -v "$exe" >/dev/null || skip "$exe not installed (scripts/setup.sh installs slurm-wlm and munge)"
done

TMP=$(mktemp -d /tmp/limo_cluster.XXXXXX)
CLUSTER="$TMP/cluster"
cleanup() {
  "$HERE/slurm_local.sh" stop "$CLUSTER" >/dev/null 2>&1 || true
  if [ -z "${LIMO_CLUSTER_KEEP:-}" ]; then rm -rf "$TMP"; else echo "kept $TMP"; fi
}
trap cleanup EXIT

# Runs limo, recording exit code, stdout and stderr in $TMP/last.{code,out,err}.
limo() {
  set +e
  "$LIMO" "$@" >"$TMP/last.out" 2>"$TMP/last.err"
  echo $? >"$TMP/last.code"
  set -e
}
expect_code() {
  local want=$1 what=$2 got
  got=$(cat "$TMP/last.code")
  if [ "$got" != "$want" ]; then
    echo "--- stdout:" >&2
    cat "$TMP/last.out" >&2
    echo "--- stderr:" >&2
    cat "$TMP/last.err" >&2
    fail "$what: exit $got, expected $want"
  fi
}
expect_in() {
  local file=$1 text=$2 what=$3
  grep -qF -- "$text" "$file" || {
    cat "$file" >&2
    fail "$what: '$text' not in $file"
  }
}
# Two CSV tables equal cell by cell but the timing.* columns (wall and CPU time, memory, which
# differ between any two runs), with `rows` data rows.
expect_same_table() {
  local a=$1 b=$2 rows=$3
  python3 - "$a" "$b" "$rows" <<'EOF'
import csv, sys
def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, h in enumerate(rows[0]) if not h.startswith("timing.")]
    return [[r[i] for i in keep] for r in rows]
local, slurm, rows = table(sys.argv[1]), table(sys.argv[2]), int(sys.argv[3])
if len(local) != rows + 1:
    sys.exit(f"{sys.argv[1]} has {len(local) - 1} rows, expected {rows}")
for i, (a, b) in enumerate(zip(local, slurm)):
    for h, x, y in zip(local[0], a, b):
        if x != y:
            sys.exit(f"row {i} column {h}: local {x!r}, slurm {y!r}")
if len(local) != len(slurm) or local[0] != slurm[0]:
    sys.exit(f"tables differ in shape: {len(local)} vs {len(slurm)} rows")
print(f"{sys.argv[2]}: {len(local) - 1} rows x {len(local[0])} columns equal (timing.* excluded)")
EOF
}
wait_until() {
  local what=$1
  shift
  local deadline=$((SECONDS + WAIT_S))
  until "$@"; do
    [ "$SECONDS" -lt "$deadline" ] || fail "timed out after ${WAIT_S}s waiting for $what"
    sleep 0.2
  done
}

echo "== starting a single-node Slurm in $CLUSTER"
"$HERE/slurm_local.sh" start "$CLUSTER"
# shellcheck disable=SC1091
source "$CLUSTER/env.sh"

echo "== the reference: the same sweep run locally"
limo sweep "$SWEEP" --out "$TMP/local" --jobs 2
expect_code 0 "local sweep"
[ -f "$TMP/local/sweep.csv" ] || fail "local sweep wrote no sweep.csv"

echo "== bad input: no sbatch on PATH"
PATH=/nonexistent limo sweep "$SWEEP" --slurm --out "$TMP/nosbatch"
expect_code 2 "--slurm without sbatch on PATH"
expect_in "$TMP/last.err" "sbatch not found on PATH" "no-sbatch message"
expect_in "$TMP/last.err" "Slurm isn't installed" "no-sbatch message"

echo "== bad input: a partition Slurm refuses (sbatch's stderr relayed)"
limo sweep "$SWEEP" --slurm --partition no_such_partition --out "$TMP/badpart"
expect_code 2 "--slurm --partition no_such_partition"
expect_in "$TMP/last.err" "sbatch refused the job array" "refused-submission message"
expect_in "$TMP/last.err" "Invalid partition name specified" "sbatch's own message"

echo "== the sweep on Slurm, one task at a time; task 0 is made to crash"
OUT="$TMP/slurm"
limo sweep "$SWEEP" --slurm --array-limit 1 --time 00:10:00 --out "$OUT"
expect_code 0 "--slurm"
JOB=$(head -n 1 "$TMP/last.out")
[[ "$JOB" =~ ^[0-9]+$ ]] || fail "first stdout line of --slurm is '$JOB', expected the job id"
[ "$(grep -vc '^#' "$OUT/jobs.tsv")" -eq 4 ] || fail "jobs.tsv does not have 4 tasks"
expect_in "$OUT/sweep.sbatch" "#SBATCH --array=0-3%1" "array line"
ID0=$(awk -F'\t' '$1 == "0" { print $2 }' "$OUT/jobs.tsv")

# Task 0's `limo run` (found by its --out folder, which only it has) gets SIGSEGV.
limo_pid_of_task0() {
  local p
  [ ! -f "$OUT/slurm/status/$ID0.exit" ] || fail "task 0 ended before the test could crash it"
  local comm
  # Bash builtins only in the scan: a `cat` per process made one pass over a busy machine's
  # processes take longer than the whole task (seen with two builds running beside it).
  for p in /proc/[0-9]*; do
    read -r comm 2>/dev/null <"$p/comm" || continue
    [ "$comm" = limo ] || continue
    if tr '\0' '\n' <"$p/cmdline" 2>/dev/null | grep -qxF -- "$OUT/runs/$ID0"; then
      PID0=${p#/proc/}
      return 0
    fi
  done
  return 1
}
wait_until "task 0's limo run to start" limo_pid_of_task0
kill -SEGV "$PID0"

# One task at a time: tasks 1..3 are still queued now (each run takes seconds).
limo sweep "$SWEEP" --collect --out "$OUT"
expect_code 1 "--collect while tasks are queued"
expect_in "$TMP/last.err" "still queued or running" "--collect while queued"
limo sweep "$SWEEP" --slurm --out "$OUT"
expect_code 2 "--slurm again while tasks are queued"
expect_in "$TMP/last.err" "before submitting again" "--slurm while queued"
job_gone() { [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ]; }
wait_until "job $JOB to end" job_gone

echo "== --collect lists the crashed task with its logs"
limo sweep "$SWEEP" --collect --out "$OUT"
expect_code 1 "--collect with a crashed task"
expect_in "$TMP/last.err" "task 0 ($ID0): killed by signal 11" "crash listing"
expect_in "$TMP/last.err" "log: $OUT/runs/$ID0/sweep_run.log" "crash listing: run log"
expect_in "$TMP/last.err" "slurm log: $OUT/slurm/task-0.log" "crash listing: slurm log"
expect_in "$TMP/last.err" "--resubmit-missing" "crash listing: how to rerun"
[ -f "$OUT/slurm/task-0.log" ] || fail "no Slurm log for task 0"
expect_in "$OUT/slurm/task-0.log" "== exit 139" "task 0's log"
[ "$(grep -c '^runs/' "$OUT/sweep.csv")" -eq 4 ] || fail "sweep.csv should have 4 rows (1 error)"

echo "== --resubmit-missing --wait reruns task 0 only"
limo sweep "$SWEEP" --slurm --resubmit-missing --wait --out "$OUT"
expect_code 0 "--slurm --resubmit-missing --wait"
expect_in "$OUT/slurm/submissions" " --array=0" "resubmission of task 0 only"
[ "$(wc -l <"$OUT/slurm/submissions")" -eq 2 ] || fail "expected 2 submissions"

echo "== --collect: the same CSV as the local sweep"
limo sweep "$SWEEP" --collect --out "$OUT"
expect_code 0 "--collect after the rerun"
for f in sweep.csv summary.md; do [ -f "$OUT/$f" ] || fail "--collect wrote no $f"; done
expect_same_table "$TMP/local/sweep.csv" "$OUT/sweep.csv" 4 || fail "sweep.csv differs"

echo "== a comparison on Slurm (two presets and an outside command): the same table as locally"
COMPARE="$HERE/data/tiny_compare.yaml"
REPLAY="replay=$LIMO odometry {log} --out {out}"
limo compare "$COMPARE" --method "$REPLAY" --out "$TMP/cmp_local" --jobs 2
expect_code 0 "local comparison"
limo compare "$COMPARE" --method "$REPLAY" --slurm --wait --out "$TMP/cmp_slurm"
expect_code 0 "compare --slurm --wait"
[ "$(grep -vc '^#' "$TMP/cmp_slurm/jobs.tsv")" -eq 3 ] || fail "compare jobs.tsv does not have 3 tasks"
expect_in "$TMP/cmp_slurm/jobs.tsv" "replay/runs/lap_s1" "the command method's task"
limo compare "$COMPARE" --method "$REPLAY" --collect --out "$TMP/cmp_slurm"
expect_code 0 "compare --collect"
[ ! -e "$TMP/cmp_slurm/logs" ] || fail "the tasks' sensor logs were left behind"
expect_same_table "$TMP/cmp_local/comparison.csv" "$TMP/cmp_slurm/comparison.csv" 3 ||
  fail "comparison.csv differs between local and Slurm runs"

echo "PASS: sweep and comparison on Slurm = local; crash listed and resubmitted; bad input exits 2"
