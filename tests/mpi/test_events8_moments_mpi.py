"""Run with mpirun -n 2: a growth event's rigid-body moments travel with the patch's failure
agreement (every rank's, in rank order), the modes are made from them and equal PETSc's
MatNullSpaceCreateRigidBody over the ranks; a failure in the moments on one rank ends both."""

from __future__ import annotations

import sys
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_events8_moments as t8  # noqa: E402
import test_parallel_events as tpe  # noqa: E402

import pmm.parallel.patch as patch  # noqa: E402
import pmm.static_assembly as static_assembly  # noqa: E402
from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.static_assembly import assemble_static, reassemble_static  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
COMM = PETSc.COMM_WORLD


@two_ranks
def test_event_modes_come_from_the_patchs_moments_on_two_ranks(monkeypatch):
    assert t8.check_event_moments(COMM, COMM.tompi4py(), monkeypatch) == len(tpe.PLATE_PATH)


@two_ranks
def test_moments_failing_on_one_rank_fail_on_both(monkeypatch):
    real = static_assembly.rigid_moments

    def failing(xy, rotation=None):
        if COMM.rank == COMM.size - 1:
            raise ValueError("no positions")
        return real(xy, rotation)

    monkeypatch.setattr(static_assembly, "rigid_moments", failing)
    problem = tpe.pulled_plate()
    mpi = COMM.tompi4py()
    disc = discretize(problem, mpi)
    bulk = assemble_static(problem, disc, COMM)
    problem, seg = tpe.grown(problem, tpe.PLATE_PATH[0])
    disc, _ = rediscretize(problem, disc, [seg])
    try:
        with pytest.raises(patch.PatchError) as err:
            reassemble_static(problem, disc, bulk, COMM)
    finally:
        bulk.destroy()
    assert f"(rank {COMM.size - 1} of {COMM.size})" in str(err.value)
