"""Problems of the reference set (BENCHMARKS.md), built as plain pmm Problems.

Each builder takes the mesh size h first and places the body off the grid (a generic origin), so
the boundaries cut the math triangles into pieces of every shape. Other modules (the benchmark
cases, the stability cases, the tests) build their problems here: one way to build each.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from ..problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon
from . import exact

#: the grid origin as a fraction of h: no grid node or edge on a benchmark's lines
ORIGIN = (0.1371, 0.2913)


def generic_origin(h: float) -> tuple[float, float]:
    return (ORIGIN[0] * h, ORIGIN[1] * h)


def segment(p, q, body: int = 0, ring: int = 0) -> np.ndarray:
    """One boundary segment (1, 6) [body, ring, x0, y0, x1, y1]."""
    return np.array([[float(body), float(ring), p[0], p[1], q[0], q[1]]])


def polyline(points, body: int = 0, ring: int = 0) -> np.ndarray:
    """The segments (k, 6) of an open polyline."""
    p = np.asarray(points, float)
    k = len(p) - 1
    return np.hstack([np.tile([float(body), float(ring)], (k, 1)), p[:-1], p[1:]])


def arc(radius: float, start_deg: float, end_deg: float, n: int) -> np.ndarray:
    """n + 1 points on a circular arc about the origin (vertices exactly on the circle)."""
    t = np.radians(np.linspace(start_deg, end_deg, n + 1))
    return radius * np.stack([np.cos(t), np.sin(t)], -1)


# -- elasticity ---------------------------------------------------------------------------------

COLUMN = dict(E=1.0e7, nu=0.3, gamma=2.0e4, B=2.0, H=10.0)


def column(h: float, E: float = COLUMN["E"], nu: float = COLUMN["nu"],
           gamma: float = COLUMN["gamma"], B: float = COLUMN["B"], H: float = COLUMN["H"],
           corner=(0.013, 0.017), origin=None, plane: str = "strain") -> Problem:
    """Laterally confined gravity column (BENCHMARKS 2): base fixed, rollers on both sides."""
    x0, y0 = corner
    c = [(x0, y0), (x0 + B, y0), (x0 + B, y0 + H), (x0, y0 + H)]
    return Problem(h=h, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu, gamma)], plane=plane,
                   origin=generic_origin(h) if origin is None else tuple(origin),
                   dirichlet=[Dirichlet(segment(c[0], c[1]), "xy"),
                              Dirichlet(segment(c[1], c[2]), "x"),
                              Dirichlet(segment(c[3], c[0]), "x")])


def column_top(corner=(0.013, 0.017), B: float = COLUMN["B"], H: float = COLUMN["H"]):
    """The middle of the column's top."""
    return np.array([corner[0] + 0.5 * B, corner[1] + H])


KIRSCH = dict(E=2.0e7, nu=0.3, p=1.0e4, a=1.0, L=4.0, arc_segments=256)


def kirsch(h: float, a: float = KIRSCH["a"], L: float = KIRSCH["L"], p: float = KIRSCH["p"],
           E: float = KIRSCH["E"], nu: float = KIRSCH["nu"],
           n_arc: int = KIRSCH["arc_segments"]) -> Problem:
    """Quarter of a plate with a circular hole (BENCHMARKS 4): symmetry rollers on the axes, the
    exact Kirsch displacement on the two outer sides, the hole free (plane strain)."""
    hole = arc(a, 90.0, 0.0, n_arc)
    ring = [*hole, (L, 0.0), (L, L), (0.0, L)]
    field = lambda x: exact.kirsch_displacement(x, a, p, E, nu, "strain")  # noqa: E731
    return Problem(h=h, bodies=[body_polygon(ring)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu)], origin=generic_origin(h),
                   dirichlet=[Dirichlet(segment((a, 0.0), (L, 0.0)), "y"),
                              Dirichlet(segment((0.0, L), (0.0, a)), "x"),
                              Dirichlet(polyline([(L, 0.0), (L, L), (0.0, L)]), "xy", field)])


LAME = dict(E=2.0e7, nu=0.3, a=1.0, b=2.0, p_in=1.0e5, arc_segments=256)


def lame(h: float, a: float = LAME["a"], b: float = LAME["b"], p_in: float = LAME["p_in"],
         E: float = LAME["E"], nu: float = LAME["nu"], n_arc: int = LAME["arc_segments"]) -> Problem:
    """Quarter of a thick cylinder under inner pressure (BENCHMARKS 5): rollers on the axes."""
    inner, outer = arc(a, 0.0, 90.0, n_arc), arc(b, 0.0, 90.0, n_arc)
    ring = [*outer, *inner[::-1]]
    return Problem(h=h, bodies=[body_polygon(ring)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu)], origin=generic_origin(h),
                   dirichlet=[Dirichlet(segment((a, 0.0), (b, 0.0)), "y"),
                              Dirichlet(segment((0.0, b), (0.0, a)), "x")],
                   neumann=[Neumann(polyline(inner[::-1]), pressure=p_in)])


TIMOSHENKO = dict(L=48.0, D=12.0, P=1000.0, E=3.0e7, nu=0.3, end_segments=48)


def timoshenko(h: float, L: float = TIMOSHENKO["L"], D: float = TIMOSHENKO["D"],
               P: float = TIMOSHENKO["P"], E: float = TIMOSHENKO["E"],
               nu: float = TIMOSHENKO["nu"], plane: str = "stress",
               n_end: int = TIMOSHENKO["end_segments"]) -> Problem:
    """Cantilever with parabolic end shear (BENCHMARKS 3): the exact displacement at x = 0, the
    exact end traction at x = L (its mean over each of n_end segments), faces free."""
    y = np.linspace(-D / 2, D / 2, n_end + 1)
    # the loaded end has a vertex at every segment end: a load acts on the piece edges that
    # lie on its segment, so the pieces must break where the traction steps
    c = [(0.0, -D / 2), *[(L, yk) for yk in y], (0.0, D / 2)]
    field = lambda x: exact.timoshenko_displacement(x, L, D, P, E, nu, plane)  # noqa: E731
    I = D**3 / 12
    # mean of P / (2 I) (D^2/4 - y^2) over [y0, y1]
    prim = P / (2 * I) * (D**2 / 4 * y - y**3 / 3)
    mean = np.diff(prim) / np.diff(y)
    loads = [Neumann(segment((L, y0), (L, y1)), traction=(0.0, float(t)))
             for y0, y1, t in zip(y[:-1], y[1:], mean)]
    return Problem(h=h, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu)], plane=plane, origin=generic_origin(h),
                   dirichlet=[Dirichlet(segment(c[-1], c[0]), "xy", field)], neumann=loads)


# -- cracks -------------------------------------------------------------------------------------

GRIFFITH = dict(E=1.0e4, nu=0.25, p=1.0, a=1.0, half_width=10.0)
GRIFFITH_CENTRE = (0.0123, 0.0345)        # off the grid's lines at every benchmark h
#: traction segments per side of a cracked plate loaded by the exact infinite-plate field
PLATE_SIDE_SEGMENTS = 40


def cracked_plate(h: float, a: float, beta_deg: float, remote, pressure: float, half_width: float,
                  E: float, nu: float, centre=(0.0, 0.0), origin=None,
                  n_side: int = PLATE_SIDE_SEGMENTS, uniform=(0.0, 0.0, 0.0)) -> Problem:
    """A square plate [-w, w]^2 with one straight crack, its sides loaded by the tractions of the
    exact infinite-plate field (``exact.crack_plate_stress``, the mean of each of n_side
    segments a side), plus a ``uniform`` stress (one a closed crack carries), so the plate stands
    for the infinite one: no finite-width effect. One short
    fixed segment at the middle of the base removes the rigid motions."""
    w = half_width
    beta = np.radians(beta_deg)
    t = np.array([np.cos(beta), np.sin(beta)])
    ctr = np.asarray(centre, float)
    corners = np.array([(-w, -w), (w, -w), (w, w), (-w, w)])
    s = np.linspace(0.0, 1.0, n_side + 1)[:-1]
    ring = np.concatenate([p + s[:, None] * (q - p) for p, q in zip(corners, np.roll(corners, -1, 0))])
    nxt = np.roll(ring, -1, 0)
    d = nxt - ring
    normal = np.stack([d[:, 1], -d[:, 0]], -1) / np.linalg.norm(d, axis=1)[:, None]
    gauss = 0.5 + 0.5 * np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
    wts = np.array([5.0, 8.0, 5.0]) / 18.0
    sig = sum(wk * exact.crack_plate_stress(ring + gk * d, ctr, beta, a, remote, pressure)
              for gk, wk in zip(gauss, wts)) + np.asarray(uniform, float)
    trac = np.stack([sig[:, 0] * normal[:, 0] + sig[:, 2] * normal[:, 1],
                     sig[:, 2] * normal[:, 0] + sig[:, 1] * normal[:, 1]], -1)
    loads = [Neumann(segment(p, q), traction=(float(tx), float(ty)))
             for p, q, (tx, ty) in zip(ring, nxt, trac)]
    return Problem(h=h, bodies=[body_polygon(ring)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu, tensile_strength=1.0)],
                   origin=generic_origin(h) if origin is None else tuple(origin),
                   cracks=[CrackData(np.array([ctr - a * t, ctr + a * t]), pressure=pressure)],
                   dirichlet=[Dirichlet(segment((-0.5, -w), (0.5, -w)), "xy")], neumann=loads)


def griffith(h: float, a: float = GRIFFITH["a"], p: float = GRIFFITH["p"],
             half_width: float = GRIFFITH["half_width"], E: float = GRIFFITH["E"],
             nu: float = GRIFFITH["nu"], centre=GRIFFITH_CENTRE, origin=None) -> Problem:
    """Pressurized Griffith crack of half length a along x (BENCHMARKS 6), in a plate that stands
    for the infinite one."""
    return cracked_plate(h, a, 0.0, (0.0, 0.0, 0.0), p, half_width, E, nu, centre, origin)


EDGE = dict(E=1.0e7, nu=0.3, s=1.0e4, W=1.0, height=2.0, ratio=0.5, y0=0.0037)
#: Brown-Srawley's F (long strips) holds for EDGE's strip of height 2 W with free ends: body-fitted
#: P1 graded to the tip (``fem_p1.edge_crack_K``, n = 120, 200, 300, 400 with first steps 5e-4,
#: 2e-4, 1e-4, 5e-5 W) gives K_I 1.28, 0.60, 0.36, 0.25 % below it (Tada's F: 0.09 % below), and
#: heights 4, 8, 12 W change K_I by 0.04 % (n = 200).


def edge_crack(h: float, ratio: float = EDGE["ratio"], W: float = EDGE["W"],
               height: float = EDGE["height"], s: float = EDGE["s"],
               y0: float = EDGE["y0"]) -> Problem:
    """Edge crack of depth ratio W from (0, y0) in a strip under end tension s (BENCHMARKS 7);
    supports that only remove the rigid motions of the symmetric field."""
    a = ratio * W
    yb, yt, xc = y0 - height / 2, y0 + height / 2, W / 2
    body = body_polygon([(0, yb), (W, yb), (W, yt), (0, yt)])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(EDGE["E"], EDGE["nu"], tensile_strength=1.0e3)],
                   origin=generic_origin(h),
                   cracks=[CrackData(np.array([[0.0, y0], [a, y0]]))],
                   dirichlet=[Dirichlet(segment((xc - h, yb), (xc + h, yb)), "x"),
                              Dirichlet(segment((xc + h, yt), (xc - h, yt)), "x"),
                              Dirichlet(segment((W, y0 - h), (W, y0 + h)), "y")],
                   neumann=[Neumann(segment((W, yt), (0, yt)), traction=(0.0, s)),
                            Neumann(segment((0, yb), (W, yb)), traction=(0.0, -s))])


INCLINED = dict(E=2.0e7, nu=0.3, s=1.0e4, a=1.0, half_width=10.0, beta_deg=45.0,
                centre=(0.0123, 0.0071))


def inclined_crack(h: float, beta_deg: float = INCLINED["beta_deg"], a: float = INCLINED["a"],
                   half_width: float = INCLINED["half_width"], s: float = INCLINED["s"]) -> Problem:
    """Centre crack at beta from x under remote tension s along y (BENCHMARKS 8), in a plate that
    stands for the infinite one."""
    return cracked_plate(h, a, beta_deg, (0.0, s, 0.0), 0.0, half_width, INCLINED["E"],
                         INCLINED["nu"], INCLINED["centre"])


HYDRO = dict(E=1.0e7, nu=0.2, gamma=2.0e4, gamma_w=9810.0, a=1.0, B=10.0, H=8.0)
#: K_I of HYDRO's 10 a x 8 a confined body over Tada's half-space value (0.683): the rollers at
#: 5 a either side and the fixed base at 8 a shield the crack. Body-fitted P1 finite elements
#: graded to the tip (``fem_p1.hydro_edge_crack_K``, n = 120, 200, 300, 400 with first steps
#: 5e-4, 2e-4, 1e-4, 5e-5 a) give 0.9445, 0.9479, 0.9491, 0.9497 of 0.683 for this body, and
#: 0.9925, 0.9982, 0.9983 (n = 120, 300, 400) for an 80 a x 80 a one: 0.950 +- 0.001.
HYDRO_BODY_FACTOR = 0.950


def hydro_edge_crack(h: float, a: float = HYDRO["a"], B: float = HYDRO["B"], H: float = HYDRO["H"],
                     gamma: float = HYDRO["gamma"], nu: float = HYDRO["nu"]) -> Problem:
    """A confined body under gravity, a vertical edge crack of depth a from the middle of its
    surface, water standing to the surface in the crack (BENCHMARKS 19)."""
    x0, y0 = 0.0, -H
    c = [(x0, y0), (x0 + B, y0), (x0 + B, 0.0), (x0, 0.0)]
    xc = x0 + B / 2 + 0.0123
    return Problem(h=h, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(HYDRO["E"], nu, gamma, tensile_strength=1.0)],
                   origin=generic_origin(h),
                   cracks=[CrackData(np.array([(xc, 0.0), (xc, -a)]), water=True)],
                   water_level=0.0, water_unit_weight=HYDRO["gamma_w"],
                   dirichlet=[Dirichlet(segment(c[0], c[1]), "xy"),
                              Dirichlet(segment(c[1], c[2]), "x"),
                              Dirichlet(segment(c[3], c[0]), "x")])


FRICTION = dict(E=1.0e7, nu=0.3, sigma=1.0e5, tau=4.0e4, phi_deg=20.0, cohesion=0.0, a=1.0,
                half_width=4.0, centre=(0.0123, 0.0345))


def friction_driving_shear() -> float:
    """tau - c - mu sigma_n: the shear the friction leaves to slide the closed crack."""
    F = FRICTION
    return max(F["tau"] - F["cohesion"] - np.tan(np.radians(F["phi_deg"])) * F["sigma"], 0.0)


def sheared_crack(h: float, a: float = FRICTION["a"],
                  half_width: float = FRICTION["half_width"]) -> Problem:
    """A closed horizontal crack under sigma_xx = sigma_yy = -sigma and shear tau with Coulomb
    friction (BENCHMARKS 12): the exact infinite-plate field on the sides, which is the uniform
    field plus a mode II crack driven by tau - c - mu sigma_n (the faces carry c + mu sigma)."""
    F = FRICTION
    t_eff = friction_driving_shear()
    plate = cracked_plate(h, a, 0.0, (0.0, 0.0, t_eff), 0.0, half_width, F["E"], F["nu"],
                          F["centre"], uniform=(-F["sigma"], -F["sigma"], F["tau"] - t_eff))
    # the held base segment takes the displacement of the remote field: held at zero it would
    # stop the plate's strain (1e-2) along its metre, and the stress that grips it reaches
    # the crack (the faces carried 0.5 % less than sigma at every h, the slip 5 % more)
    (held,) = plate.dirichlet
    remote = uniform_displacement((-F["sigma"], -F["sigma"], F["tau"]), F["E"], F["nu"],
                                  (0.0, -half_width))
    return replace(plate, dirichlet=[Dirichlet(held.segments, "xy", remote)])


def uniform_displacement(stress, E: float, nu: float, about) -> Callable:
    """u(x) (m, 2) of a uniform plane-strain stress (xx, yy, xy), zero with no rotation at
    the point ``about``."""
    sxx, syy, sxy = stress
    exx = (1 + nu) / E * ((1 - nu) * sxx - nu * syy)
    eyy = (1 + nu) / E * ((1 - nu) * syy - nu * sxx)
    half_gamma = (1 + nu) / E * sxy
    ref = np.asarray(about, float)

    def field(x: np.ndarray) -> np.ndarray:
        d = np.asarray(x, float) - ref
        return np.stack([exx * d[:, 0] + half_gamma * d[:, 1],
                         eyy * d[:, 1] + half_gamma * d[:, 0]], -1)
    return field


# -- extremes -----------------------------------------------------------------------------------

def stacked(h: float, E_bottom: float, E_top: float, p: float = 1.0e5, nu: float = 0.3,
            corner=(0.011, 0.017), width: float = 2.0, height: float = 1.0) -> Problem:
    """Two bodies stacked on y = y0 + height, touching only by contact: base held in y, every
    side held in x, pressure p on top; uniform sigma_yy = -p in both (BENCHMARKS 13)."""
    x0, y0 = corner
    ym, y1 = y0 + height, y0 + 2 * height
    x1 = x0 + width
    bodies = [body_polygon([(x0, y0), (x1, y0), (x1, ym), (x0, ym)]),
              body_polygon([(x0, ym), (x1, ym), (x1, y1), (x0, y1)])]
    sides = np.vstack([segment((x0, y0), (x0, ym), 0), segment((x1, y0), (x1, ym), 0),
                       segment((x0, ym), (x0, y1), 1), segment((x1, ym), (x1, y1), 1)])
    return Problem(h=h, bodies=bodies, body_material=np.array([0, 1]),
                   materials=[MaterialData(E_bottom, nu), MaterialData(E_top, nu)],
                   origin=generic_origin(h),
                   dirichlet=[Dirichlet(segment((x0, y0), (x1, y0), 0), "y"),
                              Dirichlet(sides, "x")],
                   neumann=[Neumann(segment((x1, y1), (x0, y1), 1), pressure=p)])


def bar(h: float, L: float, Bw: float, t: float, E: float = 3.0e7, nu: float = 0.3,
        corner=(0.0731, -0.0419), plane: str = "strain") -> Problem:
    """A bar with rollers on its left end and its base and the traction t on its right end:
    sigma_xx = t everywhere."""
    x0, y0 = corner
    c = [(x0, y0), (x0 + L, y0), (x0 + L, y0 + Bw), (x0, y0 + Bw)]
    return Problem(h=h, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(E, nu)], plane=plane, origin=generic_origin(h),
                   dirichlet=[Dirichlet(segment(c[3], c[0]), "x"),
                              Dirichlet(segment(c[0], c[1]), "y")],
                   neumann=[Neumann(segment(c[1], c[2]), traction=(t, 0.0))])


# -- dynamics: scene texts (the dynamic stage runs a Scene) ---------------------------------------

G = 9.81


def _xy(points) -> str:
    return ", ".join(f"[{p[0]!r}, {p[1]!r}]" for p in points)


def free_body_scene(dynamic: str = 'dynamic = "on"') -> str:
    """An unsupported 2 x 1.2 body falling from rest for 0.5 s in steps of 10 ms."""
    return f"""
[scene]
name = "fall"
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.25
unit_weight = 2.0e4
[domain]
boundary = [[0.1, 0.1], [2.1, 0.1], [2.1, 1.3], [0.1, 1.3]]
[analysis]
static = false
{dynamic}
[dynamic]
duration = 0.5
time_step = 0.01
[output]
every = 10
[[probes]]
name = "c"
point = [1.0, 0.7]
"""


DYNAMIC_COLUMN = dict(H=10.0, E=1.0e7, nu=0.25, gamma=19620.0, h=0.5)


def column_constants(H: float = DYNAMIC_COLUMN["H"], E: float = DYNAMIC_COLUMN["E"],
                     nu: float = DYNAMIC_COLUMN["nu"], gamma: float = DYNAMIC_COLUMN["gamma"]):
    """(P-wave modulus M, first period T = 4 H / c, static settlement gamma H^2 / (2 M)) of the
    confined column (BENCHMARKS 16-18)."""
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    return M, 4 * H / np.sqrt(M / (gamma / G)), gamma * H**2 / (2 * M)


def column_scene(duration: float, dt: float, every: int, beta: float = 0.25, gamma: float = 0.5,
                 h: float = DYNAMIC_COLUMN["h"], width: float = 1.0,
                 height: float = DYNAMIC_COLUMN["H"], young: float = DYNAMIC_COLUMN["E"],
                 origin=None, blocks: int = 1) -> str:
    """The laterally confined column width x height under gravity applied at t = 0, no static
    stage (BENCHMARKS 16-18); a probe "top" at the middle of its top. ``blocks`` = 2 cuts it
    at half its height into two bodies stacked in contact (friction 30 degrees)."""
    C = DYNAMIC_COLUMN
    W, H = width, height
    if blocks == 1:
        bodies = f"[domain]\nboundary = [[0.0, 0.0], [{W!r}, 0.0], [{W!r}, {H!r}], [0.0, {H!r}]]\n"
    elif blocks == 2:
        m = H / 2
        bodies = (f'[[bodies]]\nname = "lower"\nboundary = [[0.0, 0.0], [{W!r}, 0.0], '
                  f'[{W!r}, {m!r}], [0.0, {m!r}]]\n'
                  f'[[bodies]]\nname = "upper"\nboundary = [[0.0, {m!r}], [{W!r}, {m!r}], '
                  f'[{W!r}, {H!r}], [0.0, {H!r}]]\n[joints]\nfriction_angle = 30.0\n')
    else:
        raise ValueError(f"blocks = {blocks}: 1 or 2")
    mesh_origin = "" if origin is None else f"origin = [{origin[0]!r}, {origin[1]!r}]\n"
    return f"""
[scene]
name = "column"
[mesh]
size = {h!r}
{mesh_origin}[material]
young = {young!r}
poisson = {C["nu"]!r}
unit_weight = {C["gamma"]!r}
{bodies}[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
fix = "xy"
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
beta = {beta!r}
gamma = {gamma!r}
[output]
every = {every}
[[probes]]
name = "top"
point = [{W / 2!r}, {H!r}]
"""


INCLINE_ALPHA = np.radians(30.0)
INCLINE_S_UP = np.array([np.cos(INCLINE_ALPHA), np.sin(INCLINE_ALPHA)])
INCLINE_N_UP = np.array([-np.sin(INCLINE_ALPHA), np.cos(INCLINE_ALPHA)])


def incline_scene(phi: float, analysis: str = 'static = false\ndynamic = "on"', blocks: int = 1,
                  duration: float = 1.0, dt: float = 0.02, every: int = 25) -> str:
    """Blocks 1 m x 0.6 m (E = 1e7) on a stiff 30 degree incline (E = 1e9) held at its bottom
    (BENCHMARKS 10, 11); probes just above the interface in the (first) block and just below
    it in the base."""
    L, b = 6.0, 0.5
    o = np.array([0.013, 0.021])
    A, B = o + [0.0, b], o + [L, b + L * np.tan(INCLINE_ALPHA)]
    P0 = A + 0.62 * (B - A)
    S, N = INCLINE_S_UP, INCLINE_N_UP
    bodies = []
    for k in range(blocks):
        p, q = P0 + k * S, P0 + (k + 1) * S
        bodies.append(f"""[[bodies]]
name = "block{k}"
material = "block"
boundary = [{_xy([p, q, q + 0.6 * N, p + 0.6 * N])}]
""")
    c = P0 + 0.5 * S
    return f"""
[scene]
name = "incline"
[mesh]
size = 0.3
[materials.rock]
young = 1.0e9
poisson = 0.3
unit_weight = 2.0e4
[materials.block]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "rock"
boundary = [{_xy([o, o + [L, 0.0], B, A])}]
{"".join(bodies)}
[[supports]]
side = "bottom"
[joints]
friction_angle = {phi!r}
[analysis]
{analysis}
[dynamic]
duration = {duration!r}
time_step = {dt!r}
beta = 0.5
gamma = 1.0
[output]
every = {every}
[[probes]]
name = "block"
point = [{_xy([c + 0.05 * N])[1:-1]}]
[[probes]]
name = "base"
point = [{_xy([c - 0.05 * N])[1:-1]}]
"""


def train_scene(phi_lower: float, phi_upper: float, dt: float = 0.02, duration: float = 1.0,
                every: int = 25) -> str:
    """BENCHMARKS 11: incline_scene's two blocks, the lower one ("block0") on the incline with
    phi_lower ([joints]), the upper one ("block1", behind it up the slope) with phi_upper
    ([[interfaces]]); the face between the blocks frictionless, as the closed form takes it
    (with phi_lower there its shear moves weight from one block to the other: d(1 s) 1.3 %
    short at 25 / 15 degrees); a probe "upper" just above the interface in the upper block."""
    L, b, o = 6.0, 0.5, np.array([0.013, 0.021])
    A, B = o + [0.0, b], o + [L, b + L * np.tan(INCLINE_ALPHA)]
    c = A + 0.62 * (B - A) + 1.5 * INCLINE_S_UP
    return incline_scene(phi_lower, blocks=2, duration=duration, dt=dt, every=every) + f"""
[[interfaces]]
bodies = ["base", "block1"]
friction_angle = {phi_upper!r}
[[interfaces]]
bodies = ["block0", "block1"]
friction_angle = 0.0
[[probes]]
name = "upper"
point = [{_xy([c + 0.05 * INCLINE_N_UP])[1:-1]}]
"""


def train_acceleration(phi_lower: float, phi_upper: float) -> float:
    """The common acceleration of two equal blocks in a train on the incline:
    g [sin a - cos a (tan phi_lower + tan phi_upper) / 2]."""
    tan = (np.tan(np.radians(phi_lower)) + np.tan(np.radians(phi_upper))) / 2
    return G * (np.sin(INCLINE_ALPHA) - np.cos(INCLINE_ALPHA) * tan)


def train_slides(history: np.ndarray) -> np.ndarray:
    """(rows, 2): the slide of the lower and of the upper block of ``train_scene`` relative to
    the base, down the slope, per row of its probe history (time, then block, base, upper)."""
    return np.stack([incline_slide(history),
                     -((history[:, 11:13] - history[:, 6:8]) @ INCLINE_S_UP)], axis=1)


def incline_slide(history: np.ndarray) -> np.ndarray:
    """Displacement of the block relative to the base, down the slope, per row of the probe
    history (time, then ux, uy, sxx, syy, sxy of "block", then of "base")."""
    return -((history[:, 1:3] - history[:, 6:8]) @ INCLINE_S_UP)


def incline_sliding(phi: float, t: float = 1.0) -> float:
    """The slide of a block from rest on the incline: g (sin a - cos a tan phi) t^2 / 2."""
    return G * (np.sin(INCLINE_ALPHA) - np.cos(INCLINE_ALPHA) * np.tan(np.radians(phi))) * t**2 / 2


# -- slopes: limit equilibrium -------------------------------------------------------------------

#: Priest's planar failure with a water-filled tension crack (BENCHMARKS 14): FS = 1.049
PRIEST = dict(H=30.0, psi_f=60.0, psi_p=30.0, z=15.0, z_w=3.75, c=20e3, phi=30.0, gamma=25e3,
              gamma_w=9810.0)


def priest_slope():
    """(mass polygon, sliding surface: crack mouth, crack bottom, toe, split at the water level;
    its water pressure per vertex) of Priest's example, the slope facing +x, for
    pmm.stability.factor_of_safety."""
    from ..stability import crack_then_drain, split_at_level

    P = PRIEST
    H, z = P["H"], P["z"]
    toe, crest = np.array([0.0, 0.0]), np.array([-H / np.tan(np.radians(P["psi_f"])), H])
    xb = -(H - z) / np.tan(np.radians(P["psi_p"]))
    mouth, bottom = np.array([xb, H]), np.array([xb, H - z])
    level = H - z + P["z_w"]
    surface, = split_at_level(np.array([mouth, bottom, toe]), level)
    return (np.array([toe, crest, mouth, bottom]), surface,
            crack_then_drain(surface, 2, level, P["gamma_w"]))


# -- crack paths ---------------------------------------------------------------------------------

#: BENCHMARKS 9's plate with two holes and two edge cracks (Bittencourt et al. 1996): 20 x 10,
#: holes r = 2 at (3, 7) and (17, 3), cracks of length 1 from (0, 2.85) and (20, 7.15), the
#: bottom fixed, the top displaced, MTS steps of da = 1; point-symmetric about (10, 5)
TWO_HOLES = dict(W=20.0, Hp=10.0, r=2.0, holes=((3.0, 7.0), (17.0, 3.0)), a=1.0,
                 mouths=((0.0, 2.85), (20.0, 7.15)), da=1.0, E=2.0e11, nu=0.3, d=1.0e-3,
                 strength=1.0e6, hole_sides=48)


def plate_two_holes_scene(h: float, method: str = "interaction_integral",
                          max_events: int = 50) -> str:
    """The two-holes plate as a scene (TOML text) on a generic grid origin: the grid is not
    point-symmetric about the centre, so the paths' asymmetry is the discretization's."""
    P = TWO_HOLES
    t = np.linspace(0.0, 2 * np.pi, P["hole_sides"], endpoint=False)
    rings = [np.stack([cx + P["r"] * np.cos(t), cy + P["r"] * np.sin(t)], 1)
             for cx, cy in P["holes"]]
    (x0, y0), (x1, y1) = P["mouths"]
    ox, oy = generic_origin(h)
    return f"""
[scene]
name = "plate_two_holes"
plane = "stress"
gravity = 0.0
[mesh]
size = {h!r}
origin = [{ox!r}, {oy!r}]
[material]
young = {P["E"]!r}
poisson = {P["nu"]!r}
tensile_strength = {P["strength"]!r}
[domain]
boundary = [[0, 0], [{P["W"]!r}, 0], [{P["W"]!r}, {P["Hp"]!r}], [0, {P["Hp"]!r}]]
holes = [[{_xy(rings[0])}], [{_xy(rings[1])}]]
[[cracks]]
points = [[{x0!r}, {y0!r}], [{x0 + P["a"]!r}, {y0!r}]]
[[cracks]]
points = [[{x1!r}, {y1!r}], [{x1 - P["a"]!r}, {y1!r}]]
[[supports]]
side = "bottom"
[[supports]]
side = "top"
displacement = [0.0, {P["d"]!r}]
[fracture]
method = "{method}"
growth_length = {P["da"]!r}
max_events = {max_events}
[contact]
max_iterations = 150
[analysis]
dynamic = "off"
"""


def two_cracks_scene(phi0: float, phi1: float, probe: bool = False) -> str:
    """A 4 m block (E = 1e9, no gravity) on a fixed base with two closed horizontal cracks under
    a uniform sigma_yy = -100 kPa and tau_xy = 50 kPa (tau / sigma = tan 26.6 deg): crack 0 with
    its own law (friction angle phi0), crack 1 with [joints]'s (phi1); statics only. With
    ``probe``, a probe "top" at the middle of the top."""
    probes = '[[probes]]\nname = "top"\npoint = [2.0, 4.0]\n' if probe else ""
    return f"""
[scene]
name = "two_cracks"
gravity = 0.0
[mesh]
size = 0.25
origin = [0.013, 0.021]
[material]
young = 1.0e9
poisson = 0.25
[domain]
boundary = [[0, 0], [4, 0], [4, 4], [0, 4]]
[[cracks]]
points = [[0.9, 1.2], [3.1, 1.2]]
grow = false
joints = {{ friction_angle = {phi0!r} }}
[[cracks]]
points = [[0.9, 2.8], [3.1, 2.8]]
grow = false
[joints]
friction_angle = {phi1!r}
[[supports]]
side = "bottom"
[[loads]]
side = "top"
traction = [5.0e4, -1.0e5]
[[loads]]
side = "left"
traction = [0.0, -5.0e4]
[[loads]]
side = "right"
traction = [0.0, 5.0e4]
[analysis]
dynamic = "off"
{probes}"""


def planar_slope_scene(H: float, face: float, plane: float, z: float, zw: float, c: float,
                       phi: float, gamma: float, h: float = 1.0, left: float | None = None,
                       depth: float = 10.0, right: float = 20.0,
                       origin: tuple[float, float] = (0.137, 0.291)) -> str:
    """Hoek & Bray's planar failure (BENCHMARKS 14) as a scene: a slope of height H and face
    angle ``face`` (degrees) with its toe at the origin, on ``depth`` m of ground reaching from
    ``left`` (default 3 H behind the tension crack) to ``right``; the tension crack of depth z
    behind the crest and the plane at ``plane`` to the toe as one pre-existing crack, water zw
    deep in it, c and phi on it ([joints]), unit weight gamma, E = 1e9; a fixed base and a
    roller on the left; statics only."""
    crest = -H / np.tan(np.radians(face))
    xb = -(H - z) / np.tan(np.radians(plane))
    left = xb - 3 * H if left is None else left
    return f"""[scene]
name = "planar"
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 1.0e9
poisson = 0.25
unit_weight = {gamma!r}
[domain]
boundary = [[{left!r}, {-depth!r}], [{right!r}, {-depth!r}], [{right!r}, 0], [0, 0],
            [{crest!r}, {H!r}], [{left!r}, {H!r}]]
[[cracks]]
points = [[{xb!r}, {H!r}], [{xb!r}, {H - z!r}], [0.0, 0.0]]
[water]
level = {H - z + zw!r}
[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[joints]
friction_angle = {phi!r}
cohesion = {c!r}
[analysis]
dynamic = "off"
"""


#: seat_scene's crack paths: a column in a seat (down 3.8 m, dipping to 0.6 below the toe at
#: 1.0, up to the face at 1.45), and a column on a plane dipping 34 degrees out of the face
SEAT_IN_SEAT = "[[4.0, 5.0], [4.2, 1.2], [5.2, 0.6], [6.05, 1.5]]"
SEAT_ON_PLANE = "[[4.0, 5.0], [4.0, 2.4], [6.05, 1.02]]"


def seat_scene(path: str, phi: float, crack_law: str = "", water_level: float | None = None,
               gravity: float | None = None, rest: str = '[[supports]]\nside = "bottom"\n') -> str:
    """A step 5 m high (6 m of crest, a 1 m toe 4 m wide) with one crack that does not grow
    along ``path`` (TOML points, e.g. SEAT_IN_SEAT) from the crest to the face, cutting off a
    column; [joints] phi with c = 3.59 kPa, ``crack_law`` a key of the crack's own (``joints =
    {...}``), water to ``water_level``, ``gravity`` written when given; ``rest`` (supports,
    probes, analysis) follows (default: a fixed base)."""
    scene = f"gravity = {gravity!r}\n" if gravity is not None else ""
    law = f"{crack_law}\n" if crack_law else ""
    water = f"[water]\nlevel = {water_level!r}\n" if water_level is not None else ""
    return f"""
[scene]
name = "seat"
{scene}[mesh]
size = 0.4
[material]
young = 71.82e6
poisson = 0.3
unit_weight = 23.6e3
[domain]
boundary = [[0, 0], [10, 0], [10, 1], [6, 1], [6, 5], [0, 5]]
[[cracks]]
points = {path}
grow = false
{law}{water}[joints]
friction_angle = {phi!r}
cohesion = 3.59e3
{rest}"""


def sudden_column_scene(E: float, nu: float, gamma: float, rho: float, H: float,
                        duration: float, dt: float, every: int | None,
                        x: tuple[float, float] = (0.0, 1.0),
                        base: float = 0.0, origin: tuple[float, float] = (0.013, 0.017),
                        name: str = "column", probes: dict | None = None,
                        checkpoint_every: int | None = None) -> str:
    """BENCHMARKS 17-18 as a scene file: a column H high between x[0] and x[1], its base at
    y = ``base``, laterally confined on a fixed base, with its own density ``rho``, under gravity
    applied at t = 0 from rest (no static stage), h = 0.5; ``probes`` {name: (x, y)} (default:
    "top" at the middle of the top); ``every`` None: no [output] every."""
    x0, x1 = x
    top = base + H
    if probes is None:
        probes = {"top": ((x0 + x1) / 2, top)}
    probe_text = "".join(f'[[probes]]\nname = "{k}"\npoint = [{p[0]!r}, {p[1]!r}]\n'
                         for k, p in probes.items())
    output = "" if every is None else f"every = {every}\n"
    output += "" if checkpoint_every is None else f"checkpoint_every = {checkpoint_every}\n"
    output = f"[output]\n{output}" if output else ""
    return f"""[scene]
name = "{name}"
[mesh]
size = 0.5
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = {E!r}
poisson = {nu!r}
unit_weight = {gamma!r}
density = {rho!r}
[domain]
boundary = [[{x0!r}, {base!r}], [{x1!r}, {base!r}], [{x1!r}, {top!r}], [{x0!r}, {top!r}]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
{output}{probe_text}"""
