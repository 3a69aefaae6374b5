"""Outside checks, sixth pass: answers that must not depend on what does not matter.

- The grid's symmetries. The mathematical mesh is the triangular lattice of edge h through
  `mesh.origin` (rows along x): a rotation of the whole scene by a multiple of 60 degrees about
  a lattice node, or a move of the origin by a lattice vector, maps the grid onto itself, so
  the same pieces are cut and the answer must be the same (to round-off). The scene: a 4 m
  square plate, gravity off, its base held (`segment`), two pressurised cracks (100 kPa) at
  generic places (no tip on a symmetry line of its triangle: there the node that moves onto the
  tip is a tie, decided by round-off), the interaction integral, one growth event.
  A rotation by 90 degrees is not a symmetry of the grid: the same answer to the mesh's error.
- The order of the cracks in the file. All four tips are far above the strength; with
  max_events = 1 the tip that grows must not be the first one written. Measured before the fix
  (pmm/static_stage.py `_growth`, which took `growing[:room]`, the file's order): the plate
  grew its crack (-0.513, 0.287)-(0.487, 0.301) from its first end at -178.06 degrees, and with
  the two cracks written the other way round the other crack from (-1.213, -1.007) at -146.35
  degrees; now both grow the tip furthest above its strength (sigma_theta_max / strength),
  (-0.617, -0.593) at 35.73 degrees.
- The order of bodies, supports and probes, and a far-away fixed body of another, 1000 times
  stiffer material (the automatic penalty is each pair's own): a block standing on a 25 degree
  slab by friction.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")

H = 0.1
slow = pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE6_SLOW"),
                          reason="over 10 s: set PMM_OUTSIDE6_SLOW=1")


def turn(points, deg: float) -> np.ndarray:
    """Points turned by deg about (0, 0); exact where the cosine or sine is 0 or +-1."""
    a = np.radians(deg)
    r = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    r = np.where(np.abs(r) < 1e-15, 0.0, r)
    r = np.where(np.abs(np.abs(r) - 1) < 1e-15, np.round(r), r)
    return np.asarray(points, float) @ r.T


def pts(points) -> str:
    return "[" + ", ".join(f"[{x!r}, {y!r}]" for x, y in points) + "]"


CRACKS = ([[-0.513, 0.287], [0.487, 0.301]], [[-1.213, -1.007], [-0.617, -0.593]])
PROBES = {"a": [1.0, 1.2], "b": [-1.5, 0.7]}


def plate(deg: float = 0.0, origin=(0.0, 0.0), swap: bool = False) -> str:
    """The plate turned by deg about the lattice node (0, 0), cracks, probes, support and all."""
    cracks = CRACKS[::-1] if swap else CRACKS
    text = "".join(f"[[cracks]]\npoints = {pts(turn(c, deg))}\npressure = 1.0e5\n"
                   for c in cracks)
    probes = "".join(f'[[probes]]\nname = "{k}"\npoint = {pts(turn([p], deg))[1:-1]}\n'
                     for k, p in PROBES.items())
    return f"""[scene]
name = "plate"
gravity = 0.0
[mesh]
size = {H}
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
tensile_strength = 1.0e4
[domain]
boundary = {pts(turn([[-2, -2], [2, -2], [2, 2], [-2, 2]], deg))}
{text}[[supports]]
segment = {pts(turn([[-2, -2], [2, -2]], deg))}
[fracture]
method = "interaction_integral"
max_events = 1
growth_length = 0.2
[analysis]
dynamic = "off"
{probes}"""


@pytest.fixture(scope="module")
def upright(tmp_path_factory):
    return run_scene(tmp_path_factory.mktemp("upright"), plate(), "plate")


def angle_diff(a: float, b: float) -> float:
    return (a - b + 180.0) % 360.0 - 180.0


def compare(base: dict, s: dict, deg: float, u_rel: float, k_rel: float, angle: float,
            same_mesh: bool = True, near: float = 1e-3 * H) -> None:
    """s is base turned by deg: the probes' displacements turned, the one event from the
    turned tip at the turned angle with the same K_I, the final tips' K."""
    if same_mesh:
        assert s["mesh"] == base["mesh"]
    for k in PROBES:
        u0 = np.array(base["probes"][k][0]["displacement"])
        u = np.array(s["probes"][k][0]["displacement"])
        assert np.abs(u - turn(u0, deg)).max() < u_rel * np.abs(u0).max(), k
    (e0,), (e,) = base["events"], s["events"]
    assert e["from"] == pytest.approx(turn(e0["from"], deg), abs=1e-9)
    assert abs(angle_diff(e["angle_deg"], e0["angle_deg"] + deg)) < angle
    assert e["K_I"] == pytest.approx(e0["K_I"], rel=k_rel)
    for t0 in base["tips"]:
        p = turn(t0["point"], deg)
        t = min(s["tips"], key=lambda t: np.hypot(*(np.array(t["point"]) - p)))
        assert np.hypot(*(np.array(t["point"]) - p)) < near
        assert t["K_I"] == pytest.approx(t0["K_I"], rel=k_rel)
        assert abs(t["K_II"] - t0["K_II"]) < k_rel * abs(t0["K_I"])
        assert abs(angle_diff(t["direction_deg"], t0["direction_deg"] + deg)) < angle


def test_the_upright_plate_grows_its_most_critical_tip(upright):
    """Measured: all four tips above 10 kPa (sigma_theta_max 250-290 kPa), K_I 118.5-154.1
    kPa m^0.5; the event from (-0.617, -0.593) at 35.73 degrees."""
    s = upright
    assert s["static"]["outcome"] == "max_events"
    (e,) = s["events"]
    assert e["from"] == pytest.approx([-0.617, -0.593])
    assert e["angle_deg"] == pytest.approx(35.73, abs=0.01)
    assert all(t["sigma_theta_max"] > 20 * t["strength"] for t in s["tips"])


@pytest.mark.parametrize("deg", [60.0, 180.0, pytest.param(120.0, marks=slow),
                                 pytest.param(300.0, marks=slow)])
def test_a_turn_by_a_symmetry_of_the_grid_gives_the_same_answer(upright, tmp_path, deg):
    """Measured: probes to 3.4e-13 of their largest displacement; the event's K_I to 3.7e-6
    (60, 120, 300; the turned coordinates carry round-off) and 4e-15 (180, exact), its angle to
    5e-5 degrees; the same pieces and covers."""
    compare(upright, run_scene(tmp_path, plate(deg), "plate"), deg,
            u_rel=1e-10, k_rel=2e-5, angle=1e-3)


def test_a_turn_by_90_degrees_gives_the_same_answer_to_the_mesh_s_error(upright, tmp_path):
    """Not a symmetry of the grid (other pieces: 3928 against 3926): measured probes 1.2 %
    apart, the event's K_I 0.18 %, its angle 0.023 degrees (the grown tip 8e-5 m away)."""
    compare(upright, run_scene(tmp_path, plate(90.0), "plate"), 90.0,
            u_rel=0.03, k_rel=0.01, angle=0.2, same_mesh=False, near=0.01 * H)


@pytest.mark.parametrize("origin", [(H / 2, H * np.sqrt(3) / 2),
                                    pytest.param((-3 * H, 2 * H * np.sqrt(3)), marks=slow)])
def test_the_grid_origin_moved_by_a_lattice_vector_changes_nothing(upright, tmp_path, origin):
    """(h/2, h sqrt(3)/2) moves the origin one row up (the odd rows' shift flips with it):
    measured the same answer to 1.5e-13."""
    compare(upright, run_scene(tmp_path, plate(origin=origin), "plate"), 0.0,
            u_rel=1e-10, k_rel=1e-9, angle=1e-9)


def test_the_order_of_the_cracks_does_not_choose_the_tip_that_grows(upright, tmp_path):
    """The two cracks written the other way round: the same first solve, the same tip grows
    (crack index 0 now), the same tips after."""
    s = run_scene(tmp_path, plate(swap=True), "plate")
    compare(upright, s, 0.0, u_rel=1e-12, k_rel=1e-9, angle=1e-9)
    assert [e["crack"] for e in upright["events"]] == [1] and s["events"][0]["crack"] == 0


ALPHA = np.radians(25.0)


def incline(reverse: bool = False, far: bool = False) -> str:
    """A 0.8 x 0.4 m block standing by friction (35 degrees) on a 25 degree slab; ``reverse``:
    bodies, supports and probes written the other way round; ``far``: a 1 m square of a
    1000 times stiffer rock 36 m away, held."""
    c, s = np.cos(ALPHA), np.sin(ALPHA)
    o, t, n = np.array([1.5 * c, 1.5 * s]), np.array([c, s]), np.array([-s, c])
    bodies = [("slab", "soft", [[0.0, -0.5], [4.0, -0.5], [4.0, 4 * np.tan(ALPHA)], [0.0, 0.0]]),
              ("block", "soft", [o, o + 0.8 * t, o + 0.8 * t + 0.4 * n, o + 0.4 * n])]
    supports = ['body = "slab"']
    if far:
        bodies.append(("far", "hard", [[40.0, -0.5], [41.0, -0.5], [41.0, 0.5], [40.0, 0.5]]))
        supports.append('body = "far"')
    probes = [("mid", o + 0.4 * t + 0.2 * n), ("corner", o + 0.05 * t + 0.02 * n)]
    if reverse:
        bodies, supports, probes = bodies[::-1], supports[::-1], probes[::-1]
    btext = "".join(f'[[bodies]]\nname = "{k}"\nmaterial = "{m}"\nboundary = {pts(q)}\n'
                    for k, m, q in bodies)
    stext = "".join(f"[[supports]]\n{x}\n" for x in supports)
    ptext = "".join(f'[[probes]]\nname = "{k}"\npoint = [{p[0]!r}, {p[1]!r}]\n' for k, p in probes)
    return f"""[scene]
name = "incline"
[mesh]
size = 0.1
origin = [0.013, 0.007]
[materials.soft]
young = 5.0e7
poisson = 0.25
unit_weight = 2.0e4
[materials.hard]
young = 5.0e10
poisson = 0.2
unit_weight = 2.6e4
{btext}[joints]
friction_angle = 35.0
[analysis]
dynamic = "off"
{stext}{ptext}"""


def test_bodies_in_another_order_and_a_far_stiff_body_change_nothing(tmp_path):
    """Measured: the same contact states (11 open, 63 stick, 4 slip in 4 iterations) and the
    probes' displacements and stresses to 4.5e-15 of their largest component."""
    a = run_scene(tmp_path, incline(), "a")
    b = run_scene(tmp_path, incline(reverse=True, far=True), "b")
    assert a["static"]["outcome"] == b["static"]["outcome"] == "stands"
    assert a["contact"] == b["contact"]
    assert a["bodies"] + 1 == b["bodies"]
    for k in ("mid", "corner"):
        for field in ("displacement", "stress"):
            x = np.array(a["probes"][k][-1][field])
            y = np.array(b["probes"][k][-1][field])
            assert np.abs(x - y).max() < 1e-12 * np.abs(x).max(), (k, field)


@slow
def test_a_sliding_block_with_bodies_reversed_and_a_far_stiff_body(tmp_path):
    """The same incline at phi = 15 (below 25: no static equilibrium, the dynamic stage takes
    over; 0.3 s, dt 0.01, beta 0.3025, gamma 0.6): the slide d(t) = g (sin a - cos a tan phi)
    t^2 / 2 (BENCHMARKS 10), 79.367 mm at 0.3 s against 79.361 (1.4e-5 m at worst over the
    steps), and the reversed scene with the far body slides the same to 2.3e-15 m. About 35 s."""
    def scene(**kw) -> str:
        return incline(**kw).replace("friction_angle = 35.0", "friction_angle = 15.0").replace(
            'dynamic = "off"', 'dynamic = "auto"\n[dynamic]\nduration = 0.3\ntime_step = 0.01\n'
            'beta = 0.3025\ngamma = 0.6')
    a = run_scene(tmp_path, scene(), "a")
    b = run_scene(tmp_path, scene(reverse=True, far=True), "b")
    assert a["dynamic"]["steps"] == b["dynamic"]["steps"] == 30
    phi = np.radians(15.0)
    for k in ("mid", "corner"):
        ra = [r for r in a["probes"][k] if r["stage"] == "dynamic"]
        rb = [r for r in b["probes"][k] if r["stage"] == "dynamic"]
        ua = np.array([r["displacement"] for r in ra])
        ub = np.array([r["displacement"] for r in rb])
        assert np.abs(ua - ub).max() < 1e-12
        t = np.array([r["time"] for r in ra])
        d = np.hypot(*(ua - ua[0]).T)
        exact = 9.81 * (np.sin(ALPHA) - np.cos(ALPHA) * np.tan(phi)) * t**2 / 2
        assert np.abs(d - exact).max() < 1e-3 * exact[-1]


def test_a_nanometre_move_of_a_tip_changes_nothing_to_speak_of(tmp_path):
    """The plate of this file with its cracks at round coordinates, no growth: the tip
    (-0.6, -0.6) lies on the perpendicular bisector of the nodes (-0.65, -0.6062) and
    (-0.55, -0.6062) (any tip whose x is a multiple of h/2 from the origin lies on such a
    bisector of a row's two nodes: examples/slope.toml's (27, 16) and the paper's dry (27, 18)
    at h = 0.4 from the origin do), so which of them tipnodes moves onto the tip is decided by
    round-off, and the answer jumps with it. Moving the crack's end by 1e-9 m (to
    x = -0.600000001): 3921 pieces against 3923, the probe `b` u_y 4.4056 against 4.4727 mm
    (-1.5 %), that crack's K_I 116188 / 117934 against 116667 / 117792 Pa m^0.5 (-0.41 %),
    K_II 2361 against 2740 (-14 %); x = -0.599999999 gives the unmoved scene's answer. The
    paper's dry slope at origin (0, 0): the tip at x = 27.000000001 instead of 27 gives K_II
    241.7 against 496.5 and sigma_theta_max -21677 against -21737 Pa; examples/slope.toml
    with its crack at x = 27.000000001: the same critical level (17.5 m) and 11 events, the
    path within 1.1 mm, the first event at -92.776 against -92.816 degrees, the factor of
    safety 0.87280 against 0.87580 (-0.34 %; quoted to 4e-8 between ranks). A nanometre is no
    change of the problem; the bound asserted is 0.1 %. Reproduce: the two scenes below,
    `python -m pmm`, compare summary.json."""
    def scene(dx: float) -> str:
        cracks = ([[-0.5, 0.3], [0.5, 0.3]], [[-1.2, -1.0], [-0.6 + dx, -0.6]])
        text = "".join(f"[[cracks]]\npoints = {pts(c)}\npressure = 1.0e5\n" for c in cracks)
        base = plate().replace("max_events = 1", "max_events = 0")
        start = base.index("[[cracks]]")
        return base[:start] + text + base[base.index("[[supports]]"):]

    a = run_scene(tmp_path, scene(0.0), "a")
    b = run_scene(tmp_path, scene(-1e-9), "b")
    ua = np.array(a["probes"]["b"][0]["displacement"])
    ub = np.array(b["probes"]["b"][0]["displacement"])
    assert np.abs(ub - ua).max() < 1e-3 * np.abs(ua).max()
    for ta, tb in zip(a["tips"], b["tips"]):
        assert tb["K_I"] == pytest.approx(ta["K_I"], rel=1e-3)
