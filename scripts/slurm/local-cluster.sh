#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying vkrt-slurm and for tests/slurm_cluster.rs.
#
#   local-cluster.sh up DIR     start munged, slurmctld and slurmd with everything under DIR
#   local-cluster.sh env DIR    print the export that points sbatch/squeue/sinfo at it
#   local-cluster.sh down DIR   cancel its jobs and stop what `up` started (also after a failed up)
#
# Debian 12's packages (apt-get install -y --no-install-recommends slurmctld slurmd slurm-client
# munge), run as root, without systemd: the munge key and socket, slurm.conf, state, spool, logs and
# pid files all live under DIR, and the daemons listen on ports picked free for this run, so the
# system's own Slurm (if any) and other runs are left alone.
set -euo pipefail

prog=$(basename "$0")

usage() {
  cat <<EOF
Usage: $prog up DIR | env DIR | down DIR | status DIR

A one-node Slurm cluster on localhost, everything under DIR (munge key and socket, slurm.conf,
state, spool, logs, pid files), for trying scripts/slurm/vkrt-slurm without a real cluster.

  up DIR      create DIR, write its munge key and slurm.conf (free ports picked at random),
              start munged, slurmctld and slurmd, and wait until sinfo shows the node idle
              (at most \$VKRT_SLURM_UP_TIMEOUT seconds, default 60). On failure it prints the
              daemons' logs, stops what it started and exits 1.
  env DIR     print 'export SLURM_CONF=DIR/etc/slurm.conf': eval "\$($prog env DIR)"
              makes sbatch, squeue, sinfo, scontrol and scancel talk to this cluster.
  down DIR    cancel the cluster's jobs, stop its daemons (by their pid files, then any process
              left that carries this cluster's marker in its environment) and leave DIR in
              place (its logs stay readable). Safe after a failed or partial 'up', and twice.
  status DIR  sinfo and squeue of the cluster.

Needs root, and the Debian packages slurmctld slurmd slurm-client munge. DIR must be an
absolute-able path without whitespace (slurm.conf cannot quote), short enough for a Unix socket.
EOF
}

die() {
  echo "$prog: $*" >&2
  exit 1
}

[ $# -ge 1 ] || {
  usage >&2
  exit 2
}
case "$1" in
  -h | --help)
    usage
    exit 0
    ;;
esac
[ $# -eq 2 ] || {
  usage >&2
  exit 2
}
cmd=$1
dir=$2
case "$dir" in
  *[[:space:]]*) die "DIR must not contain whitespace (slurm.conf cannot quote it): '$dir'" ;;
esac
mkdir_p() { mkdir -p -- "$@"; }
if [ "$cmd" = up ]; then
  mkdir_p "$dir"
fi
[ -d "$dir" ] || die "no such directory: $dir"
dir=$(cd -- "$dir" && pwd -P)
conf=$dir/etc/slurm.conf
socket=$dir/munge/munge.socket.2
# Every daemon gets this in its environment; slurmstepd and the job processes inherit it, so
# `down` can find what is left of this cluster (and only of this cluster) even without pid files.
marker="VKRT_LOCAL_CLUSTER=$dir"

# The pids of processes whose environment carries this cluster's marker (or whose jobs were
# submitted against its slurm.conf), other than this shell.
marked_pids() {
  local p env
  for p in /proc/[0-9]*; do
    p=${p#/proc/}
    [ "$p" = "$$" ] && continue
    env=$(tr '\0' '\n' 2>/dev/null <"/proc/$p/environ") || continue
    if grep -qxF -e "$marker" -e "SLURM_CONF=$conf" <<<"$env"; then
      echo "$p"
    fi
  done
}

# Whether pid $1 is alive and is program $2 (guards against a recycled pid in a stale file). By
# its command name: Debian's /usr/sbin/slurmctld and slurmd are links to slurmctld-wlm, slurmd-wlm.
runs() {
  local comm
  [ -n "$1" ] && kill -0 "$1" 2>/dev/null || return 1
  comm=$(cat "/proc/$1/comm" 2>/dev/null) || return 1
  [ "$comm" = "$2" ]
}

# Sends TERM to the given pids, waits up to 10 s, then KILLs what is left.
stop_pids() {
  local p left i
  [ $# -gt 0 ] || return 0
  kill -TERM "$@" 2>/dev/null || true
  for ((i = 0; i < 100; i++)); do
    left=()
    for p in "$@"; do
      kill -0 "$p" 2>/dev/null && left+=("$p")
    done
    [ ${#left[@]} -eq 0 ] && return 0
    sleep 0.1
  done
  echo "$prog: killing ${left[*]} (still running 10 s after SIGTERM)" >&2
  kill -KILL "${left[@]}" 2>/dev/null || true
}

down() {
  local name pid pids=()
  export SLURM_CONF=$conf
  # Cancel the jobs first, so slurmd kills their steps the ordinary way.
  if [ -f "$conf" ] && [ -f "$dir/run/slurmctld.pid" ] && runs "$(cat "$dir/run/slurmctld.pid")" slurmctld; then
    local jobs
    jobs=$(timeout 10 squeue -h -o %A 2>/dev/null || true)
    if [ -n "$jobs" ]; then
      # shellcheck disable=SC2086 # one job id a word
      timeout 10 scancel $jobs 2>/dev/null || true
      for ((i = 0; i < 50; i++)); do
        [ -z "$(timeout 5 squeue -h -o %A 2>/dev/null || true)" ] && break
        sleep 0.2
      done
    fi
  fi
  for name in slurmd slurmctld munged; do
    pid=$(cat "$dir/run/$name.pid" 2>/dev/null || true)
    if runs "$pid" "$name"; then
      pids+=("$pid")
    fi
  done
  stop_pids "${pids[@]}"
  # Whatever is left: slurmstepd and job processes, or daemons whose pid file was never written.
  # Children of the daemons (slurmctld's slurmscriptd) take a moment to go by themselves.
  local i
  for ((i = 0; i < 20; i++)); do
    mapfile -t pids < <(marked_pids)
    [ ${#pids[@]} -gt 0 ] || break
    sleep 0.1
  done
  if [ ${#pids[@]} -gt 0 ]; then
    local names=""
    for pid in "${pids[@]}"; do
      names+=" $pid ($(cat "/proc/$pid/comm" 2>/dev/null || echo gone))"
    done
    echo "$prog: stopping leftover processes of $dir:$names" >&2
    stop_pids "${pids[@]}"
  fi
  rm -f -- "$dir"/run/*.pid "$socket" "$socket.lock"
}

show_logs() {
  local f
  for f in "$dir"/log/*.log "$dir"/log/*.out; do
    [ -s "$f" ] || continue
    echo "===== $f (last 40 lines) =====" >&2
    tail -n 40 -- "$f" >&2
  done
}

# A TCP port no socket on this machine uses, below the ephemeral range, with the next one free too.
port_in_use() {
  local hex
  hex=$(printf ':%04X ' "$1")
  grep -qF -- "$hex" /proc/net/tcp /proc/net/tcp6 2>/dev/null
}
free_port_pair() {
  local lo i p
  lo=$(awk '{print $1}' /proc/sys/net/ipv4/ip_local_port_range 2>/dev/null || echo 32768)
  [ "$lo" -gt 12000 ] || lo=32768
  for ((i = 0; i < 200; i++)); do
    p=$((10000 + (RANDOM * 32768 + RANDOM) % (lo - 10002)))
    if ! port_in_use "$p" && ! port_in_use $((p + 1)); then
      echo "$p"
      return 0
    fi
  done
  die "no free TCP port pair found"
}

up() {
  local timeout=${VKRT_SLURM_UP_TIMEOUT:-60}
  [ "$(id -u)" -eq 0 ] || die "must run as root (slurmd runs jobs as any user; SlurmUser=root)"
  local b
  for b in munged mungekey slurmctld slurmd sinfo; do
    command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin:/sbin command -v "$b" >/dev/null 2>&1 ||
      die "$b not found: apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge"
  done
  export PATH=$PATH:/usr/sbin:/sbin
  [ ${#socket} -lt 100 ] || die "DIR is too long for a Unix socket path: $socket"
  # slurmctld and slurmd kill the daemon their pid file names when they start: never start a
  # second cluster over a live one.
  local live
  live=$(marked_pids | tr '\n' ' ')
  [ -z "$live" ] || die "processes of a cluster in $dir are running ($live): run '$prog down $dir' first"
  mkdir_p "$dir/etc" "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  chmod 0700 "$dir/munge"

  # munge: its own key, socket, pid, log and seed files. --force: munged would refuse a key or
  # socket directory under a world-writable /tmp otherwise.
  if [ ! -s "$dir/munge/munge.key" ]; then
    mungekey --create --keyfile="$dir/munge/munge.key" --force 2>/dev/null ||
      dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  fi
  chmod 0600 "$dir/munge/munge.key"

  local port node
  port=$(free_port_pair)
  # The node as slurmd sees it (CPUs, sockets, cores, threads, memory): the first line of -C.
  node=$(slurmd -C | head -n 1)
  case "$node" in
    NodeName=*) ;;
    *) die "unexpected 'slurmd -C' output: $node" ;;
  esac
  local nodename=${node%% *}
  nodename=${nodename#NodeName=}
  : >"$dir/etc/plugstack.conf"
  cat >"$conf" <<EOF
# Written by scripts/slurm/local-cluster.sh: a one-node cluster under $dir.
ClusterName=vkrtlocal
SlurmctldHost=$nodename(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$dir/etc/plugstack.conf
# No cgroups, no accounting: what works in a container without systemd.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# Schedule at once rather than on the default 60 s / 30 s passes: tests wait on it.
SchedulerParameters=sched_interval=2,bf_interval=2
ReturnToService=2
SlurmdTimeout=60
KillWait=30
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

  export SLURM_CONF=$conf
  env "$marker" munged --force \
    --socket="$socket" --key-file="$dir/munge/munge.key" --pid-file="$dir/run/munged.pid" \
    --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" \
    </dev/null >>"$dir/log/munged.out" 2>&1 || up_failed "munged did not start"
  wait_for "munged's socket" test -S "$socket" || up_failed
  env "$marker" slurmctld -f "$conf" </dev/null >>"$dir/log/slurmctld.out" 2>&1 ||
    up_failed "slurmctld did not start"
  wait_for "slurmctld's pid file" test -s "$dir/run/slurmctld.pid" || up_failed
  env "$marker" slurmd -f "$conf" -N "$nodename" </dev/null >>"$dir/log/slurmd.out" 2>&1 ||
    up_failed "slurmd did not start"
  wait_for "slurmd's pid file" test -s "$dir/run/slurmd.pid" || up_failed
  local i state=""
  for ((i = 0; i < timeout * 5; i++)); do
    state=$(timeout 5 sinfo -h -N -o %t 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.2
  done
  [ "$state" = idle ] || up_failed "node not idle after ${timeout} s (sinfo says '${state}')"
  echo "$prog: one-node cluster up in $dir (node $nodename, ports $port-$((port + 1)))" >&2
  echo "export SLURM_CONF=$conf"
}

up_failed() {
  [ $# -eq 0 ] || echo "$prog: $*" >&2
  echo "$prog: up failed; logs follow, then everything started is stopped" >&2
  show_logs
  down
  exit 1
}

wait_for() {
  local what=$1 i
  shift
  for ((i = 0; i < 100; i++)); do
    "$@" && return 0
    sleep 0.1
  done
  echo "$prog: no $what after 10 s" >&2
  return 1
}

case "$cmd" in
  up) up ;;
  down) down ;;
  env)
    [ -f "$conf" ] || die "no cluster configured in $dir ($conf missing)"
    echo "export SLURM_CONF=$conf"
    ;;
  status)
    export SLURM_CONF=$conf
    sinfo
    squeue
    ;;
  *)
    usage >&2
    exit 2
    ;;
esac
