"""Outside checks, fourth pass: the dynamic stage over longer times.

A block sliding 2.5 s down a 30 degree slab (BENCHMARKS 10 over 5.7 m), a block that stops on a
rougher lower slab of the same incline, a block dropped onto the ground (rest after impact, no
energy gain, penetration within the penalty's scale), a column on an incline that topples or
stands by Goodman & Bray's b/h against tan(alpha), free fall with Newmark off the average
acceleration and a time step as long as the run, and a restart on one rank of a two-rank run
checkpointed in the middle of an impact.

The tests marked ``slow`` (each over 10 s) run only with PMM_OUTSIDE4_SLOW=1.
"""

from __future__ import annotations

import json
import os
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from runner import run_cli, run_pmm, run_scene as run, toml_points as xy

pytest.importorskip("petsc4py")

slow = pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE4_SLOW"),
                          reason="over 10 s: set PMM_OUTSIDE4_SLOW=1")
G = 9.81
BLOCK_WEIGHT = 0.8 * 0.5 * 1.8e4         # N per m: the 0.8 x 0.5 m block of 18 kN/m^3


def history(s: dict, probe: str) -> np.ndarray:
    """(n, 6) time, ux, uy, sxx, syy, sxy of a probe's dynamic records."""
    return np.array([[r["time"], *r["displacement"], *r["stress"]] for r in s["probes"][probe]
                     if r["stage"] == "dynamic"])


def down_slope(h: np.ndarray, alpha: float) -> np.ndarray:
    a = np.radians(alpha)
    return -(h[:, 1:3] @ [np.cos(a), np.sin(a)])


def series(out, name: str) -> list[tuple[float, str]]:
    """(time, file) of every step of the series ``name``.pvd in ``out``."""
    root = ET.parse(out / f"{name}.pvd").getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


DYN = """[analysis]
static = {static}
dynamic = "{dynamic}"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
beta = {beta!r}
gamma = {gamma!r}
[output]
every = {every}
{extra}
"""


def F(p):
    return f"[{float(p[0])!r}, {float(p[1])!r}]"



def mats():
    return """[materials.base]
young = 5.0e9
poisson = 0.25
unit_weight = 2.5e4
[materials.blk]
young = 2.0e7
poisson = 0.2
unit_weight = 1.8e4
"""


def on_base(name, h, origin, base_name, base, block_name, block, phi, materials=None) -> str:
    """The scene up to [joints]: a body ``block`` (material blk) on a fixed body ``base``
    (material base), friction angle phi between them; the materials mats() unless given."""
    return f"""[scene]
name = "{name}"
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
{mats() if materials is None else materials}
[[bodies]]
name = "{base_name}"
material = "base"
boundary = {xy(base)}
[[bodies]]
name = "{block_name}"
material = "blk"
boundary = {xy(block)}
[[supports]]
body = "{base_name}"
[joints]
friction_angle = {phi!r}
"""


def slab_incline(alpha, phi, duration, length=7.5, start=0.2, h=0.25, dt=0.01, beta=0.3025,
                 gamma=0.6, every=25, extra="", name="slide", k=1.0, moduli=(5.0e9, 2.0e7)):
    """A 0.4 m slab along an incline, the block 0.8 x 0.5 starting `start` m from its top end;
    every length times k, the Young's moduli of the slab and the block ``moduli``."""
    a = np.radians(alpha)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o = np.array([0.031, -0.047]) * k
    length, start, h = length * k, start * k, h * k
    slab = [o, o + length * S, o + length * S + 0.4 * k * N, o + 0.4 * k * N]
    P = o + 0.4 * k * N + (length - start - 0.8 * k) * S
    block = [P, P + 0.8 * k * S, P + 0.8 * k * S + 0.5 * k * N, P + 0.5 * k * N]
    c = P + 0.4 * k * S + 0.125 * k * N
    materials = (mats().replace("young = 5.0e9", f"young = {moduli[0]!r}")
                 .replace("young = 2.0e7", f"young = {moduli[1]!r}"))
    return on_base(name, h, (0.0071 * k, 0.0133 * k), "base", slab, "block", block, phi,
                   materials) + DYN.format(static="false", dynamic="on", duration=duration, dt=dt, beta=beta, gamma=gamma,
                 every=every, extra=extra) + f"""
[[probes]]
name = "c"
point = {F(c)}
"""


def two_slab(alpha, phi_up, phi_low, s0, duration, h=0.25, dt=0.01, beta=0.3025, gamma=0.6,
             every=25, extra="", name="stop", damping=0.0):
    """An incline of two collinear slabs touching at J: the upper (phi_up, [joints]) and the
    lower (phi_low, [[interfaces]]); the block's front s0 up the slope from J; [dynamic]
    stiffness_damping ``damping`` s."""
    a = np.radians(alpha)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o = np.array([0.031, -0.047])
    Lo, Lu = 4.0, s0 + 1.2
    J = o + Lo * S
    low = [o, J, J + 0.4 * N, o + 0.4 * N]
    up = [J, J + Lu * S, J + Lu * S + 0.4 * N, J + 0.4 * N]
    P = J + 0.4 * N + s0 * S
    block = [P, P + 0.8 * S, P + 0.8 * S + 0.5 * N, P + 0.5 * N]
    c = P + 0.4 * S + 0.125 * N
    return f"""[scene]
name = "{name}"
[mesh]
size = {h!r}
origin = [0.0071, 0.0133]
{mats()}
[[bodies]]
name = "low"
material = "base"
boundary = {xy(low)}
[[bodies]]
name = "up"
material = "base"
boundary = {xy(up)}
[[bodies]]
name = "block"
material = "blk"
boundary = {xy(block)}
[[supports]]
body = "low"
[[supports]]
body = "up"
[joints]
friction_angle = {phi_up!r}
[[interfaces]]
bodies = ["low", "block"]
friction_angle = {phi_low!r}
""" + DYN.format(static="false", dynamic="on", duration=duration, dt=dt, beta=beta, gamma=gamma,
                 every=every, extra=extra).replace(
                     "[output]", f"stiffness_damping = {damping!r}\n[output]", 1) + f"""
[[probes]]
name = "c"
point = {F(c)}
"""


def drop(h0, duration, h=0.2, dt=0.005, beta=0.3025, gamma=0.6, every=10, extra="", name="drop",
         phi=30.0):
    """A 0.6 x 0.4 block h0 above a fixed 3 x 0.5 ground; probes at the block's bottom centre
    and centre."""
    ground = [(0, 0), (3, 0), (3, 0.5), (0, 0.5)]
    y0 = 0.5 + h0
    block = [(1.2, y0), (1.8, y0), (1.8, y0 + 0.4), (1.2, y0 + 0.4)]
    return on_base(name, h, (0.0071, 0.0133), "ground", ground, "block", block, phi) + DYN.format(static="false", dynamic="on", duration=duration, dt=dt, beta=beta, gamma=gamma,
                 every=every, extra=extra) + f"""
[[probes]]
name = "c"
point = [1.5, {y0 + 0.2!r}]
[[probes]]
name = "bottom"
point = [1.5, {y0!r}]
"""


def column_on_incline(alpha, phi, b, hc, duration, h=0.1, dt=0.005, beta=0.3025, gamma=0.6,
                      every=20, static="false", dynamic="on", extra="", name="topple"):
    """A b x hc column standing on a fixed 0.4 m slab inclined at alpha; probe at its top's
    downhill corner and its base centre."""
    a = np.radians(alpha)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o = np.array([0.013, 0.021])
    length = 4.0
    slab = [o, o + length * S, o + length * S + 0.4 * N, o + 0.4 * N]
    P = o + 0.4 * N + 2.0 * S
    col = [P, P + b * S, P + b * S + hc * N, P + hc * N]
    return on_base(name, h, (0.0071, 0.0133), "base", slab, "column", col, phi) + DYN.format(static=static, dynamic=dynamic, duration=duration, dt=dt, beta=beta, gamma=gamma,
                 every=every, extra=extra) + f"""
[[probes]]
name = "top"
point = {F(P + hc * N)}
[[probes]]
name = "base"
point = {F(P + 0.5 * b * S + 0.02 * N)}
[[probes]]
name = "heel"
point = {F(P + (b - 0.01) * S + 0.01 * N)}
"""


def falling(duration, dt, beta, gamma, every=1, name="fall"):
    return f"""[scene]
name = "{name}"
[mesh]
size = 0.2
origin = [0.0071, 0.0133]
{mats()}
[[bodies]]
name = "block"
material = "blk"
boundary = [[0.0, 0.0], [0.6, 0.0], [0.6, 0.4], [0.0, 0.4]]
""" + DYN.format(static="false", dynamic="on", duration=duration, dt=dt, beta=beta, gamma=gamma,
                 every=every, extra="") + """
[[probes]]
name = "c"
point = [0.3, 0.2]
"""


# -- BENCHMARKS 10 over 2.5 s -------------------------------------------------------------------

def test_block_slides_for_two_and_a_half_seconds_as_the_closed_form(tmp_path):
    """alpha = 30, phi = 20 on a 7.5 m slab: d(t) = g (sin a - cos a tan phi) t^2 / 2, 5.665 m
    at 2.5 s (measured 5.66513, +1.5e-5; every step within 1e-4 m); the friction work
    W cos a tan phi d (measured 12856.0 J of 12856.1); the energy total stays within a few J of
    0 (-0.8 to -1.3 J) against 20 kJ of gravity's work; 250 steps (dt = 0.01, never cut: the
    block moves at most 0.045 m = 0.18 h a step), a probe record at each with physical time;
    the series holds the 11 written steps (every 25) at those times, and the last one reads
    with meshio. About 9 s."""
    meshio = pytest.importorskip("meshio")
    alpha, phi, T = 30.0, 20.0, 2.5
    s = run(tmp_path, slab_incline(alpha, phi, T), "slide")
    assert s["status"] == "completed" and s["dynamic"]["steps"] == 250
    assert s["dynamic"]["time"] == pytest.approx(T) and s["dynamic"]["offset"] == 0.0
    h = history(s, "c")
    assert len(h) == 251 and np.all(np.diff(h[:, 0]) > 0)
    a, mu = np.radians(alpha), np.tan(np.radians(phi))
    exact = G * (np.sin(a) - np.cos(a) * mu) * h[:, 0] ** 2 / 2
    d = down_slope(h, alpha)
    assert exact[-1] == pytest.approx(5.665, abs=1e-3)
    assert d[-1] == pytest.approx(exact[-1], rel=1e-4)
    assert np.abs(d - exact).max() < 1e-4 * exact[-1] + 1e-4
    energy = s["dynamic"]["energy"]
    assert len(energy) == 11
    last = energy[-1]
    assert last["friction"] == pytest.approx(BLOCK_WEIGHT * np.cos(a) * mu * d[-1], rel=1e-3)
    assert last["kinetic"] == pytest.approx(0.5 * BLOCK_WEIGHT / G
                                            * (G * (np.sin(a) - np.cos(a) * mu) * T) ** 2,
                                            rel=2e-3)
    for e in energy:
        parts = e["kinetic"] + e["strain"] + e["gravity"] + e["penalty"] + e["friction"]
        assert e["total"] == pytest.approx(parts, abs=1e-6 * abs(e["gravity"]) + 1e-9)
        assert abs(e["total"]) < 1e-3 * abs(last["gravity"])
    steps = series(tmp_path / "out_slide", "slide")
    assert [t for t, _ in steps] == pytest.approx([e["time"] for e in energy])
    assert [t for t, _ in steps] == pytest.approx(np.linspace(0, T, 11))
    mesh = meshio.read(tmp_path / "out_slide" / steps[-1][1])
    assert mesh.point_data["displacement"].shape[1] == 3
    u = mesh.point_data["displacement"]
    block = [c.data[np.asarray(b).ravel() == 1].ravel() for c, b in zip(mesh.cells,
                                                                 mesh.cell_data["body"])]
    moved = np.linalg.norm(u[np.unique(np.concatenate(block)), :2], axis=1)
    assert moved.mean() == pytest.approx(d[-1], rel=2e-3)


@pytest.mark.parametrize("k, duration, dt", [(0.01, 0.1, 1e-3), (100.0, 6.0, 0.05)])
def test_the_slide_at_millimetre_and_kilometre_scale(tmp_path, k, duration, dt):
    """The slab and block of the slide above scaled by 0.01 (an 8 x 5 mm block on a 75 mm
    slab, h = 2.5 mm) and by 100 (80 x 50 m on 750 m, h = 25 m), both of rock (E = 50 and
    30 GPa): d(t) is the closed form whatever the scale (measured at 0.1 s 9.06407 mm, -2e-7;
    at 10 s 90.6408 m, +1e-6), the energy total within 1e-4 of gravity's work (4.6e-5 at 6 s),
    the friction work within 2e-4 of W cos a tan phi d (measured at the mm scale -1.26e-4:
    the slab's edges are sampled cut where the block's start corners lie on them, as the
    static points are; +6.9e-5 when whole edges were sampled; at the km scale -2.7e-5 then)."""
    alpha, phi = 30.0, 20.0
    s = run(tmp_path, slab_incline(alpha, phi, duration, dt=dt, every=50, k=k,
                                   moduli=(5.0e10, 3.0e10)), "scaled")
    h = history(s, "c")
    a, mu = np.radians(alpha), np.tan(np.radians(phi))
    exact = G * (np.sin(a) - np.cos(a) * mu) * h[:, 0] ** 2 / 2
    assert h[-1, 0] == pytest.approx(duration)
    assert np.abs(down_slope(h, alpha) - exact).max() < 1e-5 * exact[-1]
    energy = s["dynamic"]["energy"]
    assert max(abs(e["total"]) for e in energy) < 1e-4 * abs(energy[-1]["gravity"])
    assert energy[-1]["friction"] == pytest.approx(
        BLOCK_WEIGHT * k * k * np.cos(a) * mu * exact[-1], rel=2e-4)


@slow
def test_block_stops_on_a_rougher_lower_slab(tmp_path):
    """The same incline in two collinear slabs: phi 20 above the joint J, 40 below (tan 40 >
    tan 30: it decelerates at 2.23 m/s^2), the block's front s0 = 1 m above J. It comes to rest
    fully on the lower slab and stays: the stop D is between the bounds that the friction work
    while it crosses J gives (all of its 0.8 m at phi 40 or at phi 20: 1.81 to 3.26 m; 2.54 m
    with an even pressure); at rest the friction work equals gravity's (the kinetic energy 0).
    With stiffness_damping 1e-3 s (docs/scene.md: for bodies that slide on each other): undamped,
    the slide's friction-induced vibration (README, known differences) outlasts the stop, the
    normal force swinging between 0.5 and 1.8 times the weight, and while it lasts up to 25
    (14 on average) of the 31 closed points slip at a step and the block creeps on: 0.66 mm
    from 2.25 to 2.4 s at dt 0.01 (0.15 mm on another round-off; at rest from 2.9 s), 0.05 mm
    at dt 0.005, and at dt 0.0025 it never stops (10 mm/s at 3.4 s). Measured: D = 2.2637 m,
    at rest from 2.2 s (to 4.1e-6 m; none of its points slips at the end), friction 8171.5 J
    against gravity's 8149.8 J (the total +22.4 J, 0.27 %: see test_outside4_defects). About 20 s."""
    alpha, up, low, s0 = 30.0, 20.0, 40.0, 1.0
    s = run(tmp_path, two_slab(alpha, up, low, s0, 2.4, every=30, damping=1e-3), "stop")
    h = history(s, "c")
    a = np.radians(alpha)
    t1, t2 = np.tan(np.radians([up, low]))
    # D (sin a - cos a t2) = cos a [t1 s0 + T - t2 (s0 + 0.8)], T the crossing's work / N
    bounds = [np.cos(a) * (t1 * s0 + 0.8 * T - t2 * (s0 + 0.8)) / (np.sin(a) - np.cos(a) * t2)
              for T in (t2, t1)]
    d = down_slope(h, alpha)
    assert bounds[0] < d[-1] < bounds[1]
    assert d[-1] > s0 + 0.8                                    # wholly on the rough slab
    rest = h[:, 0] > 2.25
    assert np.ptp(d[rest]) < 1e-4                             # its vibration: 4.1e-6
    e = s["dynamic"]["energy"][-1]
    assert e["kinetic"] < 1e-6 * e["friction"]
    assert e["friction"] == pytest.approx(-e["gravity"], rel=5e-3)
    assert -e["gravity"] == pytest.approx(BLOCK_WEIGHT * np.sin(a) * d[-1], rel=2e-3)


# -- a block dropped onto the ground ------------------------------------------------------------

def face_steps(out, name: str) -> list[tuple[float, dict]]:
    """(time, cell data) of every step of the crack-face series that holds contact points
    (a step without any is an empty piece, which meshio cannot read: test_outside4_defects)."""
    meshio = pytest.importorskip("meshio")
    got = []
    for t, f in series(out, f"{name}_cracks"):
        if 'NumberOfCells="0"' in (out / f).read_text(errors="replace")[:2000]:
            continue
        m = meshio.read(out / f)
        got.append((t, {k: np.concatenate([np.ravel(a) for a in v])
                        for k, v in m.cell_data.items()}))
    return got


DROP_H0, DROP_WEIGHT, DROP_LENGTH = 0.5, 0.6 * 0.4 * 1.8e4, 0.6
KN = 100 * 2.0e7 / 0.2                   # the automatic penalty: 100 E_block / h


def test_a_dropped_block_comes_to_rest_on_the_ground(tmp_path):
    """A 0.6 x 0.4 block 0.5 m above the ground, Newmark beta 1/2, gamma 1 (damped): free fall
    to 1e-12 m before it lands (t = 0.319 s), a small rebound (measured to 0.409 m below the
    start, restitution 0.42), at rest from 0.65 s (to 6e-6 m) on the ground; the energy total
    never rises (0, then -1754 J at impact, -2158 J at the end); the penetration never beyond
    what the impact's energy could press into the penalty springs, sqrt(2 W h0 / (k_n L))
    (0.85 mm; measured 25 um at the impact, 1.1 um at rest)."""
    s = run(tmp_path, drop(DROP_H0, 1.0, beta=0.5, gamma=1.0), "drop")
    h = history(s, "c")
    t = h[:, 0]
    flying = t < np.sqrt(2 * DROP_H0 / G) - 0.005
    assert flying.sum() > 50
    assert np.abs(h[flying, 2] + G * t[flying] ** 2 / 2).max() < 1e-9
    assert np.abs(h[flying, 1]).max() < 1e-9
    landed = t > np.sqrt(2 * DROP_H0 / G)
    assert h[landed, 2].max() < -0.3                           # no rebound to the start
    rest = t > 0.75
    assert np.ptp(h[rest, 2]) < 2e-5
    assert h[-1, 2] == pytest.approx(-DROP_H0, abs=2e-4)
    assert abs(h[-1, 1]) < 2e-3
    energy = s["dynamic"]["energy"]
    impact = 0.5 * DROP_WEIGHT / G * 2 * G * DROP_H0
    totals = np.array([e["total"] for e in energy])
    assert totals.max() < 1e-6 * impact
    assert np.all(np.diff(totals) < 1e-6 * impact)
    assert energy[-1]["kinetic"] < 1e-3 * impact
    faces = face_steps(tmp_path / "out_drop", "drop")
    assert faces and faces[-1][0] == pytest.approx(1.0)
    bound = np.sqrt(2 * DROP_WEIGHT * DROP_H0 / (KN * DROP_LENGTH))
    for _, cells in faces:
        assert cells["gap_normal"].min() > -bound
    assert faces[-1][1]["gap_normal"].min() > -3 * DROP_WEIGHT / DROP_LENGTH / KN


# -- Goodman & Bray: a column on an incline ------------------------------------------------------

def test_a_slender_column_on_an_incline_topples_about_its_downhill_corner(tmp_path):
    """alpha = 20, phi = 35 (no sliding), b/h = 0.3/1.2 = 0.25 < tan 20 = 0.364: the static
    stage finds no equilibrium (the column rotates), the dynamic stage takes over from rest at
    offset 0 and the column turns about its downhill corner: the top's and the heel's moves
    are both 2 sin(theta/2) of their distances from it (measured 0.642 and 0.610 at 0.7 s,
    theta 35-37 degrees), the heel lifts."""
    s = run(tmp_path, column_on_incline(20.0, 35.0, 0.3, 1.2, 0.7, static="true",
                                        dynamic="auto"), "topple")
    assert s["static"]["equilibrium"] is False
    assert any("rotates" in w and "column" in w for w in s["warnings"])
    assert s["dynamic"]["offset"] == 0.0 and s["dynamic"]["time"] == pytest.approx(0.7)
    top, heel = history(s, "top"), history(s, "heel")
    assert top[0, 0] == 0.0 and top[-1, 0] == pytest.approx(0.7)
    chord_top = np.linalg.norm(top[-1, 1:3]) / 1.2
    chord_heel = np.linalg.norm(heel[-1, 1:3]) / 0.29
    theta = 2 * np.degrees(np.arcsin(chord_heel / 2))
    assert theta > 20.0
    assert chord_top == pytest.approx(chord_heel, rel=0.1)
    a = np.radians(20.0)
    normal = np.array([-np.sin(a), np.cos(a)])
    assert heel[-1, 1:3] @ normal > 0.1                        # lifted off the slab


def test_a_stocky_column_on_the_same_incline_stands_and_stays_at_rest(tmp_path):
    """b/h = 0.54/1.2 = 0.45 > tan 20: the static stage stands; with dynamic = "on" the stage
    starts settled and the column does not move (measured: the top constant to 1e-9 m over
    0.5 s, its static lean 6.7 mm)."""
    s = run(tmp_path, column_on_incline(20.0, 35.0, 0.54, 1.2, 0.5, static="true",
                                        dynamic="on"), "stand")
    assert s["static"]["outcome"] == "stands"
    assert s["dynamic"]["start"]["settled"] is True
    assert s["dynamic"]["offset"] == 1.0
    top = history(s, "top")
    assert top[0, 0] == pytest.approx(1.0) and top[-1, 0] == pytest.approx(1.5)
    assert np.linalg.norm(top[0, 1:3]) < 0.02
    assert np.ptp(top[:, 1:3], axis=0).max() < 1e-6


# -- [dynamic] at its limits ---------------------------------------------------------------------

@pytest.mark.parametrize("beta, gamma", [(0.5, 1.0), (0.35, 0.7)])
def test_free_fall_with_a_time_step_as_long_as_the_run_is_exact(tmp_path, beta, gamma):
    """time_step = duration = 1 s: the step control cuts it (a point would move 4.9 m, 20
    mesh sizes) and grows it back; Newmark with any beta and gamma is exact for a constant
    acceleration: y = -g t^2 / 2 at every step (measured 1.3e-11 and 1.7e-11 m), the stress
    nil."""
    s = run(tmp_path, falling(1.0, 1.0, beta, gamma), "fall")
    h = history(s, "c")
    assert h[-1, 0] == pytest.approx(1.0)
    assert s["dynamic"]["steps"] > 20
    assert np.abs(h[:, 2] + G * h[:, 0] ** 2 / 2).max() < 1e-9
    assert np.abs(h[:, 1]).max() < 1e-9
    assert np.abs(h[:, 3:]).max() < 1e-3


DYNAMIC_BAD = {
    "time_step = 1.0e-9\nduration = 1.0\n": ("dynamic.time_step", "1e+08"),
    "beta = 0.2\ngamma = 0.6\n": ("dynamic.beta", "gamma"),
    "gamma = 0.45\n": ("dynamic.gamma", "below 1/2"),
    "duration = 0.0\n": ("dynamic.duration", "> 0"),
    "time_step = -0.01\n": ("dynamic.time_step", "> 0"),
}


@pytest.mark.parametrize("table", list(DYNAMIC_BAD))
def test_dynamic_keys_beyond_their_limits_are_one_line_naming_the_key(tmp_path, table):
    key, what = DYNAMIC_BAD[table]
    scene = falling(1.0, 0.01, 0.25, 0.5)
    i = scene.index("[dynamic]\n") + len("[dynamic]\n")
    j = scene.index("[output]")
    (tmp_path / "bad.toml").write_text(scene[:i] + table + scene[j:])
    done = run_cli(["bad.toml", "--check", "--quiet"], tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert f"bad.toml: {key}: " in lines[0] and what in lines[0], lines[0]


# -- checkpoint and restart ----------------------------------------------------------------------

@slow
def test_a_two_rank_run_stopped_in_an_impact_restarts_on_one_rank(tmp_path):
    """The dropped block with checkpoints every 13 steps, run on 2 ranks to 0.35 s (the block
    landed at 0.319 s: its last checkpoint, step 65 at 0.325 s, is in the impact), then
    continued on 1 rank with --restart to 0.8 s: every probe value is the uninterrupted 1-rank
    run's to 1e-8 of its range (measured 1e-10), and so are the energy records. About 30 s."""
    full = drop(DROP_H0, 0.8, beta=0.5, gamma=1.0, extra="checkpoint_every = 13", name="ck")
    ref = run(tmp_path, full, "ref")
    (tmp_path / "ck.toml").write_text(full)
    short = full.replace("duration = 0.8", "duration = 0.35")
    run(tmp_path, short, "short", ranks=2)
    out = tmp_path / "out_short"
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["step_000052",
                                                                        "step_000065"]
    done = run_pmm(["ck.toml", "--restart", str(out), "--quiet"], tmp_path)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    r = json.loads((out / "summary.json").read_text())
    assert r["status"] == "completed"
    assert r["restarts"] == [{"step": 65, "time": pytest.approx(0.325),
                              "checkpoint": "step_000065", "ranks_before": 2, "ranks": 1}]
    for probe in ("c", "bottom"):
        a, b = history(ref, probe), history(r, probe)
        assert a.shape == b.shape == (161, 6)
        assert np.all(np.abs(a - b) <= 1e-8 * np.ptp(a, axis=0) + 1e-12)
    for ea, eb in zip(ref["dynamic"]["energy"], r["dynamic"]["energy"]):
        assert eb["total"] == pytest.approx(ea["total"], rel=1e-8, abs=1e-6)
    steps = series(out, "ck")
    assert [t for t, _ in steps] == pytest.approx([t for t, _ in series(tmp_path / "out_ref",
                                                                        "ck")])


@slow
def test_a_dynamic_stage_failing_on_two_ranks_ends_both_with_status_1(tmp_path):
    """The block dropped from 0.1 m with contact.max_iterations = 1: at the landing the
    open-close iteration cannot settle and the step is cut below 1e-6 time_step. Under
    mpirun -n 2: exit 1 (every rank), no traceback, the error once, summary.json "failed"
    with the step and the time (measured: step 58 at t = 0.1428 s, as on 1 rank). About
    15 s."""
    text = drop(0.1, 0.4, beta=0.5, gamma=1.0, every=100).replace(
        "[joints]", "[contact]\nmax_iterations = 1\n[joints]")
    (tmp_path / "mi.toml").write_text(text)
    done = run_pmm(["mi.toml", "--out", "out", "--quiet"], tmp_path, ranks=2, timeout=120)
    assert done.returncode == 1
    assert "Traceback" not in done.stderr + done.stdout
    errors = [ln for ln in done.stderr.splitlines() if ln.startswith("pmm: error:")]
    assert len(errors) == 1 and "time step fell below 1e-06 x time_step" in errors[0]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "failed" and s["ranks"] == 2
    assert "dynamic step 58 at t = 0.1428 s" in s["error"]
