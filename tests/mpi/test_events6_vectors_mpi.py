"""Run with mpirun -n 2: the vectors of a patched system on the geometry shared over the ranks
(made with one collective) are laid out like the matrix's rows, the rigid-body modes equal
PETSc's MatNullSpaceCreateRigidBody on the same layout and are orthonormal over the ranks, and
the right-hand side is a copy of the patched rows' own and equals a full assembly's."""

from __future__ import annotations

import sys
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_events6_vectors as t6  # noqa: E402
import test_parallel_events as tpe  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")


@two_ranks
def test_patched_systems_vectors_on_two_ranks():
    comm = PETSc.COMM_WORLD
    assert t6.check_event_vectors(comm, comm.tompi4py()) == len(tpe.PLATE_PATH)
