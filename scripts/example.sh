#!/usr/bin/env bash
# Set up (idempotent) and run the main example, the Lin & Ku slope, on 2 MPI ranks, then draw it.
# Results: out/slope/slope.pvd (open in ParaView), out/slope/summary.json, out/slope/images/*.png.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
PMM_EXTRAS=${PMM_EXTRAS:-test,draw} bash scripts/setup.sh
source scripts/env.sh
mpirun -n "${PMM_RANKS:-2}" python -m pmm examples/slope.toml "$@"
python -m pmm.render out/slope
