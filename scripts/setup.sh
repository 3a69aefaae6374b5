#!/usr/bin/env bash
# Install everything pmm needs on a fresh Debian 12 / Ubuntu machine, idempotently:
#   1. Debian's PETSc (petsc4py) and OpenMPI (mpi4py) packages,
#   2. a virtual environment in .venv that sees those system packages,
#   3. pmm in editable mode with its test extras (PMM_EXTRAS=test,bench,draw to change).
# Usage: bash scripts/setup.sh        (then: source scripts/env.sh)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
extras=${PMM_EXTRAS:-test}
venv=${PMM_VENV:-$here/.venv}

need_apt=0
for pkg in python3-petsc4py python3-mpi4py python3-venv python3-dev openmpi-bin; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt=1
done
if [ "$need_apt" = 1 ]; then
  sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
  echo "setup: installing PETSc and MPI from the system packages"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    python3-petsc4py python3-mpi4py python3-venv python3-dev python3-pip openmpi-bin \
    libopenmpi-dev >/dev/null
fi

# shellcheck source=env.sh
source "$here/scripts/env.sh"

if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv"
  /usr/bin/python3 -m venv --system-site-packages "$venv"
fi
# The venv finds Debian's petsc4py without scripts/env.sh: a .pth sets PETSC_DIR at start-up
# when it is unset and Debian's PETSc directory exists (python and mpirun ... python alike),
# and a PATH when there is none at all (OpenMPI's singleton start looks for its daemon there).
site=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
cat > "$site/pmm_petsc_dir.pth" <<'PTH'
import os, glob; os.environ.setdefault("PATH", os.defpath); os.environ.get("PETSC_DIR") or os.path.exists("/usr/lib/petsc") or [os.environ.setdefault("PETSC_DIR", d) for d in sorted(glob.glob("/usr/lib/petscdir/petsc3.*/x86_64-linux-gnu-real") + glob.glob("/usr/lib/petscdir/petsc3.*/*-real"))[:1]]
PTH
"$venv/bin/python" -m pip install -q --upgrade pip >/dev/null
echo "setup: installing pmm[$extras]"
"$venv/bin/python" -m pip install -q -e ".[$extras]"
case ",$extras," in *,draw,*) "$venv/bin/python" -c "import pyvista; print('setup: pyvista', pyvista.__version__)" ;; esac
"$venv/bin/python" -c "import petsc4py, mpi4py, shapely, numpy; from petsc4py import PETSc; print('setup: ok, PETSc', '.'.join(map(str, PETSc.Sys.getVersion())), 'numpy', numpy.__version__, 'shapely', shapely.__version__)"
