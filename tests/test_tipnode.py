"""A node on every crack tip (pmm.geometry.tipnodes): the grid node nearest an interior tip is
moved onto it, so the displacement jump reaches the tip; the topology and numbering stay the
grid's, only the triangles around the moved node change shape."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely

from pmm.discretize import discretize, rediscretize
from pmm.fields import piece_stress
from pmm.geometry.grid import grid_covering
from pmm.geometry.tipnodes import interior_tips, with_tip_nodes
from pmm.problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon
from pmm.verify import builders as B
from pmm.verify import exact
from pmm.verify.solve import solve

E, NU, S = 1.0e7, 0.3, 1.0e4


def square(h: float, cracks: list[np.ndarray]) -> Problem:
    """[-1, 1]^2 pulled along x: held by the uniform field's displacement on the left edge,
    the traction on the right; cracks along x leave the uniform stress exact."""
    body = body_polygon([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    field = B.uniform_displacement((S, 0.0, 0.0), E, NU, (-1.0, 0.0))
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(E, NU)], origin=B.generic_origin(h),
                   cracks=[CrackData(np.asarray(c, float)) for c in cracks],
                   dirichlet=[Dirichlet(B.segment((-1, 1), (-1, -1)), "xy", field)],
                   neumann=[Neumann(B.segment((1, -1), (1, 1)), traction=(S, 0.0))])


def test_only_interior_tips_get_a_node():
    body = shapely.Polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    cracks = [np.array([[0.0, 0.5], [0.4, 0.5]]),          # mouth on the boundary: one tip
              np.array([[0.6, 0.2], [0.8, 0.3], [1.5, 0.3]]),   # ends outside: one tip
              np.array([[0.2, 0.5], [0.2, 0.8]])]          # starts on the first crack
    tips = interior_tips([body], cracks, 0.05)
    assert np.allclose(tips, [[0.4, 0.5], [0.6, 0.2], [0.2, 0.8]])
    grid = with_tip_nodes(grid_covering((0, 0, 1, 1), 0.05, (0.003, 0.007)), [body], cracks)
    assert np.allclose(sorted(map(tuple, grid.node_xy(grid.moved_nodes))), sorted(map(tuple, tips)))
    # each moved node is the one nearest its tip, moved by less than h / sqrt(3)
    off = np.hypot(*(grid.node_xy(grid.moved_nodes) - grid.regular_xy(grid.moved_nodes)).T)
    assert np.all(off <= 0.05 / np.sqrt(3) + 1e-12)
    # points are found in the reshaped triangles
    pts = grid.node_xy(grid.moved_nodes)[:, None] + np.array([[0.011, 0.003], [-0.02, 0.005],
                                                               [0.004, -0.019]])
    pts = pts.reshape(-1, 2)
    lam = [np.linalg.solve(np.vstack([grid.triangle_xy([t])[0].T, np.ones(3)]),
                           np.append(p, 1.0)) for t, p in zip(grid.locate(pts), pts)]
    assert np.min(lam) >= -1e-12


def test_patch_test_on_a_cracked_body_is_exact_in_the_reshaped_triangles():
    """Uniform tension along two cracks: every piece, those around the tip nodes included,
    carries the exact stress (BENCHMARKS 1 on a cracked body)."""
    problem = square(0.1, [[[-0.43, 0.017], [0.37, 0.017]], [[-0.2, -0.513], [0.55, -0.513]]])
    s = solve(problem)
    grid = s.disc.grid
    assert len(grid.moved_nodes) == 4
    stress = piece_stress(s.disc, problem.D(), np.arange(len(s.disc.pieces)), s.piece_u)
    assert np.abs(stress - [S, 0.0, 0.0]).max() < 1e-6 * S
    star = np.isin(s.disc.pieces.tri, grid.moved_triangles)
    assert star.sum() >= 24


def test_edge_crack_K_I_follows_the_tip_inside_its_triangle():
    """K_I at h = a/10 for six depths across one triangle: rising with the depth as the exact
    value does (before: -24, -17, -14, -19, -23, -27 %, as the jump stopped at the tip
    triangle's entry edge), within 8 to 10 % below it."""
    h = 0.05
    errors, Ks = [], []
    for ratio in np.linspace(0.5, 0.5 + h, 6):
        s = solve(B.edge_crack(h, ratio=ratio))
        (state,) = s.tips("interaction_integral")
        ref = B.EDGE["s"] * np.sqrt(np.pi * ratio) * exact.brown_srawley(ratio)
        Ks.append(state.K_I)
        errors.append(state.K_I / ref - 1)
    assert np.all(np.diff(Ks) > 0), Ks
    assert -0.105 < min(errors) and max(errors) < -0.07, errors


def test_growth_moves_the_tip_node_and_equals_a_fresh_build():
    """A growth event puts the old tip's node back and moves the new tip's: the re-cut gives
    what a build from scratch gives, the covers numbered alike."""
    problem = square(0.1, [[[-0.43, 0.017], [0.07, 0.017]]])
    disc = discretize(problem)
    pts = problem.cracks[0].points
    for to in ([0.21, 0.05], [0.33, 0.05], [0.35, 0.06]):
        seg = np.stack([pts[-1], to])
        pts = np.vstack([pts, to])
        problem = replace(problem, cracks=[replace(problem.cracks[0], points=pts)])
        disc, _ = rediscretize(problem, disc, [seg])
        fresh = discretize(problem)
        assert disc.grid == fresh.grid
        at = disc.grid.node_xy(disc.grid.moved_nodes)
        assert len(at) == 2 and np.isclose(at, to).all(axis=1).any()
        assert not np.isclose(at, pts[-2]).all(axis=1).any()
        for name in ("tri", "body", "cut", "nodes", "ring_start", "ring_piece"):
            assert np.array_equal(getattr(disc.pieces, name), getattr(fresh.pieces, name)), name
        assert np.allclose(disc.pieces.area, fresh.pieces.area, rtol=1e-13, atol=0)
        assert np.array_equal(disc.covers.piece_covers, fresh.covers.piece_covers)
        assert np.array_equal(disc.covers.node, fresh.covers.node)
        assert np.array_equal(disc.weak_cover, fresh.weak_cover)


def test_two_tips_next_to_each_other_move_one_node():
    """Tips whose nearest nodes are one edge apart (or the same): only the first moves its
    node (two moved nodes on one triangle could flatten it); the other tip is as before."""
    body = shapely.Polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    cracks = [np.array([[0.2, 0.5], [0.5, 0.5]]), np.array([[0.8, 0.52], [0.54, 0.52]])]
    grid = with_tip_nodes(grid_covering((0, 0, 1, 1), 0.05, (0.003, 0.007)), [body], cracks)
    at = grid.node_xy(grid.moved_nodes)
    assert len(at) == 3
    assert np.isclose(at, [0.5, 0.5]).all(axis=1).any()
    assert not np.isclose(at, [0.54, 0.52]).all(axis=1).any()
