#!/usr/bin/env bash
# Set up (idempotent) and run the main example, the Lin & Ku slope, on 2 MPI ranks.
# Results: out/slope/slope.pvd (open in ParaView) and out/slope/summary.json.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
bash scripts/setup.sh
source scripts/env.sh
mpirun -n "${PMM_RANKS:-2}" python -m pmm examples/slope.toml "$@"
