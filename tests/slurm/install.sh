#!/usr/bin/env bash
# Installs Debian's slurm-wlm (slurmctld, slurmd, the clients) and munge for the Slurm test
# (tests/suite/slurm.rs), with apt-get as root or through passwordless sudo. Exits 0 when
# they are there; otherwise says why they cannot be installed here and exits 1.
set -uo pipefail
have() {
    for tool in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol; do
        command -v "$tool" >/dev/null || return 1
    done
}
have && exit 0
if ! command -v apt-get >/dev/null; then
    echo "no apt-get on this machine (Debian's slurm-wlm and munge are needed)" >&2
    exit 1
fi
sudo=
if [[ $(id -u) != 0 ]]; then
    if sudo -n true 2>/dev/null; then
        sudo="sudo -n"
    else
        echo "apt-get needs root or passwordless sudo" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >&2 || { echo "apt-get update failed" >&2; exit 1; }
$sudo apt-get install -y -qq --no-install-recommends slurm-wlm munge >&2 ||
    { echo "apt-get install slurm-wlm munge failed" >&2; exit 1; }
have || { echo "slurm-wlm and munge installed, but a tool is missing" >&2; exit 1; }
