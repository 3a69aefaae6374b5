"""Run with mpirun -n 2: on the windows path too a contact solve has only its own bulk system
and no earlier solution alive beside it, on every rank (tests/test_mem8_release.py). (The
numbers do not change: the 2-rank answers against one rank's are
tests/mpi/test_dist_cracks_mpi.py.)"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_mem8_release import check, run_column  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


@two_ranks
def test_one_system_and_no_old_solution_on_every_rank(monkeypatch):
    tmp = Path(MPI.bcast(tempfile.mkdtemp(prefix="pmm-mem8-") if MPI.rank == 0 else None))
    try:
        seen, summary = run_column(tmp, monkeypatch)
    finally:
        MPI.barrier()
        if MPI.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    assert summary["geometry"] == "windows"
    check(seen, summary)
    assert len({len(s) for s in MPI.allgather(seen)}) == 1
