"""Run with mpirun -n 2: with contact (the pieces along the crack faces from afar on every
rank), the windowed re-cut (pmm.parallel.recut.recut_shared_contact) equals the one that
builds what the ranks share again from the windows, field by field, over events: a crack on
the ranks' boundary, one away from a rank, one that cuts the plate apart, and a block pressed
on a cracked base (two bodies)."""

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

from pmm.discretize import _distributed_again_full, discretize, rediscretize  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


def grow_both(problem, path):
    """Each event by both re-cuts from the same contact discretization, checked equal (the
    pieces from afar too); returns the discretizations after each event."""
    disc, out = discretize(problem, MPI, contact=True), []
    for to in path:
        problem, seg = tpe.grown(problem, to)
        quick, q_stats = rediscretize(problem, disc, [seg])
        full, f_stats = _distributed_again_full(problem, disc, [np.asarray(seg, float)])
        assert q_stats == f_stats
        check_equal(quick, full)
        assert quick.split.contact and full.split.contact
        # the window the next event re-cuts is the same
        for a, b in zip(quick.split.window_table(), full.split.window_table()):
            for key in ("tri", "nodes", "area", "piece_covers", "node"):
                if hasattr(a, key):
                    assert np.array_equal(getattr(a, key), getattr(b, key)), key
        assert quick.n_parts() == discretize(problem).n_parts()
        disc = quick
        out.append(disc)
    return out


def held_from_afar(disc) -> int:
    """Pieces of the rank's table from outside its window's run, over the ranks."""
    rest = disc.split.rest
    return MPI.allreduce(0 if rest is None else len(disc.pieces) - rest.n)


@two_ranks
def test_contact_recut_equals_the_rebuilt_windows_on_the_ranks_boundary():
    problem = tpe.pulled_plate()
    discs = grow_both(*tpe.on_ranks_boundary(problem, discretize(problem, MPI, contact=True)))
    # pieces from afar after the second and third events (after the first: none, 0, 5, 12)
    assert all(held_from_afar(d) > 0 for d in discs[1:])


@two_ranks
def test_contact_recut_equals_the_rebuilt_windows_with_a_rank_away_from_the_event():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=problem.cracks[0].points + [0.0, 3.0])
    discs = grow_both(replace(problem, cracks=[crack]),
                      [(x, y + 3.0) for x, y in tpe.PLATE_PATH])
    assert MPI.allreduce(int(all(len(d.event.covers.star) == 0 for d in discs))) == 1
    assert held_from_afar(discs[-1]) > 0


@two_ranks
def test_contact_recut_equals_the_rebuilt_windows_when_the_crack_cuts_through():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=np.array([[-4.5, 0.03], [1.0, 0.08]]))
    discs = grow_both(replace(problem, cracks=[crack]), [(2.5, 0.1), (4.5, 0.13)])
    assert [d.n_parts() for d in discs] == [1, 2]


@two_ranks
def test_contact_recut_equals_the_rebuilt_windows_between_two_bodies():
    discs = grow_both(tpe.pressed_block(), tpe.BLOCK_PATH)
    assert held_from_afar(discs[-1]) > 0
