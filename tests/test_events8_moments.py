"""A growth event's rigid-body modes take no collective of their own: the owned covers'
moments travel with the patch's failure agreement (``patch_rows(share=)``), and the modes
made from them equal PETSc's MatNullSpaceCreateRigidBody at the patched system's covers.
``covers.renumbered`` keeps the node array's dtype. Also run on two ranks by
tests/mpi/test_events8_moments_mpi.py."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_parallel_events as tpe  # noqa: E402

import pmm.parallel.petsc as petsc_layer  # noqa: E402
from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.geometry.covers import carried_by_node, renumbered  # noqa: E402
from pmm.parallel.petsc import rigid_moments  # noqa: E402
from pmm.static_assembly import assemble_static, owned_cover_xy, reassemble_static  # noqa: E402


def check_event_moments(comm, mpi, monkeypatch) -> int:
    """Along the plate's path, each patched system's moments (``rows.shared``) are every
    rank's moments of its owned covers, the modes were made from them (no gather of their
    own) and equal PETSc's at those covers; returns the events checked."""
    gathers = []
    real = petsc_layer.rigid_modes_into

    def spy(xy, out, gather, mine=None):
        given = gather(rigid_moments(xy))
        gathers.append(given)
        return real(xy, out, lambda local: given, mine)

    monkeypatch.setattr(petsc_layer, "rigid_modes_into", spy)
    problem = tpe.pulled_plate()
    disc = discretize(problem, mpi)
    system = assemble_static(problem, disc, comm)
    checked = 0
    try:
        for to in tpe.PLATE_PATH:
            problem, seg = tpe.grown(problem, to)
            disc, _ = rediscretize(problem, disc, [seg], in_place=True)
            patched = reassemble_static(problem, disc, system, comm, in_place=True)
            system.destroy()
            system = patched
            assert system.timings["reused"]
            xy = owned_cover_xy(disc, system.layout)
            mine = rigid_moments(xy)
            every = mpi.allgather(mine) if mpi is not None else [mine]
            shared = system.dist.rows.shared
            assert len(shared) == comm.size
            for a, b in zip(shared, every):
                assert np.allclose(a, b, rtol=1e-14, atol=0)
            assert gathers[-1] is shared        # the modes took the patch's moments
            assert np.abs(system.dist.owned_xy - xy).max(initial=0.0) == 0.0
            ours = np.stack([v.getArray().copy()
                             for v in system.A.getNearNullSpace().getVecs()], axis=1)
            coords = system.A.createVecLeft()
            coords.setBlockSize(2)
            coords.setArray(xy.ravel())
            space = PETSc.NullSpace().createRigidBody(coords)
            theirs = np.stack([v.getArray().copy() for v in space.getVecs()], axis=1)
            space.destroy()
            coords.destroy()
            err = float(np.abs(ours - theirs).max(initial=0.0))
            assert (mpi.allreduce(err, op=_max()) if mpi is not None else err) < 1e-12
            checked += 1
    finally:
        system.destroy()
    return checked


def _max():
    from mpi4py import MPI
    return MPI.MAX


def test_event_modes_come_from_the_patchs_moments(monkeypatch):
    assert check_event_moments(PETSc.COMM_SELF, None, monkeypatch) == len(tpe.PLATE_PATH)


def test_renumbered_keeps_the_node_dtype_and_the_map():
    old = np.repeat(np.arange(40, dtype=np.int32), [1, 2] * 20)
    nodes, counts = np.array([3, 17, 18, 39]), np.array([2, 0, 3, 1])
    node, o2n, refound, shift = renumbered(old, nodes, counts)
    assert node.dtype == np.int32
    # by hand: the kept covers in order, each node's new covers where its old ones were
    expect = np.concatenate([np.repeat(k, counts[list(nodes).index(k)]) if k in nodes
                             else old[old == k] for k in range(40)])
    assert np.array_equal(node, expect) and shift == len(expect) - len(old)
    kept = ~np.isin(old, nodes)
    assert np.array_equal(o2n < 0, ~kept)
    assert np.array_equal(node[o2n[kept]], old[kept])
    assert np.all(np.diff(o2n[kept]) > 0)
    assert np.array_equal(np.sort(refound), np.flatnonzero(np.isin(node, nodes)))


def test_carried_by_node_equals_the_masked_copy():
    rng = np.random.default_rng(8)
    old = np.repeat(np.arange(60, dtype=np.int32), rng.integers(1, 4, 60))
    for nodes, counts in (([0, 9, 59], [3, 0, 2]), ([12], [1]), ([], [])):
        nodes, counts = np.array(nodes, np.int64), np.array(counts, np.int64)
        values = rng.random(len(old)) < 0.3
        node, o2n, refound, _ = renumbered(old, nodes, counts)
        expect = np.zeros(len(node), bool)
        kept = np.ones(len(node), bool)
        kept[refound] = False
        expect[kept] = values[o2n >= 0]
        got = carried_by_node(values, old, nodes, counts, False)
        assert got.dtype == bool and np.array_equal(got, expect)
        xy = rng.random((len(old), 2))
        both = carried_by_node(xy, old, nodes, counts, np.nan)
        assert np.array_equal(both[o2n[o2n >= 0]], xy[o2n >= 0])
        assert np.isnan(both[refound]).all() and not np.isnan(both[kept]).any()
