"""Elasticity of the bulk method: patch tests, uniform tractions, the gravity column, slivers.

Every body here is placed off the grid (generic coordinates or a generic grid origin), so its
boundary cuts the math triangles into pieces of every shape.
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.fem.elasticity import elastic_matrix
from pmm.problem import Dirichlet, MaterialData, Neumann, Problem, body_polygon

SQRT3 = np.sqrt(3.0)

# An irregular pentagon with a quadrilateral hole well inside it, none aligned with the grid.
PENTAGON = [(0.137, 0.211), (3.419, -0.173), (4.233, 2.517), (2.061, 3.987), (-0.391, 2.443)]
HOLE = [(1.523, 1.131), (2.712, 1.024), (2.834, 2.071), (1.611, 2.309)]

# An affine displacement u* = a + G x, and a young modulus that keeps the numbers O(1).
SHIFT = np.array([1.3e-3, -2.1e-3])
GRAD = np.array([[2.1e-3, 5.3e-4], [-1.2e-3, 3.4e-3]])
YOUNG, POISSON = 2.5e7, 0.27


def affine(x: np.ndarray) -> np.ndarray:
    return SHIFT + x @ GRAD.T


def affine_stress(plane: str) -> np.ndarray:
    """sigma* (xx, yy, xy) of u* in Voigt form."""
    strain = np.array([GRAD[0, 0], GRAD[1, 1], GRAD[0, 1] + GRAD[1, 0]])
    return elastic_matrix(YOUNG, POISSON, plane) @ strain


def outward_normals(segments: np.ndarray) -> np.ndarray:
    """Outward unit normals of segments in ring orientation (outer ring ccw, holes cw)."""
    d = segments[:, 4:6] - segments[:, 2:4]
    return np.stack([d[:, 1], -d[:, 0]], -1) / np.linalg.norm(d, axis=1)[:, None]


def traction_of(stress: np.ndarray, normal: np.ndarray) -> tuple[float, float]:
    sxx, syy, sxy = stress
    return (float(sxx * normal[0] + sxy * normal[1]), float(sxy * normal[0] + syy * normal[1]))


def assert_affine(solved, plane: str, tol: float = 1e-10) -> tuple[float, float]:
    """u at every piece vertex and every piece's stress equal the affine field's, to tol relative.

    A sliver piece's stress is the gradient of values known well only over the sliver, so
    round-off in it grows like 1/(the sliver's relative size): pieces under 1e-6 of a triangle
    are held to tol divided by their relative area instead (still round-off, not an error).
    """
    xy, _, u = solved.vertex_values()
    u_exact = affine(xy)
    err_u = np.abs(u - u_exact).max() / np.abs(u_exact).max()
    s_exact = affine_stress(plane)
    s = solved.stress()
    err_s = np.abs(s - s_exact).max(axis=1) / np.abs(s_exact).max()
    rel_area = solved.disc.pieces.area / solved.disc.grid.triangle_area
    bound = tol * np.maximum(1.0, 1e-6 / rel_area)
    assert err_u < tol, f"displacement error {err_u:.3g}"
    worst = np.argmax(err_s / bound)
    assert np.all(err_s < bound), \
        f"stress error {err_s[worst]:.3g} (piece area {rel_area[worst]:.3g})"
    return err_u, float(err_s.max())


def pentagon_problem(h: float, origin, plane: str, dirichlet, neumann=()) -> Problem:
    body = body_polygon(PENTAGON, [HOLE])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(YOUNG, POISSON, 0.0)], plane=plane, origin=origin,
                   dirichlet=list(dirichlet), neumann=list(neumann))


@pytest.mark.parametrize("plane", ["strain", "stress"])
@pytest.mark.parametrize("h, origin", [(0.37, (0.0, 0.0)), (0.211, (0.0517, -0.0331))])
def test_patch_dirichlet_everywhere(solve, ring_segments, plane, h, origin):
    """u* imposed on the outer boundary and on the hole is reproduced to round-off."""
    body = body_polygon(PENTAGON, [HOLE])
    segs = ring_segments(body)
    problem = pentagon_problem(h, origin, plane, [Dirichlet(segs, "xy", affine)])
    solved = solve(problem)
    pieces = solved.disc.pieces
    assert pieces.cut.sum() > 20 and (~pieces.cut).sum() > 20      # boundary-cut and whole pieces
    assert np.isclose(pieces.area.sum(), body.area, rtol=1e-12)
    assert solved.solution.residual < 1e-10
    assert_affine(solved, plane)


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_patch_mixed_supports_and_tractions(solve, ring_segments, plane):
    """u* on one edge, a roller and the exact tangential traction on another, sigma* n elsewhere."""
    body = body_polygon(PENTAGON, [HOLE])
    segs = ring_segments(body)
    normals = outward_normals(segs)
    stress = affine_stress(plane)
    outer = np.flatnonzero(segs[:, 1] == 0)
    fixed, roller, free = outer[0], outer[2], np.setdiff1d(np.arange(len(segs)), outer[[0, 2]])
    dirichlet = [Dirichlet(segs[[fixed]], "xy", affine), Dirichlet(segs[[roller]], "x", affine)]
    t_roller = traction_of(stress, normals[roller])
    neumann = [Neumann(segs[[roller]], traction=(0.0, t_roller[1]))]
    neumann += [Neumann(segs[[k]], traction=traction_of(stress, normals[k])) for k in free]
    assert np.any(segs[free, 1] == 1)                                  # the hole is loaded
    solved = solve(pentagon_problem(0.253, (0.0193, 0.0711), plane, dirichlet, neumann))
    assert all(len(e.piece) > 0 for e in solved.disc.supports + solved.disc.loads)
    assert_affine(solved, plane)


def test_patch_normal_pressure_on_hole(solve, ring_segments):
    """A hydrostatic state sigma* = -p I: pressure p on the hole, u* = -p/(2(lambda+mu)) x."""
    p = 3.7e4
    body = body_polygon(PENTAGON, [HOLE])
    segs = ring_segments(body)
    D = elastic_matrix(YOUNG, POISSON, "strain")
    bulk = D[0, 0] + D[0, 1]                    # sigma_xx = (lambda + 2 mu + lambda) eps
    eps = -p / bulk

    def exact(x):
        return eps * x

    outer, hole = segs[segs[:, 1] == 0], segs[segs[:, 1] == 1]
    problem = pentagon_problem(0.29, (0.011, 0.023), "strain",
                               [Dirichlet(outer, "xy", exact)], [Neumann(hole, pressure=p)])
    solved = solve(problem)
    xy, _, u = solved.vertex_values()
    assert np.abs(u - exact(xy)).max() < 1e-10 * np.abs(exact(xy)).max()
    s = solved.stress()
    assert np.abs(s - [-p, -p, 0.0]).max() < 1e-10 * p


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_bar_under_end_traction(solve, polyline_segments, plane):
    """Rollers on the left and bottom, traction t on the right: sigma_xx = t everywhere."""
    x0, y0, L, B = 0.0731, -0.0419, 5.0, 1.3
    t = 2.5e5
    E, nu = 3e7, 0.3
    left = polyline_segments([(x0, y0 + B), (x0, y0)])
    bottom = polyline_segments([(x0, y0), (x0 + L, y0)])
    right = polyline_segments([(x0 + L, y0), (x0 + L, y0 + B)])
    body = body_polygon([(x0, y0), (x0 + L, y0), (x0 + L, y0 + B), (x0, y0 + B)])
    problem = Problem(h=0.31, bodies=[body], body_material=np.array([0]),
                      materials=[MaterialData(E, nu)], plane=plane,
                      dirichlet=[Dirichlet(left, "x"), Dirichlet(bottom, "y")],
                      neumann=[Neumann(right, traction=(t, 0.0))])
    solved = solve(problem)
    s = solved.stress()
    assert np.abs(s - [t, 0.0, 0.0]).max() < 1e-10 * t
    # u = (t / E' (x - x0), -nu' t / E' (y - y0)), E' and nu' of the plane state
    Ep, nup = (E / (1 - nu**2), nu / (1 - nu)) if plane == "strain" else (E, nu)
    xy, _, u = solved.vertex_values()
    exact = np.stack([t / Ep * (xy[:, 0] - x0), -nup * t / Ep * (xy[:, 1] - y0)], -1)
    assert np.abs(u - exact).max() < 1e-10 * np.abs(exact).max()


def test_bar_under_end_pressure(solve, polyline_segments):
    """Clamped left end, normal pressure p on the right end: uniaxial -p away from the clamp."""
    x0, y0, L, B = 0.0, 0.0, 4.0, 1.0
    p = 1.0e5
    body = body_polygon([(x0, y0), (x0 + L, y0), (x0 + L, y0 + B), (x0, y0 + B)])
    problem = Problem(h=0.2, bodies=[body], body_material=np.array([0]),
                      materials=[MaterialData(2e7, 0.25)], origin=(0.0371, 0.0129),
                      dirichlet=[Dirichlet(polyline_segments([(x0, y0 + B), (x0, y0)]), "xy")],
                      neumann=[Neumann(polyline_segments([(x0 + L, y0), (x0 + L, y0 + B)]),
                                       pressure=p)])
    solved = solve(problem)
    # far from the fixed end (Saint-Venant) the stress is uniaxial compression -p
    c = solved.disc.pieces.centroid
    far = c[:, 0] > x0 + 2.5
    s = solved.stress(np.flatnonzero(far))
    assert np.abs(s[:, 0] + p).max() < 1e-3 * p
    assert np.abs(s[:, 1:]).max() < 1e-3 * p


# ---------------------------------------------------------------------------------------------
# Gravity column (laterally confined): u_y(y) = -(gamma / M)(H y - y^2 / 2)

COL_E, COL_NU, COL_GAMMA = 1e7, 0.3, 2e4
COL_M = COL_E * (1 - COL_NU) / ((1 + COL_NU) * (1 - 2 * COL_NU))


def column_problem(h, x0, y0, B=2.0, H=10.0, origin=(0.0, 0.0)) -> Problem:
    corners = [(x0, y0), (x0 + B, y0), (x0 + B, y0 + H), (x0, y0 + H)]
    seg = lambda a, b: np.array([[0.0, 0.0, *a, *b]])  # noqa: E731
    return Problem(h=h, bodies=[body_polygon(corners)], body_material=np.array([0]),
                   materials=[MaterialData(COL_E, COL_NU, COL_GAMMA)], origin=origin,
                   dirichlet=[Dirichlet(seg(corners[0], corners[1]), "xy"),
                              Dirichlet(seg(corners[1], corners[2]), "x"),
                              Dirichlet(seg(corners[3], corners[0]), "x")])


def column_exact(y_rel, H=10.0):
    return -(COL_GAMMA / COL_M) * (H * y_rel - 0.5 * y_rel**2)


def top_settlement(solved, x0, y0, B=2.0, H=10.0) -> float:
    top = np.array([[x0 + 0.5 * B, y0 + H]])
    return float(solved.u_at(top)[0, 1])


COLUMN_X0, COLUMN_Y0 = 0.013, 0.017


def test_gravity_column_profile(solve):
    """Settlement at the top within 1%, the profile and sigma_yy close to the exact ones."""
    H = 10.0
    solved = solve(column_problem(0.5, COLUMN_X0, COLUMN_Y0))
    exact_top = column_exact(H)
    top = top_settlement(solved, COLUMN_X0, COLUMN_Y0)
    assert abs(top - exact_top) < 0.01 * abs(exact_top)
    y = np.linspace(0.3, 9.7, 12)
    pts = np.stack([np.full_like(y, COLUMN_X0 + 0.77), COLUMN_Y0 + y], -1)
    u = solved.u_at(pts)
    assert np.abs(u[:, 1] - column_exact(y)).max() < 1e-3 * abs(exact_top)
    assert np.abs(u[:, 0]).max() < 1e-4 * abs(exact_top)
    # sigma_yy = -gamma (H - y) at the piece centroids, to O(h) of the base stress
    c = solved.disc.pieces.centroid
    s = solved.stress()
    sy_exact = -COL_GAMMA * (COLUMN_Y0 + H - c[:, 1])
    assert np.abs(s[:, 1] - sy_exact).max() < 0.1 * COL_GAMMA * H


def test_gravity_column_convergence(solve):
    """The top settlement converges at least at rate 1.8 (log-log least squares, 4 meshes)."""
    hs = np.array([1.0, 0.5, 0.25, 0.125])
    exact = column_exact(10.0)
    errors = np.array([abs(top_settlement(solve(column_problem(h, COLUMN_X0, COLUMN_Y0)),
                                          COLUMN_X0, COLUMN_Y0) - exact) / abs(exact)
                       for h in hs])
    rate = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert errors[1] < 1e-3
    assert np.all(np.diff(errors) < 0)
    assert rate >= 1.8, f"errors {errors}, rate {rate:.2f}"


# ---------------------------------------------------------------------------------------------
# Slivers: a boundary 1e-9 h from a grid line makes pieces of about 1e-9 of a triangle.

SLIVER = 1e-9
SLIVER_H = 0.5
SLIVER_X0, SLIVER_Y0 = 0.25, 0.5          # on a node column of the odd rows when ox = 0
TOP_ROW = 23                              # the row just below the top of the 10 m column


def sliver_origin(where: str, e: float) -> tuple[float, float]:
    """Grid origin that puts one side of the column e*h from a grid line (e = 0: on it).

    "base+": base e*h above row 0; "base-": below it; "top+"/"top-": the top e*h above/below
    row TOP_ROW; "left+"/"left-": the left side e*h right/left of the node column x = ox.
    The body stays where it is; the grid moves.
    """
    h, dy = SLIVER_H, SLIVER_H * SQRT3 / 2
    x0, y0 = SLIVER_X0, SLIVER_Y0
    sign = 1.0 if where.endswith("+") else -1.0
    if where.startswith("base"):
        return (0.0, y0 - sign * e * h)
    if where.startswith("top"):
        return (0.0, y0 + 10.0 - sign * e * h - TOP_ROW * dy)
    return (x0 - sign * e * h, 0.0)


def sliver_column(origin) -> Problem:
    return column_problem(SLIVER_H, SLIVER_X0, SLIVER_Y0, origin=origin)


def stress_error(solved) -> np.ndarray:
    """|sigma - sigma_exact| (per piece, max over components) / (gamma H) in the column."""
    c = solved.disc.pieces.centroid
    syy = -COL_GAMMA * (SLIVER_Y0 + 10.0 - c[:, 1])
    exact = np.stack([COL_NU / (1 - COL_NU) * syy, syy, 0 * syy], -1)
    return np.abs(solved.stress() - exact).max(axis=1) / (COL_GAMMA * 10.0)


@pytest.mark.parametrize("where", ["base+", "base-", "top+", "top-", "left+", "left-"])
def test_slivers_are_finite_and_accurate(solve, where):
    """The same grid as the reference, moved by 1e-9 h: the same answer, no blow-up."""
    reference = solve(sliver_column(sliver_origin(where, 0.0)))
    solved = solve(sliver_column(sliver_origin(where, SLIVER)))
    rel_area = solved.disc.pieces.area / solved.disc.grid.triangle_area
    if where in ("base-", "top+"):     # the body pokes 1e-9 h over a row: slivers inside it
        assert 1e-10 < rel_area.min() < 1e-8
    assert np.all(np.isfinite(solved.piece_u))
    assert solved.solution.residual < 1e-10
    ref = top_settlement(reference, SLIVER_X0, SLIVER_Y0)
    top = top_settlement(solved, SLIVER_X0, SLIVER_Y0)
    assert abs(top - ref) < 1e-6 * abs(ref), (top, ref)
    # every piece, slivers included, keeps a stress close to the exact one (a sliver on a weak
    # cover takes its neighbours' strain through the ghost penalty: within O(h) of the exact)
    assert stress_error(solved).max() < 0.03
    _, _, u = solved.vertex_values()
    assert np.abs(u).max() < 1.01 * abs(column_exact(10.0))


def test_sliver_corner_stress_bounded_base_and_side(solve):
    """Base 1e-9 h below a row and left side 1e-9 h left of a node column at once."""
    h = SLIVER_H
    origin = (SLIVER_X0 + SLIVER * h, SLIVER_Y0 + SLIVER * h)
    solved = solve(column_problem(h, SLIVER_X0, SLIVER_Y0, origin=origin))
    assert solved.solution.residual < 1e-10
    assert stress_error(solved).max() < 0.03
    exact = column_exact(10.0)
    assert abs(top_settlement(solved, SLIVER_X0, SLIVER_Y0) / exact - 1) < 1e-3


def test_sliver_corner_at_a_supported_wall(solve):
    """Top 1e-4 h above a row and the roller wall through a node of that row: the corner piece
    at the wall (6.7e-9 of a triangle) must still carry a stress close to the exact one. Its
    cover lives on slivers only; without the ghost penalty the corner's stress error was
    1.65 gamma H (and grows as the corner shrinks)."""
    solved = solve(sliver_column(sliver_origin("top+", 1e-4)))
    rel_area = solved.disc.pieces.area / solved.disc.grid.triangle_area
    assert rel_area.min() > 1e-9
    assert stress_error(solved).max() < 0.05


# ---------------------------------------------------------------------------------------------
# A body whose sides run along the grid's lines (0 and 60 degrees), exactly or 1e-9 h off them.

TRAP_H = 0.4


def grid_trapezoid(e_base: float, e_left: float, e_right: float, e_top: float,
                   n: int = 10, rows: int = 6):
    """Base on row 0, left side on the 60-degree line through node (0, 0), right side on the
    120-degree line through node (n, 0), top on row ``rows``; each side moved outwards by e*h."""
    h, dy = TRAP_H, TRAP_H * SQRT3 / 2
    lines = [(np.array([0.0, -1.0]), e_base * h),                     # outward normal, offset
             (np.array([SQRT3 / 2, 0.5]), SQRT3 / 2 * n * h + e_right * h),
             (np.array([0.0, 1.0]), rows * dy + e_top * h),
             (np.array([-SQRT3 / 2, 0.5]), e_left * h)]
    corners = []
    for k in range(4):
        (n1, c1), (n2, c2) = lines[k - 1], lines[k]
        corners.append(tuple(np.linalg.solve(np.array([n1, n2]), [c1, c2])))
    return body_polygon(corners)


def trapezoid_patch(solve, ring_segments, body, variant: str):
    segs = ring_segments(body)
    normals = outward_normals(segs)
    stress = affine_stress("strain")
    if variant == "dirichlet":
        dirichlet, neumann = [Dirichlet(segs, "xy", affine)], []
    else:   # base and left side held, tractions on the right side and the top
        held = (normals[:, 1] < -0.9) | (normals[:, 0] < -0.8)
        dirichlet = [Dirichlet(segs[held], "xy", affine)]
        neumann = [Neumann(segs[[k]], traction=traction_of(stress, normals[k]))
                   for k in np.flatnonzero(~held)]
    problem = Problem(h=TRAP_H, bodies=[body], body_material=np.array([0]),
                      materials=[MaterialData(YOUNG, POISSON, 0.0)],
                      dirichlet=dirichlet, neumann=neumann)
    solved = solve(problem)
    # every bit of the boundary is found as piece edges of the support or the loads
    length = sum(e.length.sum() for e in solved.disc.supports + solved.disc.loads)
    assert np.isclose(length, body.exterior.length, rtol=1e-9), (length, body.exterior.length)
    return solved


@pytest.mark.parametrize("variant", ["dirichlet", "mixed"])
@pytest.mark.parametrize("offsets", [(SLIVER, SLIVER, -SLIVER, SLIVER),
                                     (-SLIVER, -SLIVER, SLIVER, -SLIVER),
                                     (SLIVER, SLIVER, SLIVER, SLIVER)],
                         ids=["slivers-in", "slivers-out", "slivers-all-sides"])
def test_patch_with_slivers_along_grid_lines(solve, ring_segments, offsets, variant):
    """Sides 1e-9 h off the grid lines: pieces of ~2e-9 of a triangle along the boundary.

    The covers held only by a sliver on a traction side make the matrix ill-conditioned
    (~1e9 worse): the patch test then holds to about 1e-9 instead of 1e-15.
    """
    body = grid_trapezoid(*offsets)
    solved = trapezoid_patch(solve, ring_segments, body, variant)
    rel_area = solved.disc.pieces.area / solved.disc.grid.triangle_area
    assert rel_area.min() < 1e-8
    tol = 1e-10 if variant == "dirichlet" else 1e-8
    xy, _, u = solved.vertex_values()
    assert np.abs(u - affine(xy)).max() < tol * np.abs(affine(xy)).max()
    err_s = np.abs(solved.stress() - affine_stress("strain")).max(axis=1)
    err_s /= np.abs(affine_stress("strain")).max()
    assert err_s[rel_area > 1e-6].max() < tol
    assert err_s.max() < 1e-4                     # round-off over a 2e-9 sliver


@pytest.mark.parametrize("variant", ["dirichlet", "mixed"])
def test_patch_with_sides_on_grid_lines(solve, ring_segments, variant):
    """Sides exactly on the grid lines (no slivers at all): the patch test must still hold."""
    solved = trapezoid_patch(solve, ring_segments, grid_trapezoid(0.0, 0.0, 0.0, 0.0), variant)
    xy, _, u = solved.vertex_values()
    assert np.abs(u - affine(xy)).max() < 1e-10 * np.abs(affine(xy)).max()
