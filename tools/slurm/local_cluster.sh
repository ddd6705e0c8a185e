#!/usr/bin/env bash
# A one-node Slurm 22.05 cluster on this machine (Debian 12's slurmctld, slurmd and munge; as root),
# for trying tools/slurm/pvsim_sweep.sbatch and for its test (tests/slurm/slurm_sweep_test.sh).
#   local_cluster.sh start STATE_DIR   generates STATE_DIR/slurm.conf (this host as controller and only
#                                      node, all its cores, 90 % of its memory), starts munged (unless one
#                                      runs), slurmctld and slurmd, and waits until the node is idle
#   local_cluster.sh stop STATE_DIR    cancels the cluster's jobs and stops the daemons it started
# Slurm's clients need the configuration: export SLURM_CONF=STATE_DIR/slurm.conf.
# Only this machine is involved: the daemons listen on loopback ports (SlurmctldPort, SlurmdPort).
set -euo pipefail
step=${1:-}
state=${2:-}
[[ ($step == start || $step == stop) && -n $state ]] ||
  { echo "usage: local_cluster.sh start|stop STATE_DIR" >&2; exit 2; }
mkdir -p "$state"
state=$(cd "$state" && pwd)
export SLURM_CONF=$state/slurm.conf

stop_pid_file() {  # stops the daemon whose pid file is $1, if it still runs
  local pid_file=$1 pid
  [[ -f $pid_file ]] || return 0
  pid=$(cat "$pid_file")
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -f "$pid_file"
}

if [[ $step == stop ]]; then
  if [[ -f $SLURM_CONF ]]; then scancel --user=root 2>/dev/null || true; fi
  stop_pid_file "$state/slurmd.pid"
  stop_pid_file "$state/slurmctld.pid"
  stop_pid_file "$state/munged.pid"
  echo "local_cluster: stopped"
  exit 0
fi

[[ $(id -u) -eq 0 ]] || { echo "local_cluster: run as root (slurmd starts jobs as their user)" >&2; exit 2; }
for tool in slurmctld slurmd munged sbatch; do
  command -v "$tool" >/dev/null ||
    { echo "local_cluster: $tool not found; bash tools/setup.sh --extended installs Slurm" >&2; exit 2; }
done

# munge: the key Debian's package generated, or one made here; a munged already running is used.
if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
  if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --force 2>/dev/null ||
      { dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; }
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
  fi
  mkdir -p /run/munge
  chown munge:munge /run/munge 2>/dev/null || true
  # munged runs as munge, so its pid file goes where munge may write; stop reads the copy in STATE_DIR.
  runuser -u munge -- munged --pid-file=/run/munge/pvsim-local.pid 2>"$state/munged.log" ||
    munged --force --pid-file=/run/munge/pvsim-local.pid
  for _ in $(seq 50); do munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  cp /run/munge/pvsim-local.pid "$state/munged.pid"
fi

host=$(hostname -s)
cpus=$(nproc)
memory_mb=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
mkdir -p "$state/ctld" "$state/spool"
# No cgroups (they may be unavailable in a container): processes tracked by their parents, no task
# binding, no accounting; job records kept an hour so that a task's exit code can be read back.
cat >"$SLURM_CONF" <<CONF
ClusterName=pvsim-local
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MinJobAge=3600
ReturnToService=2
SchedulerType=sched/backfill
NodeName=$host CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

stop_pid_file "$state/slurmd.pid"
stop_pid_file "$state/slurmctld.pid"
slurmctld -i -f "$SLURM_CONF"   # -i: no state from an earlier start (jobs, node states)
slurmd -f "$SLURM_CONF"
for _ in $(seq 300); do
  if sinfo -h -n "$host" -o '%T' 2>/dev/null | grep -qx idle; then
    echo "local_cluster: $host idle ($cpus CPUs, $memory_mb MB); export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.2
done
echo "local_cluster: the node did not come up; logs in $state/slurmctld.log and $state/slurmd.log" >&2
sinfo -N -l >&2 || true
exit 1
