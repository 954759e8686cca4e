#!/usr/bin/env bash
# A single-node Slurm cluster on this machine for the test suite: munged, slurmctld and
# slurmd with a private key, configuration, state and logs in DIR, one node with 2 CPUs,
# one partition `sphlab`.
#
#   tests/slurm/cluster.sh start DIR   start the daemons; prints `export SLURM_CONF=...`
#   tests/slurm/cluster.sh stop DIR    stop the daemons started in DIR (by their pid files)
#
# Needs Debian's slurm-wlm and munge (tests/slurm/install.sh) and root or passwordless sudo
# for the daemons (slurmd starts jobs as their users); jobs and clients run as the caller.
# The ports (default 16817/16818) can be moved with SPHLAB_SLURM_PORT (the controller's;
# slurmd takes the next one).
set -euo pipefail
command=${1:?usage: cluster.sh start|stop DIR}
dir=${2:?usage: cluster.sh start|stop DIR}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
conf=$dir/slurm.conf
sudo=
if [[ $(id -u) != 0 ]]; then
    if sudo -n true 2>/dev/null; then
        sudo="sudo -n"
    else
        echo "cluster.sh: the Slurm daemons need root or passwordless sudo" >&2
        exit 3
    fi
fi

stop() {
    local pids=()
    for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
        if [[ -s $pidfile ]]; then
            pids+=("$(cat "$pidfile")")
            $sudo rm -f "$pidfile"
        fi
    done
    for pid in "${pids[@]}"; do $sudo kill "$pid" 2>/dev/null || true; done
    for pid in "${pids[@]}"; do
        for _ in $(seq 100); do $sudo kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    done
    # What the daemons wrote becomes the caller's, so that DIR can be removed.
    [[ -z $sudo ]] || $sudo chown -R "$(id -u):$(id -g)" "$dir"
}

if [[ $command == stop ]]; then
    stop
    exit 0
fi
[[ $command == start ]] || { echo "usage: cluster.sh start|stop DIR" >&2; exit 2; }

for tool in munged mungekey slurmctld slurmd sinfo sbatch; do
    command -v "$tool" >/dev/null || { echo "cluster.sh: $tool not found (tests/slurm/install.sh)" >&2; exit 3; }
done
host=$(hostname -s)
port=${SPHLAB_SLURM_PORT:-16817}
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
# Clients (sbatch, as the caller) reach munged through its socket in this folder.
chmod 755 "$dir/munge"
[[ -s $dir/munge/munge.key ]] || $sudo mungekey --create --keyfile="$dir/munge/munge.key"
$sudo chmod 600 "$dir/munge/munge.key"
cat >"$conf" <<CONF
# Written by tests/slurm/cluster.sh: one node ($host, 2 CPUs), state and logs in $dir.
ClusterName=sphlab-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
SlurmdParameters=config_overrides
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=sphlab Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

$sudo munged --force --socket="$dir/munge/munge.sock" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed"
$sudo slurmctld -f "$conf"
$sudo slurmd -f "$conf" -N "$host"
export SLURM_CONF=$conf
for _ in $(seq 100); do
    if [[ $(sinfo -h -o %t 2>/dev/null) == idle ]]; then
        echo "export SLURM_CONF=$conf"
        exit 0
    fi
    sleep 0.2
done
echo "cluster.sh: the node did not become idle in 20 s; logs in $dir/log:" >&2
tail -n 20 "$dir/log/"*.log >&2 || true
stop
exit 1
