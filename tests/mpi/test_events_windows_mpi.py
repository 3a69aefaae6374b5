"""Run with mpirun -n 2: the windowed re-cut that updates what the ranks share
(pmm.parallel.recut) equals the one that builds it again from the windows, field by field, over
events on the ranks' boundary and a crack that cuts the plate apart (the parts found again)."""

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
import test_parallel_events as tpe  # noqa: E402

from pmm.discretize import _distributed_again_full, discretize, rediscretize  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


def same_edges(a, b) -> bool:
    return np.array_equal(a.piece, b.piece) and np.array_equal(a.xy, b.xy)


def check_equal(a, b) -> None:
    """Two windowed discretizations are the same on this rank (and over the ranks)."""
    for key in ("tri", "body", "area", "centroid", "cut", "nodes", "ring_xy", "ring_start",
                "ring_piece", "ring_outer"):
        assert np.array_equal(getattr(a.pieces, key), getattr(b.pieces, key)), key
    assert np.array_equal(a.covers.piece_covers, b.covers.piece_covers)
    assert np.array_equal(a.covers.node, b.covers.node)
    assert np.array_equal(a.material, b.material)
    assert all(same_edges(x, y) for x, y in zip(a.supports + a.loads, b.supports + b.loads))
    assert same_edges(a.faces, b.faces) and np.array_equal(a.face_crack, b.face_crack)
    assert np.array_equal(a.weak_cover, b.weak_cover)
    assert np.array_equal(a.ghost, b.ghost)
    sa, sb = a.split, b.split
    for key in ("bounds", "cover_part", "part_body"):
        assert np.array_equal(getattr(sa, key), getattr(sb, key)), key
    assert (sa.owned_range, sa.n_pieces, sa.piece_offset) == \
        (sb.owned_range, sb.n_pieces, sb.piece_offset)
    ea, eb = a.event, b.event
    assert ea.edges_kept == eb.edges_kept
    for key in ("old_to_new", "refound", "star"):
        assert np.array_equal(getattr(ea.covers, key), getattr(eb.covers, key)), key


def grow_both(problem, path):
    """Each event by both re-cuts from the same discretization; checked equal, and each
    event's parts one rank's. Returns the discretizations after each event."""
    disc, out = discretize(problem, MPI), []
    for to in path:
        problem, seg = tpe.grown(problem, to)
        quick, q_stats = rediscretize(problem, disc, [seg])
        full, f_stats = _distributed_again_full(problem, disc, [np.asarray(seg, float)])
        assert q_stats == f_stats
        check_equal(quick, full)
        whole = discretize(problem)
        assert quick.n_parts() == whole.n_parts()
        disc = quick
        out.append(disc)
    return out


@two_ranks
def test_windowed_recut_equals_the_rebuilt_windows_on_the_ranks_boundary():
    problem = tpe.pulled_plate()
    # the crack and its path moved onto the ranks' boundary (the lowest node row of rank 1)
    problem, path = tpe.on_ranks_boundary(problem, discretize(problem, MPI))
    discs = grow_both(problem, path)
    assert discs[-1].n_parts() == 1

    def on_both(disc) -> bool:       # both ranks own covers the event found again
        refound = disc.event.covers.refound
        lo, hi = disc.split.bounds[MPI.rank:MPI.rank + 2]
        return MPI.allreduce(int(((refound >= lo) & (refound < hi)).any())) == 2
    assert any(on_both(d) for d in discs)


@two_ranks
def test_windowed_recut_equals_the_rebuilt_windows_with_a_rank_away_from_the_event():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=problem.cracks[0].points + [0.0, 3.0])
    discs = grow_both(replace(problem, cracks=[crack]),
                      [(x, y + 3.0) for x, y in tpe.PLATE_PATH])
    # one rank's window holds no triangle the events re-cut
    assert MPI.allreduce(int(all(len(d.event.covers.star) == 0 for d in discs))) == 1


@two_ranks
def test_windowed_recut_equals_the_rebuilt_windows_when_the_crack_cuts_through():
    problem = tpe.pulled_plate()
    crack = replace(problem.cracks[0], points=np.array([[-4.5, 0.03], [1.0, 0.08]]))
    problem = replace(problem, cracks=[crack])
    discs = grow_both(problem, [(2.5, 0.1), (4.5, 0.13)])
    assert [d.n_parts() for d in discs] == [1, 2]


@two_ranks
@pytest.mark.parametrize("contact", [False, True])
def test_a_full_assembly_keeps_the_owned_rows_petsc_sums(contact):
    """The owned rows a full assembly keeps for the first event (summed from the local CSR and
    the ghost rows of the other rank) are those PETSc assembles from the local CSR: the same
    pattern (the contact pairs' room included), the same values to round-off."""
    from pmm.contact.iteration import contact_points, couplings
    from pmm.parallel.patch import owned_rows
    from pmm.static_assembly import assemble_static
    problem = tpe.pressed_block() if contact else tpe.pulled_plate()
    disc = discretize(problem, MPI, contact=contact)
    pairs = couplings(contact_points(problem, disc), disc) if contact else None
    bulk = assemble_static(problem, disc, PETSc.COMM_WORLD, not contact, pairs)
    kept = bulk.dist.rows
    A = bulk.dist._insert(bulk.dist.csr)            # PETSc's own sums of the local CSR
    read = owned_rows(A, bulk.b, kept.band)
    n = disc.covers.n
    ka, ra = kept.csr(n), read.csr(n)
    assert ka.nnz == ra.nnz and MPI.allreduce(ka.nnz) > 0
    assert np.array_equal(ka.indptr, ra.indptr) and np.array_equal(ka.indices, ra.indices)
    scale = MPI.allreduce(float(np.abs(ra.data).max()), op=max)
    assert MPI.allreduce(float(np.abs(ka.data - ra.data).max()), op=max) <= 1e-14 * scale
    assert np.array_equal(kept.rhs, read.rhs)
    assert MPI.allreduce(len(kept.o_idx)) > 0       # rows near the ranks' boundary
    A.destroy()
    bulk.destroy()
