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
mpirun -n 2 python -m pytest -q --color=no -p no:cacheprovider tests/mpi "$@"
