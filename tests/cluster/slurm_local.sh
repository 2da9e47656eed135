#!/usr/bin/env bash
# A real single-node Slurm cluster (munged + slurmctld + slurmd) on loopback,
# with every file it needs (config, key, sockets, state, spool, logs, PIDs)
# inside one folder, so tests can start and stop it without touching /etc.
#
#   slurm_local.sh start  DIR   # write config, start the daemons, wait for `idle`
#   slurm_local.sh status DIR   # exit 0 and print sinfo if the cluster answers
#   slurm_local.sh smoke  DIR   # 4-task job array via `sbatch --wait`, checks its files
#   slurm_local.sh stop   DIR   # kill the recorded daemons (safe to call twice)
#
# Clients find the cluster through SLURM_CONF: after `start`, `source DIR/env.sh`.
# Needs root (slurmd runs jobs as their submitting user and must be able to
# switch to it) and the Debian packages slurm-wlm and munge.
#
# What breaks in a container sandbox without systemd, and the fix used here:
#  - No systemd, and the packages' postinst cannot start services: we start
#    each daemon ourselves in the foreground (-D / -F) in its own session
#    (setsid), record its PID in DIR/pids/, and kill exactly those on stop.
#  - Clients have no config: without /etc/slurm/slurm.conf sbatch falls back to
#    a DNS SRV lookup ("resolve_ctls_from_dns_srv ... Unknown host"). We export
#    SLURM_CONF=DIR/etc/slurm.conf instead of writing into /etc.
#  - munged's default key and socket live in /etc/munge and /run/munge (owned by
#    user munge, and /run/munge may not exist). We create our own key (0400,
#    owned by root) and socket under DIR/munge and point Slurm at it with
#    AuthInfo=socket=... (used by both auth/munge and cred/munge). munged
#    refuses group/other-writable parent folders, so DIR's parents must not be
#    (mktemp -d gives 0700; /tmp is fine because of its sticky bit).
#  - The host name is not `localhost`: slurmctld only runs on a host named in
#    SlurmctldHost, so that line carries this machine's short host name with
#    the address 127.0.0.1; the node is NodeName=localhost NodeAddr=127.0.0.1
#    and slurmd is started with `-N localhost`. Nothing resolves names via DNS.
#  - cgroups are absent or read-only here: ProctrackType=proctrack/linuxproc,
#    TaskPlugin=task/none, JobAcctGatherType=jobacct_gather/none; no
#    cgroup.conf is read.
#  - Ports: 6817/6818 are the defaults; if either is already taken on loopback
#    (another cluster, e.g. a parallel test run), the next free pair is used.
#  - No slurmdbd: AccountingStorageType=accounting_storage/none, so `sacct`
#    has nothing to report; callers must not depend on it.
#  - Memory: RealMemory is left at its default (1 MB) and select/cons_tres
#    schedules by CPU only, so /proc/meminfo quirks do not drain the node.
#
# Every wait is bounded (SLURM_LOCAL_TIMEOUT seconds, default 60) and ends with
# a message and the tail of the daemon logs; a failed `start` stops whatever it
# had started.
set -euo pipefail

TIMEOUT=${SLURM_LOCAL_TIMEOUT:-60}

die() {
  echo "slurm_local: $*" >&2
  exit 1
}

usage() {
  echo "usage: $0 start|stop|status|smoke DIR" >&2
  exit 2
}

[ $# -eq 2 ] || usage
ACTION=$1
DIR=$2
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd)
export SLURM_CONF="$DIR/etc/slurm.conf"

port_in_use() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

pick_ports() {
  local p=6817
  while port_in_use "$p" || port_in_use "$((p + 1))"; do
    p=$((p + 2))
    [ "$p" -lt 6917 ] || die "no free port pair in 6817..6917 on 127.0.0.1"
  done
  CTLD_PORT=$p
  SLURMD_PORT=$((p + 1))
}

show_logs() {
  local f
  for f in "$DIR"/log/*.log "$DIR"/munge/munged.log; do
    [ -f "$f" ] || continue
    echo "---- tail of $f" >&2
    tail -n 15 "$f" >&2
  done
}

write_config() {
  local cpus host
  cpus=$(nproc)
  host=$(hostname -s)
  mkdir -p "$DIR"/{etc,state,spool,log,pids,munge}
  chmod 0700 "$DIR/munge"
  cat >"$SLURM_CONF" <<EOF
# Written by tests/cluster/slurm_local.sh: one node on loopback, no cgroups.
ClusterName=limo-local
SlurmctldHost=${host}(127.0.0.1)
SlurmctldPort=${CTLD_PORT}
SlurmdPort=${SLURMD_PORT}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${DIR}/munge/munge.socket
StateSaveLocation=${DIR}/state
SlurmdSpoolDir=${DIR}/spool/slurmd-%n
SlurmctldPidFile=${DIR}/pids/slurmctld.pidfile
SlurmdPidFile=${DIR}/pids/slurmd.pidfile
SlurmctldLogFile=${DIR}/log/slurmctld.log
SlurmdLogFile=${DIR}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MaxArraySize=100001
MinJobAge=300
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName=localhost NodeAddr=127.0.0.1 CPUs=${cpus} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  if [ ! -f "$DIR/munge/munge.key" ]; then
    if command -v mungekey >/dev/null; then
      mungekey --create --keyfile="$DIR/munge/munge.key"
    else
      dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
    fi
  fi
  chmod 0400 "$DIR/munge/munge.key"
}

# Starts "$@" in the foreground in its own session; records its PID as NAME.
start_daemon() {
  local name=$1
  shift
  setsid "$@" >"$DIR/log/$name.out" 2>&1 </dev/null &
  echo $! >"$DIR/pids/$name.pid"
}

alive() {
  local f="$DIR/pids/$1.pid"
  [ -f "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null
}

# Waits until "$@" succeeds or TIMEOUT passes; DAEMON must stay alive meanwhile.
wait_for() {
  local what=$1 daemon=$2
  shift 2
  local deadline=$((SECONDS + TIMEOUT))
  until "$@" >/dev/null 2>&1; do
    if ! alive "$daemon"; then
      show_logs
      die "$daemon exited while waiting for $what (logs above, all in $DIR/log)"
    fi
    if [ "$SECONDS" -ge "$deadline" ]; then
      show_logs
      die "timed out after ${TIMEOUT}s waiting for $what"
    fi
    sleep 0.5
  done
}

node_idle() { [ "$(sinfo -h -n localhost -o %t 2>/dev/null)" = idle ]; }

do_start() {
  [ "$(id -u)" -eq 0 ] || die "must run as root (slurmd runs jobs as their users)"
  local exe
  for exe in munged slurmctld slurmd sinfo sbatch; do
    command -v "$exe" >/dev/null || die "$exe not found: install the Debian packages slurm-wlm and munge (scripts/setup.sh)"
  done
  if alive munged || alive slurmctld || alive slurmd; then
    die "a cluster is already running from $DIR (stop it first)"
  fi
  pick_ports
  write_config
  # From here on, a failure stops whatever was started.
  trap 'do_stop >/dev/null 2>&1 || true' ERR EXIT

  start_daemon munged munged --foreground --force \
    --socket="$DIR/munge/munge.socket" --key-file="$DIR/munge/munge.key" \
    --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/munge/munged.log" \
    --seed-file="$DIR/munge/munged.seed"
  wait_for "the munge socket" munged test -S "$DIR/munge/munge.socket"
  wait_for "munge to encode and decode a credential" munged \
    bash -c "munge --socket='$DIR/munge/munge.socket' -n | unmunge --socket='$DIR/munge/munge.socket'"

  start_daemon slurmctld slurmctld -D -i -f "$SLURM_CONF"
  wait_for "slurmctld to answer" slurmctld scontrol ping
  start_daemon slurmd slurmd -D -N localhost -f "$SLURM_CONF"
  wait_for "node localhost to be idle in sinfo" slurmd node_idle

  cat >"$DIR/env.sh" <<EOF
export SLURM_CONF='$SLURM_CONF'
EOF
  trap - ERR EXIT
  echo "slurm_local: cluster up in $DIR (slurmctld port $CTLD_PORT); source $DIR/env.sh"
}

do_stop() {
  local name pid i
  # Reverse order: node daemon, controller, then munge.
  for name in slurmd slurmctld munged; do
    [ -f "$DIR/pids/$name.pid" ] || continue
    pid=$(cat "$DIR/pids/$name.pid")
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for i in $(seq 1 40); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.25
      done
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$DIR/pids/$name.pid"
  done
  # slurmstepd processes of jobs still running when slurmd stopped: only the
  # ones started by this cluster (their environment carries our SLURM_CONF).
  local p
  for p in /proc/[0-9]*; do
    [ "$(cat "$p/comm" 2>/dev/null)" = slurmstepd ] || continue
    if tr '\0' '\n' <"$p/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$SLURM_CONF"; then
      kill -KILL "${p#/proc/}" 2>/dev/null || true
    fi
  done
  echo "slurm_local: stopped cluster in $DIR"
}

do_status() {
  alive slurmctld || die "slurmctld is not running (from $DIR)"
  alive slurmd || die "slurmd is not running (from $DIR)"
  timeout 10 sinfo || die "sinfo did not answer"
}

do_smoke() {
  local out="$DIR/smoke" i jobid
  rm -rf "$out"
  mkdir -p "$out"
  # The tasks write files named after their index; --wait returns when all end.
  jobid=$(timeout "$((TIMEOUT * 2))" sbatch --parsable --wait --array=0-3 \
    --output="$out/task_%a.out" --chdir="$out" \
    --wrap 'echo "task $SLURM_ARRAY_TASK_ID of job $SLURM_ARRAY_JOB_ID" > "result_$SLURM_ARRAY_TASK_ID.txt"') ||
    {
      show_logs
      die "smoke job array failed or timed out"
    }
  jobid=${jobid%%;*}
  for i in 0 1 2 3; do
    [ -f "$out/result_$i.txt" ] || die "smoke: task $i wrote no result_$i.txt"
    grep -qx "task $i of job $jobid" "$out/result_$i.txt" ||
      die "smoke: result_$i.txt has '$(cat "$out/result_$i.txt")', expected 'task $i of job $jobid'"
  done
  echo "slurm_local: smoke job $jobid ran 4 array tasks"
}

case $ACTION in
  start) do_start ;;
  stop) do_stop ;;
  status) do_status ;;
  smoke) do_smoke ;;
  *) usage ;;
esac
