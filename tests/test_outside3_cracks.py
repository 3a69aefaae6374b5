"""Outside checks, third pass: cracks under gravity and water with other values (BENCHMARKS 19
deeper, other nu, the water part-way up the crack; BENCHMARKS 12 on an inclined crack under
overburden, where the stress grows with depth along the crack), the sampled stress ahead of a
Griffith crack at other r0 (BENCHMARKS 20), and K at arbitrary tip positions (BENCHMARKS 6, 7,
8 with the tip anywhere in its triangle).

Closed forms: an edge crack in a half plane under a face load p(b) (b the depth) by Tada's
weight function, K_I = 2 / sqrt(pi a) int_0^a p(b) F(b/a) / sqrt(1 - (b/a)^2) db with
F = 1.3 - 0.3 (b/a)^(5/4) (1.1222 for a uniform load, 0.6844 for a linear one: BENCHMARKS 19's
0.683); a slipping centre crack with a net shear linear along it, tau(s) = t0 + t1 s:
K_II(+-a) = sqrt(pi a) (t0 +- t1 a / 2).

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
GAMMA_W = 9810.0


def edge_K(a: float, load) -> float:
    """K_I of an edge crack of depth a in a half plane under the face load ``load(b)``."""
    n = 20000
    th = (np.arange(n) + 0.5) * (np.pi / 2 / n)          # b = a sin(th)
    s = np.sin(th)
    return float(2 / np.sqrt(np.pi * a) * np.sum(load(a * s) * (1.3 - 0.3 * s**1.25))
                 * a * np.pi / 2 / n)


def test_weight_function_gives_the_uniform_and_linear_edge_crack_factors():
    assert edge_K(1.0, np.ones_like) / np.sqrt(np.pi) == pytest.approx(1.1215, abs=1.5e-3)
    assert edge_K(1.0, lambda b: b) / np.sqrt(np.pi) == pytest.approx(0.683, abs=2e-3)


# -- BENCHMARKS 19 with other values --------------------------------------------------------------

def hydro(a: float, nu: float, gamma: float, h: float, level_depth: float = 0.0) -> str:
    """A vertical edge crack a deep from the surface of a 10 a x 6 a body (rollers on the
    sides, base fixed) under gravity, water in it with its surface ``level_depth`` below the
    ground."""
    W, D = 10 * a, 6 * a
    return f"""[scene]
name = "hy"
[mesh]
size = {h!r}
origin = [0.0113, 0.0207]
[material]
young = 5.0e7
poisson = {nu!r}
unit_weight = {gamma!r}
tensile_strength = 1.0e9
[domain]
boundary = [[0.0, 0.0], [{W!r}, 0.0], [{W!r}, {D!r}], [0.0, {D!r}]]
[[cracks]]
points = [[{W / 2!r}, {D!r}], [{W / 2!r}, {D - a!r}]]
[water]
level = {D - level_depth!r}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def test_deep_water_filled_edge_crack_with_nu_0_3_opens(tmp_path):
    """a = 2 m, nu = 0.3, gamma = 20 kN/m^3: K0 gamma = 8.57 kPa/m below gamma_w, so the faces
    open under the net (gamma_w - K0 gamma) z: K_I = 0.684 x 1239 x a sqrt(pi a) = 4249;
    h = a/8: measured -7.9 % (first order in h, docs/scene.md: -6 to -10 % at a/10 for a
    strip), K_II 0.1 % of K_I."""
    a, nu, gamma = 2.0, 0.3, 2.0e4
    s = run(tmp_path, hydro(a, nu, gamma, a / 8), "open")
    K = edge_K(a, lambda b: (GAMMA_W - nu / (1 - nu) * gamma) * b)
    tip, = s["tips"]
    assert tip["closed"] is False
    assert -0.10 < tip["K_I"] / K - 1 < 0.0
    assert abs(tip["K_II"]) < 0.01 * K


def test_deep_water_filled_edge_crack_with_nu_0_35_stays_shut(tmp_path):
    """nu = 0.35: K0 gamma = 10.8 kPa/m above gamma_w: the faces close, K_I = 0, no growth
    (the mouth, where the net load vanishes, is all that opens: 32 of 34 points touch)."""
    s = run(tmp_path, hydro(2.0, 0.35, 2.0e4, 0.25), "shut")
    tip, = s["tips"]
    assert tip["closed"] is True and tip["K_I"] == 0.0 and tip["grows"] is False
    assert s["static"]["outcome"] == "stands"


def test_water_part_way_up_an_edge_crack(tmp_path):
    """nu = 0 (no lateral stress, so the faces open all along), a = 1.5 m, the water's surface
    0.5 m below the ground: the face load gamma_w (b - 0.5) below it; Tada's weight function
    gives K_I = 11371; h = a/8: measured -5.2 %."""
    a, dw = 1.5, 0.5
    s = run(tmp_path, hydro(a, 0.0, 2.0e4, a / 8, level_depth=dw), "part")
    K = edge_K(a, lambda b: GAMMA_W * np.maximum(b - dw, 0.0))
    tip, = s["tips"]
    assert tip["closed"] is False
    assert -0.08 < tip["K_I"] / K - 1 < 0.0


@pytest.mark.parametrize("nu, r0", [(0.35, 0.1), (0.4, 0.3)])
def test_sampled_stress_ahead_of_a_shut_crack_is_the_lateral_earth_pressure(tmp_path, nu, r0):
    """The shut crack (K_I = 0, K_II ~ 0) with sampled_stress: the largest sigma_theta_theta
    at r0 is the horizontal stress just below the tip, -K0 gamma (a + r0), straight ahead
    (the vertical stress off the axis is larger in compression); measured -22.63 kPa against
    -22.62 (nu = 0.35, r0 = 0.1) and -30.69 against -30.67 (nu = 0.4, r0 = 0.3), kink 0."""
    a, gamma = 2.0, 2.0e4
    text = hydro(a, nu, gamma, a / 8).replace('method = "interaction_integral"',
                                               f'method = "sampled_stress"\nr0 = {r0!r}')
    s = run(tmp_path, text, "shut")
    tip, = s["tips"]
    assert tip["closed"] is True and not tip["grows"]
    K0 = nu / (1 - nu)
    assert tip["sigma_theta_max"] == pytest.approx(-K0 * gamma * (a + r0), rel=3e-3)
    assert abs(tip["kink_deg"]) < 0.5


# -- BENCHMARKS 12 on an inclined crack under overburden ----------------------------------------

def slipping(a: float, beta: float, z0: float, phi: float, c: float, h: float,
             W: float, nu: float = 0.25, gamma: float = 2.0e4) -> str:
    """A centre crack (half length a, at beta from x) z0 deep in a W x W body on rollers,
    base fixed, under gravity: the overburden gamma z and the lateral K0 gamma z."""
    b = np.radians(beta)
    centre = np.array([W / 2, W - z0])
    e = a * np.array([np.cos(b), np.sin(b)])
    return f"""[scene]
name = "slip"
[mesh]
size = {h!r}
origin = [0.0113, 0.0207]
[material]
young = 5.0e8
poisson = {nu!r}
unit_weight = {gamma!r}
tensile_strength = 1.0e9
[domain]
boundary = [[0.0, 0.0], [{W!r}, 0.0], [{W!r}, {W!r}], [0.0, {W!r}]]
[[cracks]]
points = {xy([centre - e, centre + e])}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[joints]
friction_angle = {phi!r}
cohesion = {c!r}
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def slip_K(a, beta, z0, phi, c, nu=0.25, gamma=2.0e4):
    """|K_II| at the lower and the upper tip: the net shear tau - c - tan(phi) sigma_n of the
    uncracked field (both stresses proportional to the depth) linear along the crack."""
    b, mu, K0 = np.radians(beta), np.tan(np.radians(phi)), nu / (1 - nu)
    sy, sx = gamma * z0, K0 * gamma * z0
    sn = sx * np.sin(b)**2 + sy * np.cos(b)**2
    tau = (sy - sx) * np.sin(b) * np.cos(b)
    t0 = tau - c - mu * sn
    t1 = (tau - mu * sn) * (-np.sin(b)) / z0          # per m up the crack (the depth falls)
    return np.sqrt(np.pi * a) * (t0 - t1 * a / 2), np.sqrt(np.pi * a) * (t0 + t1 * a / 2)


def test_inclined_crack_under_overburden_slips_with_K_II_growing_with_depth(tmp_path):
    """a = 1, 45 degrees, 4 m deep in an 8 m body, nu = 0.25, phi = 20, c = 2 kPa: every
    face point slips, both tips closed with K_I = 0 and K_II from the net shear (lower tip
    10.45, upper 8.18 kPa m^0.5 by the linear closed form; h = a/8: measured -2.6 % and
    -7.0 %, -0.5 to -4.2 % and -3.7 to -7.0 % over 4 grid shifts),
    and both kink by the closed tip's shear angle +70.5 degrees (K_II < 0)."""
    a, beta, z0, phi, c, W = 1.0, 45.0, 4.0, 20.0, 2.0e3, 8.0
    s = run(tmp_path, slipping(a, beta, z0, phi, c, a / 8, W), "slip")
    lower, upper = slip_K(a, beta, z0, phi, c)
    assert s["contact"]["open"] == 0 and s["contact"]["stick"] == 0
    tips = sorted(s["tips"], key=lambda t: t["point"][1])
    for tip, K in zip(tips, (lower, upper)):
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert -0.10 < -tip["K_II"] / K - 1 < 0.0
        assert tip["kink_deg"] == pytest.approx(70.53, abs=0.1)
    assert abs(tips[0]["K_II"]) > abs(tips[1]["K_II"])


# -- BENCHMARKS 20 at other r0 --------------------------------------------------------------------

def griffith(a: float, p: float, h: float, r0: float, method: str, origin=(0.0131, 0.0173),
             half_width: float = 10.0) -> str:
    """The half of a pressurised Griffith crack (rollers on its bisector x = 0) in a plate
    2 half_width a square (20 a by default): the tip at (a, 0)."""
    w = half_width * a
    return f"""[scene]
name = "g"
gravity = 0
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 4.0e8
poisson = 0.22
tensile_strength = 1.0e12
[domain]
boundary = [[0.0, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [0.0, {w!r}]]
[[cracks]]
points = [[0.0, 0.0], [{a!r}, 0.0]]
pressure = {p!r}
[[supports]]
side = "left"
fix = "x"
[fracture]
method = "{method}"
r0 = {r0!r}
max_events = 0
[analysis]
dynamic = "off"
"""


@pytest.mark.parametrize("r0_over_a, tol", [(0.05, 0.005), (0.6, 0.02)])
def test_sampled_stress_ahead_of_a_griffith_crack_at_other_r0(tmp_path, r0_over_a, tol):
    """sigma_theta_max = p [x / sqrt(x^2 - a^2) - 1], x = a + r0, not the K field's
    K / sqrt(2 pi r0): h = a/8, measured -0.04 % at r0 = 0.05 a (below h), +1.3 % at 0.6 a
    (+1.1 % at 0.3 a; the K field would be +39 %, +223 %); the interaction integral's
    sigma_theta_max is the K field's (K_I -0.45 %); kinks within 0.5 degree. Those were
    measured in a 20 a plate before the tip nodes; with a node on the tip the 20 a plate's own
    finite size shows (K_I +0.9 %, sigma_theta_max +1.8 / +4.2 / +5.8 % at r0 = 0.05 / 0.3 /
    0.6 a, not shrinking with h), so the plate is 40 a: K_I -0.03 %, sigma_theta_max within
    0.5 % at 0.05 a and +1.5 % at 0.3 a and 0.6 a (80 a: K_I -0.27 %, +0.8 % and +0.4 %)."""
    a, p = 0.5, 1.0e5
    r0 = r0_over_a * a
    x = a + r0
    full = p * (x / np.sqrt(x * x - a * a) - 1)
    s = run(tmp_path, griffith(a, p, a / 8, r0, "sampled_stress", half_width=20.0), "sampled")
    tip, = s["tips"]
    assert tip["sigma_theta_max"] == pytest.approx(full, rel=tol)
    assert abs(tip["kink_deg"]) < 0.6
    K = tip["K_I"]
    assert K == pytest.approx(p * np.sqrt(np.pi * a), rel=0.01)
    s = run(tmp_path, griffith(a, p, a / 8, r0, "interaction_integral", half_width=20.0),
            "integral")
    assert s["tips"][0]["sigma_theta_max"] == pytest.approx(K / np.sqrt(2 * np.pi * r0),
                                                            rel=1e-4)   # K_eq: K_II ~ 0


# -- K at arbitrary tip positions -----------------------------------------------------------------

def edge_strip(W: float, a: float, s: float, h: float, origin) -> str:
    """BENCHMARKS 7: an edge crack a deep in a strip W wide and 2.4 W high, both ends pulled
    by s (held only on a segment h long at the back of the crack's line, where the symmetric
    answer does not move)."""
    H = 1.2 * W
    return f"""[scene]
name = "e"
gravity = 0
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 3.0e8
poisson = 0.3
tensile_strength = 1.0e12
[domain]
boundary = [[0.0, {-H!r}], [{W!r}, {-H!r}], [{W!r}, {H!r}], [0.0, {H!r}]]
[[cracks]]
points = [[0.0, 0.0], [{a!r}, 0.0]]
[[supports]]
segment = [[{W!r}, {-h / 2!r}], [{W!r}, {h / 2!r}]]
[[loads]]
side = "top"
traction = [0.0, {s!r}]
[[loads]]
side = "bottom"
traction = [0.0, {-s!r}]
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def inclined(beta: float, a: float, s: float, h: float, origin) -> str:
    """BENCHMARKS 8: a centre crack at beta in a plate 20 a square, s along y."""
    b = np.radians(beta)
    end = np.array([a * np.cos(b), a * np.sin(b)])
    w = 10 * a
    return f"""[scene]
name = "i"
gravity = 0
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 2.0e8
poisson = 0.3
tensile_strength = 1.0e12
[domain]
boundary = [[{-w!r}, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [{-w!r}, {w!r}]]
[[cracks]]
points = {xy([-end, end])}
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "top"
traction = [0.0, {s!r}]
[fracture]
method = "interaction_integral"
r0 = {0.1 * a!r}
growth_length = {3 * h!r}
max_events = 0
[analysis]
dynamic = "off"
"""


def origins(h: float, n: int):
    """n x n shifts of the grid, so that the tips fall all over their triangles."""
    return [((i + 0.37) / n * h, (j + 0.61) / n * h * np.sqrt(3) / 2)
            for i in range(n) for j in range(n)]


def brown_srawley(r: float) -> float:
    return 1.122 - 0.231 * r + 10.55 * r**2 - 21.71 * r**3 + 30.382 * r**4


def test_edge_crack_K_at_a_fourth_of_the_tip_positions(tmp_path):
    """BENCHMARKS 7 at a/W = 0.4, h = a/10, one grid shift of the 16 of the slow sweep below
    (measured there before the tip nodes: K_I -17.2 % to -7.4 %, mean -11.9 %; with a node on
    the tip these four read -4.7 % to -3.9 %)."""
    W, a, s_ = 1.0, 0.4, 1.0e5
    K = s_ * np.sqrt(np.pi * a) * brown_srawley(a / W)
    errors = []
    for k, origin in enumerate(origins(a / 10, 4)[::5]):
        s = run(tmp_path, edge_strip(W, a, s_, a / 10, origin), f"e{k}")
        errors.append(s["tips"][0]["K_I"] / K - 1)
    assert all(-0.06 < e < -0.03 for e in errors), errors


@slow
def test_K_error_distribution_over_tip_positions(tmp_path):
    """16 grid shifts each (the tip all over its triangle); measured (before the tip nodes):
    Griffith (a = 0.5, h = a/10, interaction integral): K_I -0.42 % to +0.61 %, mean +0.20 %
    (with them, in the 20 a plate: +0.5 to +1.2 %, its own finite size; now in a 40 a plate);
    edge crack a/W = 0.4, h = a/10: K_I -17.2 % to -7.4 %, mean -11.9 %;
    inclined 30 degrees, h = a/5, both tips (32): K_I -3.5 % to +1.0 % (mean -1.3 %),
    K_II -4.1 % to +0.7 % (mean -1.8 %), T -0.7 % to +2.3 %."""
    a, p = 0.5, 1.0e5
    e = [run(tmp_path, griffith(a, p, a / 10, 0.1 * a, "interaction_integral", o, 20.0),
             f"g{k}")["tips"][0]["K_I"] / (p * np.sqrt(np.pi * a)) - 1
         for k, o in enumerate(origins(a / 10, 4))]
    assert -0.009 < min(e) and max(e) < 0.009            # docs/scene.md: -0.9 to +0.9 %
    W, a, s_ = 1.0, 0.4, 1.0e5
    K = s_ * np.sqrt(np.pi * a) * brown_srawley(a / W)
    e = [run(tmp_path, edge_strip(W, a, s_, a / 10, o), f"e{k}")["tips"][0]["K_I"] / K - 1
         for k, o in enumerate(origins(a / 10, 4))]
    assert -0.07 < min(e) and max(e) < -0.02            # -17.2 to -7.4 % before the tip nodes
    a, beta = 0.5, np.radians(30.0)
    K0 = s_ * np.sqrt(np.pi * a)
    KI, KII = K0 * np.cos(beta)**2, K0 * np.sin(beta) * np.cos(beta)
    tips = [t for k, o in enumerate(origins(a / 5, 4))
            for t in run(tmp_path, inclined(30.0, a, s_, a / 5, o), f"i{k}")["tips"]]
    eI = np.array([t["K_I"] / KI - 1 for t in tips])
    eII = np.array([t["K_II"] / KII - 1 for t in tips])
    assert -0.045 < eI.min() and eI.max() < 0.02
    assert -0.05 < eII.min() and eII.max() < 0.02
