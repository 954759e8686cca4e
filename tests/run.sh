#!/usr/bin/env bash
# Installs what the tests need (rerun-sdk 0.36.3, numpy, matplotlib; Slurm and munge for the
# Slurm test, with apt-get) and runs the test suite.
# Extra arguments go to `cargo test` (e.g. a test name filter).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check -r tests/requirements.txt
# The Slurm test starts its own single-node cluster; where Slurm cannot be installed it is
# skipped with this reason (and fails where it could be, but is not).
if ! slurm_log=$(bash tests/slurm/install.sh 2>&1); then
    export SPHLAB_SLURM_SKIP="Slurm cannot be installed here: $(tail -n 3 <<<"$slurm_log")"
    echo "warning: $SPHLAB_SLURM_SKIP" >&2
fi
cargo test --release "$@"
