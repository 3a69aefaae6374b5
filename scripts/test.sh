#!/usr/bin/env bash
# Set up (idempotent) and run the whole test suite: serial, then the MPI tests on 2 ranks.
# Usage: bash scripts/test.sh [extra pytest args]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
PMM_EXTRAS="${PMM_EXTRAS:-test,draw}" bash scripts/setup.sh   # draw: the picture tests
source scripts/env.sh
python -m pytest -q --color=no -p no:cacheprovider tests "$@"
echo "pmm: MPI tests on 2 ranks"
# a test that fails on one rank alone can leave the other waiting in a collective: end the
# run after 20 minutes (it takes under one) rather than let it hang
timeout --kill-after=30 1200 mpirun -n 2 python -m pytest -q --color=no -p no:cacheprovider \
    tests/mpi "$@" || { rc=$?; [ "$rc" -eq 124 ] && echo "pmm: the MPI tests hung (20 min): a rank waits on another"; exit "$rc"; }
