"""Cracks: the pressurized Griffith crack, cracks through grid nodes and along grid edges, tip
triangles, a crack that cuts a body in two, and water pressure on crack faces.

Grid node (i, j) is at x = ox + (i + (j mod 2) / 2) h, y = oy + j h sqrt(3) / 2.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from pmm.discretize import discretize
from pmm.problem import CrackData, Dirichlet, MaterialData, Problem, body_polygon
from pmm.system import static_contributions

SQRT3 = np.sqrt(3.0)

# Griffith crack: half length a, face pressure p
E, NU, P, A = 1.0e4, 0.25, 1.0, 1.0
COD = 4 * (1 - NU**2) * P * A / E          # centre opening in an infinite plate
GENERIC_ORIGIN = (0.0123, 0.0345)          # no grid node or edge on the crack or its tips


def plate(h: float, half_width: float, crack, origin=GENERIC_ORIGIN,
          pressure: float = P) -> Problem:
    """A square plate with a pressurized crack, held by one short fixed segment at the middle of
    its bottom side: that removes the rigid motions and leaves the far field (nearly) free."""
    L = half_width
    body = body_polygon([(-L, -L), (L, -L), (L, L), (-L, L)])
    fix = np.array([[0.0, 0.0, -0.5, -L, 0.5, -L]])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(E, NU, 0.0)], origin=origin,
                   cracks=[CrackData(np.asarray(crack, float), pressure=pressure)],
                   dirichlet=[Dirichlet(fix, "xy")])


def crack_frame(crack):
    crack = np.asarray(crack, float)
    t = crack[-1] - crack[0]
    t = t / np.linalg.norm(t)
    return crack, t, np.array([-t[1], t[0]])


def opening(solved, point, normal, offset: float = 1e-6) -> float:
    """Normal displacement jump across the crack at a point of it."""
    point, normal = np.asarray(point, float), np.asarray(normal, float)
    up = solved.u_at([point + offset * normal])[0]
    down = solved.u_at([point - offset * normal])[0]
    return float((up - down) @ normal)


GRIFFITH = np.array([(-A, 0.0), (A, 0.0)])


def griffith_a20(shared_solve):
    """The Griffith plate at h = a/20, solved once for this module and tests/test_fracture.py."""
    return shared_solve("griffith plate a/20", lambda: plate(A / 20, 10 * A, GRIFFITH))


@pytest.fixture(scope="module")
def griffith_openings(solve, shared_solve):
    """Openings of the Griffith crack on a 20a-wide plate at h = a/5, a/10, a/20."""
    out = {}
    for n in (5, 10, 20):
        solved = griffith_a20(shared_solve) if n == 20 else solve(plate(A / n, 10 * A, GRIFFITH))
        assert solved.solution.residual < 1e-10
        profile = {x: opening(solved, (x, 0.0), (0.0, 1.0)) for x in (0.0, 0.5, -0.5)}
        out[n] = profile
        del solved
    return out


def test_griffith_centre_opening(griffith_openings):
    """Within 5% of 4(1 - nu^2) p a / E at h = a/20, and the error shrinks under refinement.

    With constant covers the displacement jump dies out across the triangles at the tips, which
    shortens the crack by about h/2 at each end: the error is first order, -6% at h = a/10.
    The 20a plate with free edges opens about 1% more than the infinite one.
    """
    errors = {n: griffith_openings[n][0.0] / COD - 1 for n in griffith_openings}
    assert abs(errors[20]) < 0.05, errors
    assert abs(errors[10]) < 0.10, errors
    assert abs(errors[5]) > abs(errors[10]) > abs(errors[20]), errors
    assert all(e < 0 for e in errors.values()), errors       # the tips shorten the crack


def test_griffith_opening_profile(griffith_openings):
    """At x = +-a/2 the opening follows sqrt(a^2 - x^2) within 6% at h = a/20, and converges.

    The two tips sit differently in their triangles, so the profile is not quite symmetric.
    """
    exact = COD * np.sqrt(1 - 0.25)
    for x in (0.5, -0.5):
        errors = [abs(griffith_openings[n][x] / exact - 1) for n in (5, 10, 20)]
        assert errors[2] < 0.06, errors
        assert errors[0] > errors[1] > errors[2], errors
    fine = griffith_openings[20]
    assert abs(fine[0.5] - fine[-0.5]) < 0.03 * exact


def test_tip_sits_on_a_node_and_the_crack_splits_every_triangle_it_enters():
    """The node nearest each tip is moved onto it (pmm.geometry.tipnodes): every triangle the
    crack enters is two pieces, up to the tip; the rest of the tip node's star is one each."""
    problem = plate(0.1, 2.0, GRIFFITH)
    disc = discretize(problem)
    no_crack = discretize(replace(problem, cracks=[]))
    grid = disc.grid
    assert np.allclose(grid.node_xy(grid.moved_nodes), GRIFFITH)
    count = np.bincount(disc.pieces.tri, minlength=grid.n_triangles)
    line = shapely.LineString(GRIFFITH)
    tri = np.arange(grid.n_triangles)
    polys = shapely.polygons(grid.triangle_xy(tri))
    crossed = tri[shapely.length(shapely.intersection(polys, line)) > 1e-9]
    assert len(crossed) > 30
    assert np.all(count[crossed] == 2)
    star = np.setdiff1d(grid.moved_triangles, crossed)
    assert len(star) == 10 and np.all(count[star] == 1)
    assert len(disc.pieces) == len(no_crack.pieces) + len(crossed)
    # the faces: both sides of the crack over its whole length
    assert np.isclose(disc.faces.length.sum(), 4 * A, rtol=1e-6)
    # the moved stars' pieces fill their hexagons
    assert np.isclose(disc.pieces.area[np.isin(disc.pieces.tri, grid.moved_triangles)].sum(),
                      12 * grid.triangle_area, rtol=1e-6)


def star_parts(grid, body, crack, nodes) -> np.ndarray:
    """How many parts the star of each node falls into inside the body, cut by the crack (an
    oracle independent of the pieces: the hexagon of the node's six triangles, minus a strip)."""
    gap = shapely.buffer(shapely.LineString(crack), 1e-7 * grid.h)
    out = []
    for xy in grid.node_xy(nodes):
        ang = np.arange(6) * np.pi / 3
        hexagon = shapely.Polygon(xy + grid.h * np.stack([np.cos(ang), np.sin(ang)], -1))
        star = shapely.difference(shapely.intersection(hexagon, body), gap)
        out.append(sum(g.area > 1e-9 * grid.h**2 for g in shapely.get_parts(star)))
    return np.array(out)


def expected_covers(problem, disc) -> int:
    """Covers without the crack, plus one for each extra part of each node star the crack cuts."""
    crack = problem.cracks[0].points
    uncut = discretize(replace(problem, cracks=[]))
    nodes = np.unique(uncut.covers.node)
    near = nodes[shapely.distance(shapely.LineString(crack),
                                  shapely.points(disc.grid.node_xy(nodes))) < 1.5 * disc.grid.h]
    return uncut.covers.n + int((star_parts(disc.grid, problem.bodies[0], crack, near) - 1).sum())


def node_xy(i: int, j: int, h: float, origin=(0.0, 0.0)) -> np.ndarray:
    return np.array([origin[0] + (i + 0.5 * (j % 2)) * h, origin[1] + j * h * SQRT3 / 2])


H_NODE = 0.1


def crack_along_row():
    """From node (-10, 0) to node (10, 0): 20 grid edges, tips on nodes."""
    return np.array([node_xy(-10, 0, H_NODE), node_xy(10, 0, H_NODE)])


def crack_through_node():
    """Half length a at 23 degrees, its centre on node (0, 0); the tips are generic."""
    th = np.radians(23.0)
    return np.array([(-np.cos(th), -np.sin(th)), (np.cos(th), np.sin(th))]) * A


def crack_along_slanted_edges():
    """From node (-5, -10) to node (5, 10): ten edges of the grid's 60-degree lines, through the
    centre node (0, 0)."""
    return np.array([node_xy(-5, -10, H_NODE), node_xy(5, 10, H_NODE)])


@pytest.mark.parametrize("name, crack, extra_covers, tol", [
    ("along a row of edges", crack_along_row(), 19, 0.05),
    ("through a node", crack_through_node(), None, 0.10),
    ("along slanted edges", crack_along_slanted_edges(), 19, 0.10),
])
def test_cracks_on_grid_nodes_and_edges(solve, name, crack, extra_covers, tol):
    """Degenerate crack positions: the right covers appear and the opening stays close."""
    problem = plate(H_NODE, 10 * A, crack, origin=(0.0, 0.0))
    solved = solve(problem)
    disc = solved.disc
    uncut = discretize(replace(problem, cracks=[]))
    assert disc.covers.n == expected_covers(problem, disc)
    if extra_covers is not None:    # the nodes strictly inside a crack that runs along edges
        assert disc.covers.n - uncut.covers.n == extra_covers
    crack, _, n = crack_frame(crack)
    half = 0.5 * np.linalg.norm(crack[-1] - crack[0])
    assert np.isclose(disc.faces.length.sum(), 4 * half, rtol=1e-6)
    cod = opening(solved, crack.mean(axis=0), n)
    exact = 4 * (1 - NU**2) * P * half / E
    assert abs(cod / exact - 1) < tol, cod / exact - 1


# ---------------------------------------------------------------------------------------------
# A crack that cuts a body in two


def rigid(c, omega):
    c = np.asarray(c, float)
    return lambda x: c + omega * np.stack([-x[:, 1], x[:, 0]], -1)


BLOCK = [(0.0, 0.0), (4.0, 0.0), (4.0, 2.0), (0.0, 2.0)]


def split_block(crack) -> Problem:
    """Bottom held on one rigid motion, top on another, no loads."""
    body = body_polygon(BLOCK)
    return Problem(h=0.23, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3, 0.0)], origin=(0.017, 0.031),
                   cracks=[CrackData(np.asarray(crack, float))],
                   dirichlet=[Dirichlet(np.array([[0, 0, 0.0, 0.0, 4.0, 0.0]]), "xy",
                                        rigid((1e-3, -2e-3), 3e-4)),
                              Dirichlet(np.array([[0, 0, 4.0, 2.0, 0.0, 2.0]]), "xy",
                                        rigid((-4e-3, 1e-3), -5e-4))])


def crack_side(disc, crack) -> np.ndarray:
    """+1 for pieces above the crack line, -1 below."""
    (x0, y0), (x1, y1) = crack[0], crack[-1]
    c = disc.pieces.centroid
    return np.sign((x1 - x0) * (c[:, 1] - y0) - (y1 - y0) * (c[:, 0] - x0))


@pytest.mark.parametrize("crack", [
    [(-0.3, 0.93), (4.3, 1.07)],        # beyond both sides
    [(0.0, 0.93), (4.0, 1.07)],         # ends on the sides
], ids=["beyond", "on-boundary"])
def test_crack_through_body_separates_it(solve, crack):
    crack = np.asarray(crack, float)
    solved = solve(split_block(crack))
    disc = solved.disc
    side = crack_side(disc, crack)
    above, below = np.flatnonzero(side > 0), np.flatnonzero(side < 0)
    assert len(above) + len(below) == len(disc.pieces)
    assert not np.intersect1d(disc.covers.piece_covers[above], disc.covers.piece_covers[below]).size
    # each part follows its own support exactly
    xy, piece, u = solved.vertex_values()
    top = side[piece] > 0
    exact = np.where(top[:, None], rigid((-4e-3, 1e-3), -5e-4)(xy), rigid((1e-3, -2e-3), 3e-4)(xy))
    assert np.abs(u - exact).max() < 1e-10 * np.abs(exact).max()
    assert np.abs(solved.stress()).max() < 1e-10 * 1e7 * 1e-3


def test_crack_short_of_the_boundary_keeps_the_body_whole():
    """The same crack stopping half a triangle before the right side: the parts share covers."""
    crack = np.array([(-0.3, 0.93), (3.9, 1.07)])
    disc = discretize(split_block(crack))
    side = crack_side(disc, crack)
    shared = np.intersect1d(disc.covers.piece_covers[side > 0], disc.covers.piece_covers[side < 0])
    assert shared.size > 0


# ---------------------------------------------------------------------------------------------
# Water in a crack


def wet_block(level: float, depth: float, x_crack: float = 3.0137) -> Problem:
    """A 6 x 5 block, base fixed, a vertical crack from the top surface down to ``depth``."""
    body = body_polygon([(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)])
    return Problem(h=0.2, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3, 0.0)], origin=(0.0071, 0.0113),
                   cracks=[CrackData(np.array([(x_crack, 5.0), (x_crack, 5.0 - depth)]),
                                     water=True)],
                   water_level=level, water_unit_weight=9810.0,
                   dirichlet=[Dirichlet(np.array([[0, 0, 0.0, 0.0, 6.0, 0.0]]), "xy")])


@pytest.mark.parametrize("level, wet_depth", [(5.0, 2.3), (4.0, 1.3), (6.0, 2.3)],
                         ids=["full", "partly", "above-crest"])
def test_water_force_on_crack_faces(level, wet_depth):
    """The faces take gamma_w z^2 / 2 (z: wet depth) outwards on each side, nothing vertically.

    Water above the crest only raises the surface of a full crack: the load is then
    gamma_w (d0 d + d^2 / 2) with d0 the water above the crest.
    """
    depth, xc, gw = 2.3, 3.0137, 9810.0
    problem = wet_block(level, depth, xc)
    disc = discretize(problem)
    c = static_contributions(problem, disc, np.arange(len(disc.pieces)))
    # one row per loaded edge: the faces of the left side push left (-x), those of the right
    # side push right; sum_k phi_k = 1 makes the sum of a row's x entries the edge's force
    fx = c.f[:, 0::2].sum(axis=1)
    fy = c.f[:, 1::2].sum(axis=1)
    d0 = max(level - 5.0, 0.0)
    expected = gw * (d0 * wet_depth + 0.5 * wet_depth**2)
    assert np.isclose(-fx[fx < 0].sum(), expected, rtol=1e-6)
    assert np.isclose(fx[fx > 0].sum(), expected, rtol=1e-6)
    assert abs(fy.sum()) < 1e-6 * expected
    # the wet faces are the whole crack below the level, on both sides
    wet = min(level, 5.0) - (5.0 - depth)
    assert np.isclose(disc.faces.length.sum(), 2 * depth, rtol=1e-6)
    assert np.isclose(wet, wet_depth)


def test_water_opens_the_crack(solve):
    """Solved: the mouth opens, the water pushes the two sides apart, the base holds."""
    problem = wet_block(5.0, 2.3)
    solved = solve(problem)
    xc = 3.0137
    mouth = solved.u_at([(xc + 1e-6, 5.0 - 1e-6)])[0] - solved.u_at([(xc - 1e-6, 5.0 - 1e-6)])[0]
    assert mouth[0] > 0
    dry = solve(replace(problem, water_level=None))
    assert np.abs(dry.piece_u).max() == 0.0
