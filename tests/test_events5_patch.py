"""A growth event's patch with fewer passes and collectives: the rows near the covers found
again whose columns shift unevenly are moved with their columns renumbered (not summed again),
the ranks exchange rows only when some change rank (decided alike on every rank), and the
rigid-body modes for GAMG are made in numpy from four moments per rank (equal to PETSc's
MatNullSpaceCreateRigidBody). Also run on two ranks by tests/mpi/test_events5_patch_mpi.py."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_parallel_events as tpe  # noqa: E402

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.parallel.patch import _rows_change_rank  # noqa: E402
from pmm.parallel.petsc import combined_moments, rigid_modes, rigid_moments  # noqa: E402
from pmm.static_assembly import assemble_static, reassemble_static  # noqa: E402


def petsc_rigid_modes(xy: np.ndarray) -> np.ndarray:
    """PETSc's own rigid-body modes at positions xy (one rank), (2 n, 3)."""
    n = 2 * len(xy)
    A = PETSc.Mat().createAIJ((n, n), nnz=1, comm=PETSc.COMM_SELF)
    A.setUp()
    A.assemble()
    coords = A.createVecLeft()
    coords.setBlockSize(2)
    coords.setArray(xy.ravel())
    space = PETSc.NullSpace().createRigidBody(coords)
    out = np.stack([v.getArray().copy() for v in space.getVecs()], axis=1)
    for obj in (space, coords, A):
        obj.destroy()
    return out


def test_rigid_modes_equal_petscs_far_from_the_origin():
    xy = np.random.default_rng(3).random((500, 2)) * [40.0, 25.0] + [3e3, -1e3]
    ours = rigid_modes(xy)
    assert np.abs(ours - petsc_rigid_modes(xy)).max() < 1e-12
    assert np.abs(ours.T @ ours - np.eye(3)).max() < 1e-11


def test_the_ranks_moments_combine_to_the_whole_ones():
    xy = np.random.default_rng(4).random((301, 2)) * 9.0 + 100.0
    parts = [rigid_moments(xy[:120]), rigid_moments(xy[120:120]), rigid_moments(xy[120:])]
    whole = rigid_moments(xy)
    assert np.allclose(combined_moments(parts), whole, rtol=1e-12, atol=0)
    # each rank's rows of the modes from the combined moments are the whole's rows
    full = rigid_modes(xy)
    part = rigid_modes(xy[120:], parts)
    assert part.shape == (2 * 181, 3)
    assert np.abs(part - full[240:]).max() < 1e-14


def test_rows_change_rank_only_when_a_kept_cover_leaves_its_range():
    # 10 covers, 3 and 4 found again as 3 new ones (11 covers): 0..2 -> 0..2, 5..9 -> 6..10
    o2n = np.array([0, 1, 2, -1, -1, 5 + 1, 7, 8, 9, 10])
    old = np.array([0, 5, 10])
    assert not _rows_change_rank(o2n, old, np.array([0, 6, 11]))    # the new 3..5 anywhere
    assert not _rows_change_rank(o2n, old, np.array([0, 5, 11]))
    assert _rows_change_rank(o2n, old, np.array([0, 7, 11]))        # old 5 (new 6) goes down
    assert _rows_change_rank(o2n, old, np.array([0, 2, 11]))        # old 2 goes up
    # a range whose covers are all gone tells nothing
    o2n = np.array([0, 1, -1, -1, 2, 3])
    assert not _rows_change_rank(o2n, np.array([0, 2, 4, 6]), np.array([0, 2, 2, 4]))


def rows_built_again(assembly) -> int:
    """Owned rows (covers) of a patched system that were not moved from the previous one."""
    rows = assembly.dist.rows
    return rows.hi - rows.lo - sum(b - a for a, b, _, _ in rows.moved)


def test_an_event_builds_again_only_the_rows_it_changes():
    """The plate's events on one rank: the patched system equals a full assembly, and the rows
    built again are about those of the re-found covers' stars, far fewer than the covers
    within the band (the widest element) of the covers found again, whose columns shift
    unevenly and are moved renumbered."""
    comm = PETSc.COMM_SELF
    problem = tpe.pulled_plate()
    disc = discretize(problem)
    system = assemble_static(problem, disc, comm)
    try:
        for to in tpe.PLATE_PATH:
            problem, seg = tpe.grown(problem, to)
            disc, _ = rediscretize(problem, disc, [seg])
            change = disc.event.covers
            patched = reassemble_static(problem, disc, system, comm, in_place=True)
            system.destroy()
            system = patched
            assert system.timings["reused"]
            full = assemble_static(problem, disc, comm)
            dm, df = tpe.differences(system, full, disc.covers.n)
            full.destroy()
            assert dm < 1e-13 and df < 1e-13
            n_changed = len(np.unique(disc.covers.piece_covers[change.star]))
            band = system.dist.rows.band
            assert rows_built_again(system) <= n_changed + len(disc.ghost) * 6
            assert rows_built_again(system) < band     # the band around the event: moved
    finally:
        system.destroy()
