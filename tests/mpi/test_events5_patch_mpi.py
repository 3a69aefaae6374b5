"""Run with mpirun -n 2: on the geometry shared over the ranks an event's patch exchanges no
rows (no cover changes rank: one collective, the failure agreement), builds again only the
rows it changes and those with off-diagonal entries, and equals a full assembly and the one-rank
system row for row; a failure on one rank still ends both; the rigid-body modes made from the
ranks' moments equal PETSc's MatNullSpaceCreateRigidBody on the same matrix."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_parallel_events as tpe  # noqa: E402
from test_events5_patch import rows_built_again  # noqa: E402

import pmm.parallel.patch as patch  # noqa: E402
from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.parallel.patch import owned_rows  # noqa: E402
from pmm.static_assembly import assemble_static, owned_cover_xy, reassemble_static  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
COMM = PETSc.COMM_WORLD
MPI = COMM.tompi4py()


def serial_rows(problem, lo: int, hi: int):
    """Rows lo..hi (covers) of the one-rank system of the whole geometry, global columns."""
    disc = discretize(problem)
    one = assemble_static(problem, disc, PETSc.COMM_SELF)
    try:
        rows = owned_rows(one.A, one.b, 0)
        return rows.csr(disc.covers.n)[2 * lo:2 * hi], rows.rhs[2 * lo:2 * hi]
    finally:
        one.destroy()


@two_ranks
def test_windowed_events_exchange_no_rows_and_equal_one_rank(monkeypatch):
    said = []
    real = patch._rows_change_rank

    def spy(*args):
        said.append(real(*args))
        return said[-1]

    monkeypatch.setattr(patch, "_rows_change_rank", spy)
    problem = tpe.pulled_plate()
    disc = discretize(problem, MPI)
    system = assemble_static(problem, disc, COMM)
    try:
        for to in tpe.PLATE_PATH:
            problem, seg = tpe.grown(problem, to)
            disc, _ = rediscretize(problem, disc, [seg], in_place=True)
            patched = reassemble_static(problem, disc, system, COMM, in_place=True)
            system.destroy()
            system = patched
            assert system.timings["reused"]
            full = assemble_static(problem, disc, COMM)
            dm, df = tpe.differences(system, full, disc.covers.n)
            full.destroy()
            assert dm < 1e-13 and df < 1e-13
            # the same rows as one rank's system (the cover numbering is the serial one)
            rows = owned_rows(system.A, system.b, 0)
            K1, f1 = serial_rows(problem, rows.lo, rows.hi)
            scale = np.abs(K1.data).max()
            assert np.abs((rows.csr(disc.covers.n) - K1).data).max(initial=0) < 1e-13 * scale
            assert np.abs(rows.rhs - f1).max() < 1e-13 * np.abs(f1).max(initial=1.0)
            # built again: the changed covers' rows and one grid row at the range's end
            band = system.dist.rows.band
            assert rows_built_again(system) < 2 * band
    finally:
        system.destroy()
    assert said and not any(said)
    assert MPI.allgather(len(said)) == [len(said)] * MPI.size


@two_ranks
@pytest.mark.parametrize("step", ["_departures", "_patched"])
def test_a_failure_on_one_rank_without_an_exchange_fails_on_both(monkeypatch, step):
    real = getattr(patch, step)

    def failing(*args, **kwargs):
        if COMM.rank == COMM.size - 1:
            raise patch.PatchError("a row is neither moved nor built again")
        return real(*args, **kwargs)

    monkeypatch.setattr(patch, step, failing)
    problem = tpe.pulled_plate()
    disc = discretize(problem, MPI)
    bulk = assemble_static(problem, disc, COMM)
    problem, seg = tpe.grown(problem, tpe.PLATE_PATH[0])
    disc, _ = rediscretize(problem, disc, [seg])
    try:
        with pytest.raises(patch.PatchError) as err:
            reassemble_static(problem, disc, bulk, COMM)
    finally:
        bulk.destroy()
    assert f"(rank {COMM.size - 1} of {COMM.size})" in str(err.value)


@two_ranks
def test_the_rigid_modes_equal_petscs_on_two_ranks():
    problem = tpe.pulled_plate()
    disc = discretize(problem, MPI)
    system = assemble_static(problem, disc, COMM)
    try:
        ours = np.stack([v.getArray().copy()
                         for v in system.A.getNearNullSpace().getVecs()], axis=1)
        coords = system.A.createVecLeft()
        coords.setBlockSize(2)
        coords.setArray(owned_cover_xy(disc, system.layout).ravel())
        space = PETSc.NullSpace().createRigidBody(coords)
        theirs = np.stack([v.getArray().copy() for v in space.getVecs()], axis=1)
        space.destroy()
        coords.destroy()
    finally:
        system.destroy()
    assert ours.shape == theirs.shape and len(ours) > 0
    assert MPI.allreduce(float(np.abs(ours - theirs).max()), op=max_op()) < 1e-12


def max_op():
    from mpi4py import MPI as _MPI
    return _MPI.MAX
