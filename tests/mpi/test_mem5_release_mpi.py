"""Run with mpirun -n 2: on the windows path too the static stage lets the last solve's
solution go before it solves again (tests/test_mem5_release.py), on every rank. (The numbers
do not change: the 2-rank answers against one rank's are tests/mpi/test_dist_cracks_mpi.py.)"""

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
from test_mem5_release import run_column  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


@two_ranks
def test_last_solution_released_on_every_rank(monkeypatch):
    tmp = Path(MPI.bcast(tempfile.mkdtemp(prefix="pmm-mem5-") if MPI.rank == 0 else None))
    try:
        alive, summary = run_column(tmp, monkeypatch)
    finally:
        MPI.barrier()
        if MPI.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    assert summary["geometry"] == "windows"
    assert MPI.allgather(alive) == [[[], [False]]] * MPI.size
    assert len(summary["events"]) == 1
