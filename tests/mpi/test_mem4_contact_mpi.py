"""Run with mpirun -n 2: the contact terms go into the distributed bulk matrix itself (each
rank's owned rows, some of them sent from the other rank) and come out exactly after each
solve, on every rank; the answer is the one rank's."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_mem4_contact import contact_run  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


@two_ranks
@pytest.mark.parametrize("friction", [40.0, 5.0], ids=["stick", "slip"])
def test_in_place_contact_terms_on_two_ranks(friction, monkeypatch):
    par, before, after, seen, handle = contact_run(PETSc.COMM_WORLD, friction, monkeypatch)
    same = seen and all(h == handle for h in seen) and all(
        a.dtype == b.dtype and np.array_equal(a, b) for a, b in zip(before, after))
    assert all(MPI.allgather(bool(same)))       # on every rank
    ser, *_ = contact_run(PETSc.COMM_SELF, friction, monkeypatch, in_place=False)
    assert np.array_equal(par.state, ser.state) and par.iterations == ser.iterations
    u, v = par.solution.all_cover_u, ser.solution.all_cover_u
    assert np.abs(u - v).max() <= 1e-10 * np.abs(v).max()
