"""Run with mpirun -n 2: the windowed re-cut in place (``rediscretize(..., in_place=True)``:
the old window table, window covers and table covers take the new ones) equals the re-cut into
new arrays field by field, event after event (on the ranks' boundary, away from a rank, and a
crack that cuts the plate apart), writes into the old arrays once they have room, and the
system patched on it equals a full assembly; ``copied`` leaves the original alone."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_parallel_events as tpe  # noqa: E402
from test_events_windows_mpi import check_equal  # noqa: E402

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.parallel.recut import copied  # noqa: E402
from pmm.static_assembly import assemble_static, reassemble_static  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()
TABLE = ("tri", "body", "area", "centroid", "cut", "nodes")


def check_windows(a, b) -> None:
    """The windows' own tables and covers are the same."""
    for key in TABLE:
        assert np.array_equal(getattr(a.split.window_pieces, key),
                              getattr(b.split.window_pieces, key)), key
    assert list(a.split.window_pieces.geoms) == list(b.split.window_pieces.geoms)
    assert np.array_equal(a.split.window_covers.piece_covers, b.split.window_covers.piece_covers)
    assert np.array_equal(a.split.window_covers.node, b.split.window_covers.node)


def grow_in_place(problem, path, with_system: bool = False):
    """Each event into new arrays and in place (the in-place chain taking its own previous
    discretization), checked equal; with ``with_system`` the in-place chain's system patched
    in place and compared with a full assembly. Returns how many events wrote into the old
    arrays, over the ranks (the smallest)."""
    comm = PETSc.COMM_WORLD
    ref = discretize(problem, MPI)
    mine = copied(ref)
    bulk = assemble_static(problem, mine, comm) if with_system else None
    reused = 0
    for to in path:
        problem, seg = tpe.grown(problem, to)
        ref_new, r_stats = rediscretize(problem, ref, [seg])
        base = mine.split.window_pieces.tri.base
        mine_new, m_stats = rediscretize(problem, mine, [seg], in_place=True)
        assert r_stats == m_stats
        check_equal(mine_new, ref_new)
        check_windows(mine_new, ref_new)
        reused += int(base is not None and mine_new.split.window_pieces.tri.base is base
                      and mine_new.covers.piece_covers.base is not None)
        if with_system:
            patched = reassemble_static(problem, mine_new, bulk, comm, in_place=True)
            assert patched.timings["reused"]
            bulk.destroy()
            bulk = patched
            full = assemble_static(problem, ref_new, comm)
            dm, df = tpe.differences(patched, full, ref_new.covers.n)
            full.destroy()
            assert dm < 1e-13 and df < 1e-13
        ref, mine = ref_new, mine_new
    if bulk is not None:
        bulk.destroy()
    return MPI.allreduce(reused, op=min)


@two_ranks
def test_in_place_recut_equals_the_recut_into_new_arrays_on_the_ranks_boundary():
    problem = tpe.pulled_plate()
    problem, path = tpe.on_ranks_boundary(problem, discretize(problem, MPI))
    # the first event makes the arrays with room, the others write into them
    assert grow_in_place(problem, path, with_system=True) == len(path) - 1


@two_ranks
def test_in_place_recut_with_a_rank_away_from_the_event():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=problem.cracks[0].points + [0.0, 3.0])
    path = [(x, y + 3.0) for x, y in tpe.PLATE_PATH]
    assert grow_in_place(replace(problem, cracks=[crack]), path, with_system=True) == 2


@two_ranks
def test_in_place_recut_when_the_crack_cuts_through():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=np.array([[-4.5, 0.03], [1.0, 0.08]]))
    grow_in_place(replace(problem, cracks=[crack]), [(2.5, 0.1), (4.5, 0.13)])


@two_ranks
def test_copied_leaves_the_original_alone():
    problem = tpe.pulled_plate()
    disc, _ = rediscretize(*tpe.grown(problem, tpe.PLATE_PATH[0])[:1],
                           discretize(problem, MPI), [tpe.grown(problem, tpe.PLATE_PATH[0])[1]])
    before = copied(disc)
    grown, seg = tpe.grown(tpe.grown(problem, tpe.PLATE_PATH[0])[0], tpe.PLATE_PATH[1])
    rediscretize(grown, copied(disc), [seg], in_place=True)
    for key in TABLE:
        assert np.array_equal(getattr(disc.pieces, key), getattr(before.pieces, key)), key
    assert np.array_equal(disc.covers.piece_covers, before.covers.piece_covers)
    check_windows(disc, before)


@two_ranks
@pytest.mark.parametrize("contact", [False, True])
def test_the_layout_from_the_owned_run_equals_the_searched_one(contact):
    """On the shared geometry the layout takes the owned pieces' run and searches only its last
    strip for ghosts (``Discretization.owned_run``): the same layout as searching every piece."""
    from pmm.contact.iteration import contact_points, couplings
    from pmm.parallel.layout import build_layout
    from pmm.static_assembly import _ghost_couplings
    problem = tpe.pressed_block() if contact else tpe.pulled_plate()
    disc = discretize(problem, MPI, contact=contact)
    g_owner, g_cov = _ghost_couplings(disc)
    if contact:
        c_owner, c_cov = couplings(contact_points(problem, disc), disc)
        g_owner, g_cov = np.concatenate([g_owner, c_owner]), np.concatenate([g_cov, c_cov])
    args = (disc.covers.piece_covers, disc.covers.n, MPI.rank, MPI.size,
            (g_owner, g_cov) if len(g_owner) else None)
    a = build_layout(*args, bounds=disc.split.bounds)
    b = build_layout(*args, bounds=disc.split.bounds, owned=disc.owned_run())
    for key in ("lo", "hi", "local_covers", "pieces", "piece_covers", "couplings",
                "coupling_covers"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert MPI.allreduce(len(a.local_covers) - a.n_owned, op=max) > 0   # ghosts to find
