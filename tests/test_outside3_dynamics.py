"""Outside checks, third pass: the dynamic stage with masses and angles not tried before.

BENCHMARKS 11 with unequal blocks (different sizes and unit weights) on a 32 degree incline:
the train's common acceleration g [sin a - cos a (mA tan phiA + mB tan phiB) / (mA + mB)], the
friction work, an energy that never grows; and a block that slides off the end of a
frictionless 40 degree ramp and falls: g sin a along the ramp, then (0, -g) once it has left
(slow).

The tests marked ``slow`` (each over 10 s) run only with PMM_OUTSIDE3_SLOW=1.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from runner import run_scene as run, toml_points as xy

pytest.importorskip("petsc4py")

slow = pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE3_SLOW"),
                          reason="over 10 s: set PMM_OUTSIDE3_SLOW=1")
G = 9.81


def history(s: dict, probe: str) -> np.ndarray:
    return np.array([[r["time"], *r["displacement"]] for r in s["probes"][probe]
                     if r["stage"] == "dynamic"])


# -- BENCHMARKS 11: unequal blocks in a train ---------------------------------------------------

ALPHA = 32.0
PHI_LOWER, PHI_UPPER = 25.0, 12.0
LOWER = (0.6, 0.4, 1.8e4)             # length along the slope, height, unit weight
UPPER = (1.0, 0.4, 2.4e4)


def train(h: float = 0.2, duration: float = 0.3) -> str:
    """The lower block (phi 25, [joints]) and, touching it up the slope, the heavier upper
    one (phi 12, [[interfaces]]), their common face frictionless; probes at their centres."""
    a = np.radians(ALPHA)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o, L = np.array([0.013, 0.021]), 5.0
    A, B = o + [0.0, 0.4], o + [L, 0.4 + L * np.tan(a)]
    P = A + 0.5 * (B - A)                    # the lower block's uphill end (S is up)
    lo_len, lo_t, _ = LOWER
    up_len, up_t, _ = UPPER
    lower = [P - lo_len * S, P, P + lo_t * N, P - lo_len * S + lo_t * N]
    upper = [P, P + up_len * S, P + up_len * S + up_t * N, P + up_t * N]
    c_lo = P - 0.5 * lo_len * S + 0.5 * lo_t * N
    c_up = P + 0.5 * up_len * S + 0.5 * up_t * N
    return f"""[scene]
name = "train"
[mesh]
size = {h!r}
origin = [0.0071, 0.0133]
[materials.base]
young = 2.0e8
poisson = 0.25
unit_weight = 2.5e4
[materials.lo]
young = 2.0e8
poisson = 0.25
unit_weight = {LOWER[2]!r}
[materials.up]
young = 2.0e8
poisson = 0.25
unit_weight = {UPPER[2]!r}
[[bodies]]
name = "base"
material = "base"
boundary = {xy([o, o + [L, 0.0], B, A])}
[[bodies]]
name = "lower"
material = "lo"
boundary = {xy(lower)}
[[bodies]]
name = "upper"
material = "up"
boundary = {xy(upper)}
[[supports]]
body = "base"
[joints]
friction_angle = {PHI_LOWER!r}
[[interfaces]]
bodies = ["base", "upper"]
friction_angle = {PHI_UPPER!r}
[[interfaces]]
bodies = ["lower", "upper"]
friction_angle = 0.0
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = 0.01
beta = 0.3025
gamma = 0.6
[output]
every = 5
[[probes]]
name = "lo"
point = [{c_lo[0]!r}, {c_lo[1]!r}]
[[probes]]
name = "up"
point = [{c_up[0]!r}, {c_up[1]!r}]
"""


def test_unequal_blocks_slide_as_one_train(tmp_path):
    """mA = 2.4e4 x 0.4 / g per m, mB = 1.8e4 x 0.24 / g: a = 2.775 m/s^2, d(0.3 s) = 0.12487 m
    for both blocks (the lower alone would go at 1.32, the upper alone at 3.43); measured
    0.124877 and 0.124878 (h = 0.2; at h = 0.1, 0.4 s: 0.222002 and 0.222004 of 0.222000);
    friction work sum W_i cos(a) tan(phi_i) d (measured 429.5 J); the energy total never
    rises above its start (0, then -3.9 to -4.6 J)."""
    s = run(tmp_path, train(), "train")
    a = np.radians(ALPHA)
    W_lo = LOWER[0] * LOWER[1] * LOWER[2]
    W_up = UPPER[0] * UPPER[1] * UPPER[2]
    tans = np.tan(np.radians([PHI_LOWER, PHI_UPPER]))
    acc = G * (np.sin(a) - np.cos(a) * (W_lo * tans[0] + W_up * tans[1]) / (W_lo + W_up))
    assert acc == pytest.approx(2.775, abs=1e-3)
    down = np.array([np.cos(a), np.sin(a)])
    for probe in ("lo", "up"):
        h = history(s, probe)
        t = h[:, 0] - h[0, 0]
        d = -(h[:, 1:3] @ down)
        exact = acc * t**2 / 2
        assert t[-1] == pytest.approx(0.3)
        assert np.abs(d - exact).max() < 2e-3 * exact[-1], (probe, d[-1], exact[-1])
    energy = s["dynamic"]["energy"]
    d_end = acc * 0.3**2 / 2
    work = np.cos(a) * (W_lo * tans[0] + W_up * tans[1]) * d_end
    assert energy[-1]["friction"] == pytest.approx(work, rel=0.02)
    total = np.array([e["total"] for e in energy])
    assert total.max() <= total[0] + 1e-6 * work
    assert np.diff(total).max() < 2e-3 * work          # measured: up by 0.69 J once, of 429


# -- off the end of a ramp ----------------------------------------------------------------------

def ramp(h: float = 0.1, dt: float = 0.01, duration: float = 0.6) -> str:
    """A frictionless 40 degree ramp ending at a vertical cliff at x = 3 (nothing below), a
    0.4 x 0.2 m block 0.2 m up from the edge, from rest; the probe at its centre."""
    al = np.radians(40.0)
    S, N = np.array([np.cos(al), -np.sin(al)]), np.array([np.sin(al), np.cos(al)])
    edge = np.array([3.0, 1.0])
    base = [(0.0, 0.0), (3.0, 0.0), tuple(edge), (0.0, 1.0 + 3.0 * np.tan(al))]
    P = edge - 0.6 * S
    block = [P, P + 0.4 * S, P + 0.4 * S + 0.2 * N, P + 0.2 * N]
    c = P + 0.2 * S + 0.1 * N
    return f"""[scene]
name = "off"
[mesh]
size = {h!r}
origin = [0.0013, 0.0071]
[material]
young = 1.0e9
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
boundary = {xy(base)}
[[bodies]]
name = "block"
boundary = {xy(block)}
[[supports]]
body = "base"
[joints]
friction_angle = 0.0
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
beta = 0.3025
gamma = 0.6
[output]
every = 100
[[probes]]
name = "c"
point = [{c[0]!r}, {c[1]!r}]
"""


@slow
def test_a_block_slides_off_the_end_of_a_ramp_and_falls_freely(tmp_path):
    """On the ramp: acceleration g sin 40 (cos 40, -sin 40) = (4.830, -4.053); once it has
    left (t > 0.5 s): (0, -9.81) to 1 %, and the energy total never grows (measured at
    h = 0.05, dt = 0.005: (4.830, -4.053) then (0.000, -9.810), total -0.56 to -0.76 J)."""
    s = run(tmp_path, ramp(), "off")
    h = history(s, "c")
    t = h[:, 0]
    dt = np.diff(t)
    v = np.diff(h[:, 1:3], axis=0) / dt[:, None]
    acc = 2 * np.diff(v, axis=0) / (dt[1:, None] + dt[:-1, None])     # uneven steps
    ramp_rows = t[1:-1] < 0.2
    g_sin = G * np.sin(np.radians(40.0)) * np.array([np.cos(np.radians(40.0)),
                                                    -np.sin(np.radians(40.0))])
    assert np.abs(acc[ramp_rows] - g_sin).max() < 0.02 * G
    fall = t[1:-1] > 0.5
    assert fall.sum() > 5
    assert np.abs(acc[fall] - [0.0, -G]).max() < 0.01 * G
    total = np.array([e["total"] for e in s["dynamic"]["energy"]])
    assert total.max() <= total[0] + 1e-6


# -- BENCHMARKS 17-18 in plane stress ------------------------------------------------------------

def column(H: float, E: float, nu: float, gamma: float, dt: float, duration: float) -> str:
    """A column H high, 0.5 m wide, in plane stress, on rollers at its sides and fixed at its
    base, its own weight applied at t = 0 from rest; the probe at its top."""
    return f"""[scene]
name = "col"
plane = "stress"
[mesh]
size = 0.25
origin = [0.0117, 0.0093]
[material]
young = {E!r}
poisson = {nu!r}
unit_weight = {gamma!r}
[domain]
boundary = [[0.0, 0.0], [0.5, 0.0], [0.5, {H!r}], [0.0, {H!r}]]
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
[[probes]]
name = "top"
point = [0.25, {H!r}]
"""


def test_plane_stress_column_under_sudden_gravity(tmp_path):
    """H = 5, E = 2e7, nu = 0.3, 19 kN/m^3, plane stress: M = E / (1 - nu^2) (the sides held in
    x, no stress through the thickness), T1 = 4 H / sqrt(M / rho) = 0.1878 s; the top reaches
    twice the static settlement gamma H^2 / (2 M) at T1 / 2 and is back near 0 at T1
    (dt = T1 / 80); the energy total stays put (no friction, beta = 1/4). Measured: the peak
    2 x static to +1.5e-4 at T1 / 2 exactly, 2.5e-4 of it left at T1, the total within
    0.0066 J of the weight's 679 J of work."""
    H, E, nu, gamma = 5.0, 2.0e7, 0.3, 1.9e4
    M = E / (1 - nu**2)
    rho = gamma / G
    T1 = 4 * H / np.sqrt(M / rho)
    assert T1 == pytest.approx(0.1878, abs=1e-4)
    s = run(tmp_path, column(H, E, nu, gamma, T1 / 80, 1.05 * T1), "col")
    h = history(s, "top")
    t, uy = h[:, 0] - h[0, 0], h[:, 2]
    static = -gamma * H**2 / (2 * M)
    i = int(np.argmin(uy))
    assert uy[i] == pytest.approx(2 * static, rel=2e-3)
    assert t[i] == pytest.approx(T1 / 2, rel=0.013)        # one step of T1 / 80
    back = np.abs(t - T1).argmin()
    assert abs(uy[back]) < 0.01 * abs(2 * static)
    total = np.array([e["total"] for e in s["dynamic"]["energy"]])
    scale = abs(s["dynamic"]["energy"][len(total) // 2]["gravity"])
    assert np.ptp(total) < 1e-4 * scale
