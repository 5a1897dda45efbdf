#!/usr/bin/env bash
# Sets up a one-node Slurm cluster on this machine, for trying the worker job array
# (deploy/slurm/granular-workers.sbatch) and for its opt-in test (tests/slurm/), from Debian 12's
# packages: munge and slurm-wlm (installed with apt if missing), a munge key, a slurm.conf and a
# cgroup.conf for one node named after `hostname -s` with this machine's CPUs and memory, and
# munged, slurmctld and slurmd started directly (no systemd needed). Run as root. Running it again
# keeps what is there and starts only what is not running; it restarts the daemons only when the
# configuration it writes has changed.
#
#   bash deploy/slurm/setup-local-cluster.sh          # set up (or check) and start
#   bash deploy/slurm/setup-local-cluster.sh --stop   # cancel this cluster's jobs, stop the daemons
#
# Not a production setup: no accounting, no cgroups (processes are tracked by their parent ids,
# resources are not enforced), the daemons run as root. docs/service.md ("Scaling past one
# machine: Slurm") says what a real cluster needs.
set -euo pipefail

say() { echo "setup-local-cluster: $*"; }
die() { echo "setup-local-cluster: $*" >&2; exit 1; }

mode=start
case "${1:-}" in
  "") ;;
  --stop) mode=stop ;;
  -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
  *) die "unknown argument '$1' (use --stop, or nothing)" ;;
esac
[ "$(id -u)" -eq 0 ] || die "run as root (it installs packages and starts system daemons)"

conf_dir=/etc/slurm
state_dir=/var/lib/slurm/slurmctld
spool_dir=/var/lib/slurm/slurmd
log_dir=/var/log/slurm
ctld_pid=/run/slurmctld.pid
slurmd_pid=/run/slurmd.pid
munge_pid=/run/munge/munged.pid

# A daemon is running when its pid file names a live process of that program (a stale pid file
# after a reboot or kill -9 may name some other process).
running() {
  local pidfile=$1 name=$2 pid
  [ -s "$pidfile" ] || return 1
  pid=$(cat "$pidfile")
  [ -n "$pid" ] && [ -r "/proc/$pid/comm" ] && [ "$(cat "/proc/$pid/comm")" = "$name" ]
}

# Sends SIGTERM and waits up to 30 s for the process to go; SIGKILL after that.
stop_daemon() {
  local pidfile=$1 name=$2 pid
  if ! running "$pidfile" "$name"; then
    say "$name is not running"
    return 0
  fi
  pid=$(cat "$pidfile")
  kill -TERM "$pid"
  for _ in $(seq 300); do
    [ -e "/proc/$pid" ] || break
    sleep 0.1
  done
  if [ -e "/proc/$pid" ]; then
    say "$name ($pid) still there after 30 s: SIGKILL"
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$pidfile"
  say "stopped $name ($pid)"
}

if [ "$mode" = stop ]; then
  # Jobs left behind would keep their workers running without a slurmd to end them: cancel them
  # while the controller still answers, and give their steps Slurm's kill wait to finish.
  if command -v squeue >/dev/null && running "$ctld_pid" slurmctld; then
    jobs=$(timeout 15 squeue -h -o %A 2>/dev/null || true)
    if [ -n "$jobs" ]; then
      say "cancelling jobs: $(echo "$jobs" | tr '\n' ' ')"
      # shellcheck disable=SC2086  # one argument per job id
      scancel $jobs || true
      for _ in $(seq 60); do
        [ -z "$(timeout 15 squeue -h -o %A 2>/dev/null || true)" ] && break
        sleep 1
      done
    fi
  fi
  stop_daemon "$slurmd_pid" slurmd
  stop_daemon "$ctld_pid" slurmctld
  stop_daemon "$munge_pid" munged
  exit 0
fi

# Packages. apt's postinst scripts try to start the services through systemd, which is not
# running here: that fails harmlessly (policy-rc.d would hide it, but this script starts the
# daemons itself below anyway).
missing=()
for pkg in munge slurm-wlm; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ "${#missing[@]}" -gt 0 ]; then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  say "packages munge and slurm-wlm already installed ($(dpkg-query -W -f='${Version}' slurm-wlm))"
fi

# The munge key: every node of a cluster shares it; here there is one node, so a fresh random key
# is enough. Kept when there is one, so a second run does not invalidate running daemons.
key=/etc/munge/munge.key
if [ -s "$key" ]; then
  say "munge key $key already there"
else
  install -d -o munge -g munge -m 0700 /etc/munge
  # Created unreadable to others: under the default umask it would be world-readable until the
  # chmod below.
  (umask 077 && dd if=/dev/urandom of="$key" bs=1024 count=1 status=none)
  say "made a munge key in $key"
fi
chown munge:munge "$key"
chmod 0400 "$key"
install -d -o munge -g munge -m 0755 /run/munge
install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge

# The node as slurmd sees it (sockets, cores, threads, memory), so the configuration matches the
# hardware and the node is not drained for claiming more than it has. The memory is rounded down
# a little: the kernel reports slightly different totals from one boot to the next.
host=$(hostname -s)
hw=$(slurmd -C | head -1)
cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$hw")
memory=$(sed -n 's/.* RealMemory=\([0-9]*\).*/\1/p' <<<"$hw")
if [ -z "$cpus" ] || [ -z "$memory" ]; then
  die "cannot read this node's CPUs and memory from 'slurmd -C': $hw"
fi
memory=$((memory * 95 / 100))
topology=$(grep -o 'Boards=[0-9]* SocketsPerBoard=[0-9]* CoresPerSocket=[0-9]* ThreadsPerCore=[0-9]*' <<<"$hw" || true)

install -d -m 0755 "$conf_dir" "$log_dir" /var/lib/slurm
install -d -m 0700 "$state_dir"
install -d -m 0755 "$spool_dir"

new_conf=$(mktemp)
new_cgroup=$(mktemp)
trap 'rm -f "$new_conf" "$new_cgroup"' EXIT
cat >"$new_conf" <<EOF
# Written by deploy/slurm/setup-local-cluster.sh: a one-node cluster for trying granular's
# worker job array. Running the script again rewrites this file.
ClusterName=granular-local
SlurmctldHost=$host(127.0.0.1)
# The daemons run as root, started directly (no systemd here).
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$state_dir
SlurmdSpoolDir=$spool_dir
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$log_dir/slurmctld.log
SlurmdLogFile=$log_dir/slurmd.log
# No cgroups: processes are tracked by their parent process ids, tasks are not confined.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
# CPUs are the consumable resource: several one-CPU jobs (one worker each) share the node.
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# A node that was down (the daemons stopped) comes back by itself when slurmd registers.
ReturnToService=2
# SIGTERM at scancel or the time limit, SIGKILL this many seconds later: the time a worker has to
# checkpoint its runs and hand them back (Slurm's default).
KillWait=30
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus $topology RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
cat >"$new_cgroup" <<EOF
# Written by deploy/slurm/setup-local-cluster.sh. Nothing here uses cgroups (slurm.conf:
# proctrack/linuxproc, task/none); slurmd reads this file at start all the same.
CgroupPlugin=autodetect
ConstrainCores=no
ConstrainRAMSpace=no
ConstrainDevices=no
EOF

changed=no
for pair in "$new_conf:$conf_dir/slurm.conf" "$new_cgroup:$conf_dir/cgroup.conf"; do
  src=${pair%%:*}
  dst=${pair#*:}
  if [ -f "$dst" ] && cmp -s "$src" "$dst"; then
    say "$dst unchanged"
  else
    install -m 0644 "$src" "$dst"
    changed=yes
    say "wrote $dst"
  fi
done
say "node $host: $cpus CPU(s), $memory MB"

if [ "$changed" = yes ]; then
  # Daemons running on an older configuration would disagree with it: restart them.
  for d in "$slurmd_pid:slurmd" "$ctld_pid:slurmctld"; do
    running "${d%%:*}" "${d#*:}" && stop_daemon "${d%%:*}" "${d#*:}"
  done
fi

# munged as the munge user, which owns the key (munged refuses a key that others can read).
if running "$munge_pid" munged; then
  say "munged already running ($(cat "$munge_pid"))"
else
  runuser -u munge -- /usr/sbin/munged --pid-file="$munge_pid"
  say "started munged ($(cat "$munge_pid"))"
fi
munge -n | unmunge >/dev/null || die "munge does not work: see /var/log/munge/munged.log"

if running "$ctld_pid" slurmctld; then
  say "slurmctld already running ($(cat "$ctld_pid"))"
else
  slurmctld
  for _ in $(seq 100); do running "$ctld_pid" slurmctld && break; sleep 0.1; done
  running "$ctld_pid" slurmctld || die "slurmctld did not start: see $log_dir/slurmctld.log"
  say "started slurmctld ($(cat "$ctld_pid"), log $log_dir/slurmctld.log)"
fi

if running "$slurmd_pid" slurmd; then
  say "slurmd already running ($(cat "$slurmd_pid"))"
else
  slurmd
  for _ in $(seq 100); do running "$slurmd_pid" slurmd && break; sleep 0.1; done
  running "$slurmd_pid" slurmd || die "slurmd did not start: see $log_dir/slurmd.log"
  say "started slurmd ($(cat "$slurmd_pid"), log $log_dir/slurmd.log)"
fi

# Whether a node state of sinfo's %T can take a job. A flag after the state that says the node
# is not responding (*), powered off (~), powering up (#) or powering down (%) means it cannot:
# "idle*" is a node whose slurmd is gone.
usable_state() {
  case "$1" in
    *'*'* | *'~'* | *'#'* | *'%'*) return 1 ;;
    idle* | mixed* | allocated* | completing*) return 0 ;;
  esac
  return 1
}

# The node registers with the controller within a few seconds. One left drained or down from an
# earlier configuration (say, more memory than it has now) is resumed once.
state=""
resumed=no
for _ in $(seq 60); do
  state=$(timeout 15 sinfo -h -n "$host" -o %T 2>/dev/null | head -1 || true)
  usable_state "$state" && break
  case "$state" in
    drain*|down*)
      if [ "$resumed" = no ]; then
        say "node $host is $state: resuming it"
        scontrol update nodename="$host" state=resume || true
        resumed=yes
      fi ;;
  esac
  sleep 1
done
if usable_state "$state"; then
  say "node $host is $state"
else
  die "node $host is '${state:-not answering}' after 60 s: see $log_dir/slurmd.log and $log_dir/slurmctld.log"
fi
sinfo
