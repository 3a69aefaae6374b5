"""Run with mpirun -n 2: with contact, a rank's table is a copy of its window's run of pieces
with the face pieces from afar around it, and the window's own table is not kept beside it
(pmm.parallel.geometry.WindowRest): only the outer halo strips are. The window table a re-cut
takes is made again from the two, and must be the one a rank without contact keeps, bit for
bit, before and after growth (else the re-cut, the cover numbering and the patched system
would drift from one rank's)."""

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

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.geometry.pieces import strip_of  # noqa: E402
from pmm.parallel.geometry import _PIECE_FIELDS  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


def same_window(kept, remade) -> None:
    """The window table (pieces, local covers) made again equals the kept one exactly."""
    (pa, ca), (pb, cb) = kept, remade
    for key in _PIECE_FIELDS:
        a, b = getattr(pa, key), getattr(pb, key)
        if key == "geoms":
            assert len(a) == len(b)
            assert all((x is None and y is None) or (x is not None and y is not None
                                                     and x.equals_exact(y, 0.0))
                       for x, y in zip(a, b))
        else:
            assert a.dtype == b.dtype and np.array_equal(a, b), key
    assert ca.piece_covers.dtype == cb.piece_covers.dtype
    assert np.array_equal(ca.piece_covers, cb.piece_covers)
    assert np.array_equal(ca.node, cb.node)


def check_rest(plain, contact) -> int:
    """The contact discretization keeps only the rest of its window where it holds pieces from
    afar, and its window table is the plain one's; returns whether it keeps only the rest."""
    split = contact.split
    assert plain.split.rest is None and plain.split.window_pieces is not None
    same_window(plain.split.window_table(), split.window_table())
    if split.rest is None:
        assert len(contact.pieces) == len(plain.pieces)
        return 0
    assert split.window_pieces is None and split.window_covers is None
    rest, win = split.rest, split.win
    assert rest.table is contact.pieces and rest.table_covers is contact.covers.piece_covers
    # the rest is the outer halo strips only: the bulk of the window is held once
    for part, strip in ((rest.below, win.s0), (rest.above, win.s1 - 1)):
        assert np.all(strip_of(contact.grid, part.tri) == strip)
    assert len(rest.below) + len(rest.above) < 0.5 * len(contact.pieces)
    return 1


@two_ranks
def test_window_table_made_again_equals_the_kept_one_through_growth():
    problem = tpe.pressed_block()
    plain, contact = discretize(problem, MPI), discretize(problem, MPI, contact=True)
    rests = check_rest(plain, contact)
    for to in tpe.BLOCK_PATH:
        problem, seg = tpe.grown(problem, to)
        (plain, ps), (contact, cs) = (rediscretize(problem, plain, [seg]),
                                      rediscretize(problem, contact, [seg]))
        assert ps == cs
        rests += check_rest(plain, contact)
        # the windows' covers are numbered alike: the contact table is the plain one's pieces
        # with the ones from afar around them
        run = slice(contact.split.owned_range[0] - plain.split.owned_range[0], None)
        assert np.array_equal(contact.covers.piece_covers[run][:len(plain.pieces)],
                              plain.covers.piece_covers)
    assert MPI.allreduce(rests) > 0          # some rank held pieces from afar
