# Source this file to run pmm from the project's venv: sets the PETSc and MPI variables that
# Debian's petsc4py and OpenMPI need, and puts the venv first on PATH.
_pmm_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ -z "${PETSC_DIR:-}" ] && [ ! -e /usr/lib/petsc ]; then
  for _d in /usr/lib/petscdir/petsc3.*/x86_64-linux-gnu-real /usr/lib/petscdir/petsc3.*/*-real; do
    if [ -d "$_d" ]; then export PETSC_DIR="$_d"; break; fi
  done
fi
if [ "$(id -u)" = 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
# A laptop or CI box may have fewer cores than ranks asked for.
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
export OMPI_MCA_btl_vader_single_copy_mechanism=${OMPI_MCA_btl_vader_single_copy_mechanism:-none}
if [ -d "${PMM_VENV:-$_pmm_root/.venv}/bin" ]; then
  export PATH="${PMM_VENV:-$_pmm_root/.venv}/bin:$PATH"
fi
unset _pmm_root _d
