"""Run with mpirun -n 2: the whole solution on every rank and the values at a rank's owned
and ghost covers cost about their own arrays on each rank, and are right
(tests/test_mem10_gather.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_mem10_gather import check_gather, check_local_values, needs_proc  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")


@two_ranks
@needs_proc
def test_the_whole_solution_costs_one_array_on_every_rank():
    check_gather()


@two_ranks
@needs_proc
def test_the_cover_values_cost_one_array_on_every_rank():
    check_local_values()
