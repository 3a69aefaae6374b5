"""A growth event re-cuts only the triangles the new segment touches and re-finds only their
nodes' covers, and gives exactly what a build from scratch gives."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from petsc4py import PETSc

from pmm.discretize import discretize, rediscretize
from pmm.static_assembly import assemble_static, reassemble_static
from pmm.problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon
from pmm.solvers.static import solve_static


def plate(h: float, crack: np.ndarray) -> Problem:
    body = body_polygon([(-8, -8), (8, -8), (8, 8), (-8, 8)])
    bottom = np.array([[0, 0, -8, -8, 8, -8]], float)
    top = np.array([[0, 0, -8, 8, 8, 8]], float)
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3)], cracks=[CrackData(crack, pressure=1e4)],
                   dirichlet=[Dirichlet(bottom, "xy")], neumann=[Neumann(top, traction=(0.0, 1e4))])


def grow(problem: Problem, to: np.ndarray) -> tuple[Problem, np.ndarray]:
    pts = problem.cracks[0].points
    seg = np.stack([pts[-1], to])
    return replace(problem, cracks=[replace(problem.cracks[0], points=np.vstack([pts, to]))]), seg


def assert_same(d, fresh) -> None:
    """Every table of a discretization equal to the fresh build's (the same order too)."""
    a, b = d.pieces, fresh.pieces
    for name in ("tri", "body", "cut", "nodes", "ring_start", "ring_piece", "ring_outer"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.allclose(a.area, b.area, rtol=1e-13, atol=0)
    assert np.allclose(a.centroid, b.centroid, rtol=0, atol=1e-12)
    assert np.allclose(a.ring_xy, b.ring_xy, rtol=0, atol=1e-12)
    assert np.array_equal(a.geoms == None, b.geoms == None)  # noqa: E711
    pa, oa = a.outer_rings()
    pb, ob = b.outer_rings()
    assert np.array_equal(oa, ob) and np.allclose(pa, pb, rtol=0, atol=1e-12)
    assert np.array_equal(d.covers.piece_covers, fresh.covers.piece_covers)
    assert np.array_equal(d.covers.node, fresh.covers.node)
    assert np.array_equal(d.weak_cover, fresh.weak_cover)
    assert np.array_equal(d.ghost, fresh.ghost)
    assert np.array_equal(d.material, fresh.material)
    for ea, eb in zip(d.supports + d.loads + [d.faces], fresh.supports + fresh.loads + [fresh.faces]):
        assert np.array_equal(ea.piece, eb.piece)
        assert np.allclose(ea.xy, eb.xy, rtol=0, atol=1e-12)
    assert np.array_equal(d.face_crack, fresh.face_crack)


def test_event_on_a_100k_mesh_touches_a_bounded_set_and_equals_a_fresh_build():
    p0 = plate(0.052, np.array([[-0.71, -0.69], [0.7, 0.72]]))
    d0 = discretize(p0)
    assert len(d0.pieces) > 100_000
    p1, seg = grow(p0, np.array([1.05, 0.69]))
    d1, stats = rediscretize(p1, d0, [seg])
    fresh = discretize(p1)
    # bounded: a segment of length L crosses about 2 L / h triangles; their nodes' covers
    assert stats["triangles_recut"] <= 4 * np.hypot(*(seg[1] - seg[0])) / p0.h + 8
    assert 0 < stats["covers_refound"] <= 3 * stats["triangles_recut"] + 6
    assert_same(d1, fresh)

    s1 = solve_static(p1, d1, PETSc.COMM_SELF)
    s2 = solve_static(p1, fresh, PETSc.COMM_SELF)
    u1, u2 = s1.piece_u(), s2.piece_u()
    assert np.abs(u1 - u2).max() <= 1e-10 * np.abs(u2).max()


def test_two_events_in_a_row_and_a_kinked_path():
    p = plate(0.2, np.array([[-0.5, 0.0], [0.5, 0.0]]))
    d = discretize(p)
    for to in (np.array([0.9, 0.3]), np.array([1.2, 0.35])):
        p, seg = grow(p, to)
        d, _ = rediscretize(p, d, [seg])
    fresh = discretize(p)
    assert_same(d, fresh)
    assert d.covers.n > discretize(plate(0.2, np.array([[-0.5, 0.0], [0.5, 0.0]]))).covers.n


def test_event_next_to_a_loaded_boundary_and_through_cut_pieces():
    # the new segment ends just below the loaded top edge: it re-cuts pieces that the boundary
    # cuts too, so their loaded edges and crack faces are found again (0.02 below it: with the
    # node moved onto the tip, a tip 0.1 below leaves the faces in the node's lower triangles;
    # x 1.201, not 1.2, which lies on the bisector of the two nodes nearest it and takes the
    # other one, whose triangles keep the faces off the loaded pieces)
    p = plate(0.3, np.array([[-0.5, 0.1], [0.5, 0.2]]))
    d = discretize(p)
    for to in (np.array([1.1, 4.0]), np.array([1.201, 7.98])):
        p, seg = grow(p, to)
        d, _ = rediscretize(p, d, [seg])
    fresh = discretize(p)
    assert_same(d, fresh)
    assert len(d.loads[0].piece) and np.any(np.isin(d.loads[0].piece, d.faces.piece))
    s1 = solve_static(p, d, PETSc.COMM_SELF)
    s2 = solve_static(p, fresh, PETSc.COMM_SELF)
    assert np.abs(s1.piece_u() - s2.piece_u()).max() <= 1e-10 * np.abs(s2.piece_u()).max()


def test_patched_assembly_equals_a_fresh_one_over_two_events():
    p = plate(0.2, np.array([[-0.5, 0.0], [0.5, 0.0]]))
    d = discretize(p)
    asm = assemble_static(p, d, PETSc.COMM_SELF)
    for to in (np.array([0.9, 0.3]), np.array([1.5, 0.2])):
        p, seg = grow(p, to)
        d, _ = rediscretize(p, d, [seg])
        new = reassemble_static(p, d, asm, PETSc.COMM_SELF)
        asm.destroy()
        asm = new
        assert asm.timings["reused"]
        fresh = assemble_static(p, discretize(p), PETSc.COMM_SELF)
        a, b = asm.dist.csr, fresh.dist.csr
        assert np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
        assert np.allclose(a.data, b.data, rtol=1e-13, atol=1e-13 * np.abs(b.data).max())
        assert np.allclose(asm.dist.rhs, fresh.dist.rhs, rtol=1e-13,
                           atol=1e-13 * np.abs(fresh.dist.rhs).max())
        x, y = asm.A.createVecRight(), fresh.A.createVecRight()
        x.setRandom()
        x.copy(y)
        ra, rb = asm.A.createVecLeft(), fresh.A.createVecLeft()
        asm.A.mult(x, ra)
        fresh.A.mult(y, rb)
        ra.axpy(-1.0, rb)
        assert ra.norm() <= 1e-13 * rb.norm()
        for v in (x, y, ra, rb):
            v.destroy()
        fresh.destroy()
    asm.destroy()
