"""Outside checks, eighth pass: an inclined centre crack under biaxial load (BENCHMARKS 8
generalised), at angles, lengths and load ratios no earlier pass used, from SCENE.md and
docs/scene.md alone.

A square plate 20 a wide, gravity off, on rollers (left side in x, bottom in y), tractions
s_y on its top and s_x on its right side: the uniform field sigma_xx = s_x, sigma_yy = s_y. A
crack of half length a at beta degrees from x through the centre (`max_events = 0`, the
interaction integral). On the crack's line the normal and shear stress are
sigma_n = s_x sin^2 b + s_y cos^2 b, tau = (s_y - s_x) sin b cos b, so K_I = sigma_n sqrt(pi a),
K_II = tau sqrt(pi a) at both tips (the tip at +beta and the one at beta + 180 alike: a turn by
180 degrees maps the problem onto itself), and T = sigma_tt - sigma_nn = (s_x - s_y) cos 2b.
The tip's `kink_deg` (docs/scene.md `[fracture]`, interaction_integral): the first zero from 0
towards the MTS side of k_II(theta) = cos(theta/2)/2 [K_I sin theta + K_II (3 cos theta - 1)]
- T sqrt(8 l / pi) sin theta cos theta, l = growth_length (3 h by default); sigma_theta_max is
K_eq / sqrt(2 pi r0), K_eq = cos(tc/2) [K_I cos^2(tc/2) - 1.5 K_II sin tc] at the MTS angle tc,
r0 = 0.1 a by default. With `sampled_stress` the largest sigma_theta_theta at r0 and its
direction are those of the whole field, here Westergaard's (the crack's normal and shear
stress in the two complex potentials, the parallel stress added to sigma_xx).

- beta = 25, a = 0.5, h = 0.1 (a / 5), s_x = 30 kPa, s_y = 100 kPa: K_I = 109.66,
  K_II = 33.60 kPa m^0.5 (K_II / K_I = 0.31), T = -45.0 kPa; MTS -29.55, kink -19.42 deg.
- beta = 70, a = 0.3, h = 0.06 (a / 5), s_x = 100 kPa, s_y = -20 kPa (the crack opened by the
  lateral tension across a vertical compression): K_I = 83.45, K_II = -37.44 kPa m^0.5,
  T = -91.9 kPa; MTS +37.87, kink +19.72 deg.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from runner import run_scene

pytest.importorskip("petsc4py")


def plate(beta: float, a: float, h: float, sx: float, sy: float) -> str:
    W = 20 * a
    c = W / 2
    b = math.radians(beta)
    p0 = (c - a * math.cos(b), c - a * math.sin(b))
    p1 = (c + a * math.cos(b), c + a * math.sin(b))
    return f"""[scene]
name = "biax8"
gravity = 0.0
[mesh]
size = {h!r}
origin = [0.0123, 0.0371]
[material]
young = 5.0e7
poisson = 0.25
unit_weight = 2.0e4
tensile_strength = 1.0e9
[domain]
boundary = [[0, 0], [{W!r}, 0], [{W!r}, {W!r}], [0, {W!r}]]
[[cracks]]
points = [[{p0[0]!r}, {p0[1]!r}], [{p1[0]!r}, {p1[1]!r}]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "top"
traction = [0.0, {sy!r}]
[[loads]]
side = "right"
traction = [{sx!r}, 0.0]
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def by_hand(beta: float, a: float, sx: float, sy: float, l: float):
    """(K_I, K_II, T, MTS angle deg, local-symmetry kink deg, K_eq)."""
    b = math.radians(beta)
    root = math.sqrt(math.pi * a)
    KI = (sx * math.sin(b) ** 2 + sy * math.cos(b) ** 2) * root
    KII = (sy - sx) * math.sin(b) * math.cos(b) * root
    T = (sx - sy) * math.cos(2 * b)
    tc = 2 * math.atan((KI - math.sqrt(KI ** 2 + 8 * KII ** 2)) / (4 * KII))
    keq = math.cos(tc / 2) * (KI * math.cos(tc / 2) ** 2 - 1.5 * KII * math.sin(tc))

    def k2(th: float) -> float:
        return (math.cos(th / 2) / 2 * (KI * math.sin(th) + KII * (3 * math.cos(th) - 1))
                - T * math.sqrt(8 * l / math.pi) * math.sin(th) * math.cos(th))

    grid = np.linspace(0.0, tc, 2001)
    values = [k2(t) for t in grid]
    i = next(i for i in range(len(grid) - 1) if values[i] * values[i + 1] <= 0)
    kink = brentq(k2, grid[i], grid[i + 1])
    return KI, KII, T, math.degrees(tc), math.degrees(kink), keq


CASES = {
    # beta, a, h, s_x, s_y
    "25deg": (25.0, 0.5, 0.1, 3.0e4, 1.0e5),
    "70deg": (70.0, 0.3, 0.06, 1.0e5, -2.0e4),
}


def test_the_hand_values():
    KI, KII, T, tc, kink, _ = by_hand(25.0, 0.5, 3.0e4, 1.0e5, 0.3)
    assert (KI, KII, T) == (pytest.approx(109661.9, abs=0.1), pytest.approx(33603.3, abs=0.1),
                            pytest.approx(-44995.1, abs=0.1))
    assert tc == pytest.approx(-29.554, abs=1e-3) and kink == pytest.approx(-19.416, abs=1e-3)


@pytest.mark.parametrize("case", list(CASES))
def test_biaxially_loaded_inclined_crack(tmp_path, case):
    """Measured, 25 deg: K_I 108.78 / 109.60 (-0.8 / -0.06 %), K_II 33.27 / 33.28 (-1.0 %),
    T -44.99 / -45.47 kPa (0 / +1.0 %), kink -19.33 / -19.18 deg (by hand -19.42),
    sigma_theta_max 217.9 / 219.2 kPa (219.8); 70 deg: K_I 83.46 / 83.27 (0 / -0.2 %), K_II
    -37.25 / -37.19 (-0.5 / -0.7 %), T -91.83 / -92.25 (-0.1 / +0.4 %), kink 19.64 / 19.58
    (19.72), sigma_theta_max 237.4 / 236.9 (237.8)."""
    beta, a, h, sx, sy = CASES[case]
    KI, KII, T, _, kink, keq = by_hand(beta, a, sx, sy, 3 * h)
    s = run_scene(tmp_path, plate(beta, a, h, sx, sy), "biax8")
    assert s["status"] == "completed" and not s["warnings"]
    tips = s["tips"]
    assert len(tips) == 2
    directions = sorted(t["direction_deg"] % 360.0 for t in tips)
    assert directions == [pytest.approx(beta, abs=1e-9), pytest.approx(beta + 180.0, abs=1e-9)]
    for t in tips:
        assert not t["closed"]
        assert t["K_I"] == pytest.approx(KI, rel=0.02)
        assert t["K_II"] == pytest.approx(KII, rel=0.02)
        assert t["T"] == pytest.approx(T, rel=0.02)
        assert t["r0"] == pytest.approx(0.1 * a, rel=1e-9)
        assert t["kink_deg"] == pytest.approx(kink, abs=0.5)
        assert t["sigma_theta_max"] == pytest.approx(keq / math.sqrt(2 * math.pi * 0.1 * a),
                                                     rel=0.02)
        assert not t["grows"]


def westergaard_stt(beta: float, a: float, sx: float, sy: float, r0: float,
                    theta: np.ndarray) -> np.ndarray:
    """sigma_theta_theta of the whole (Westergaard) field of the inclined crack at distance r0
    from its tip, at angles theta (rad) from the crack's direction, in the crack's frame: the
    crack on (-a, a) under sigma_n (mode I, Z = sigma_n z / sqrt(z^2 - a^2)), tau (mode II,
    the same with tau) and the parallel stress sigma_t (sigma_xx gets sigma_t - sigma_n)."""
    b = math.radians(beta)
    sn = sx * math.sin(b) ** 2 + sy * math.cos(b) ** 2
    st = sx * math.cos(b) ** 2 + sy * math.sin(b) ** 2
    tau = (sy - sx) * math.sin(b) * math.cos(b)
    z = a + r0 * np.exp(1j * theta)
    y = z.imag
    root = np.sqrt(z - a) * np.sqrt(z + a)
    Z, dZ = z / root, -a * a / root ** 3
    sxx = sn * (Z.real - y * dZ.imag) + (st - sn) + tau * (2 * Z.imag + y * dZ.real)
    syy = sn * (Z.real + y * dZ.imag) - tau * y * dZ.real
    sxy = -sn * y * dZ.real + tau * (Z.real - y * dZ.imag)
    c, s = np.cos(theta), np.sin(theta)
    return sxx * s * s + syy * c * c - 2 * sxy * s * c


def test_westergaard_far_from_the_tip_is_the_remote_field():
    b = math.radians(25.0)
    far = westergaard_stt(25.0, 0.5, 3.0e4, 1.0e5, 1.0e4, np.array([0.0, math.pi / 2]))
    np.testing.assert_allclose(far, [3.0e4 * math.sin(b) ** 2 + 1.0e5 * math.cos(b) ** 2,
                                     3.0e4 * math.cos(b) ** 2 + 1.0e5 * math.sin(b) ** 2],
                               rtol=1e-3)


@pytest.mark.parametrize("r0", [0.05, 0.15])
def test_sampled_stress_of_the_biaxial_crack_is_the_whole_field(tmp_path, r0):
    """The 25-degree case with `sampled_stress` at r0 = 0.1 a (= h / 2) and 0.3 a: the largest
    sigma_theta_theta over -90..90 degrees and its direction, against the Westergaard field
    (230.83 kPa at -22.90 degrees, and 151.10 at -22.21; the K field alone would give 219.8 and
    126.9 kPa at the MTS -29.55). Measured: 230.37 / 231.59 kPa at -22.93 / -22.76 degrees, and
    151.23 / 151.81 at -22.11 / -21.92."""
    beta, a, h, sx, sy = CASES["25deg"]
    theta = np.radians(np.linspace(-90.0, 90.0, 18001))
    exact = westergaard_stt(beta, a, sx, sy, r0, theta)
    peak, at = exact.max(), math.degrees(theta[exact.argmax()])
    text = plate(beta, a, h, sx, sy).replace(
        'method = "interaction_integral"', f'method = "sampled_stress"\nr0 = {r0!r}')
    s = run_scene(tmp_path, text, "biax8")
    assert s["status"] == "completed"
    for t in s["tips"]:
        assert t["r0"] == pytest.approx(r0, rel=1e-12)
        assert t["sigma_theta_max"] == pytest.approx(peak, rel=0.015)
        assert t["kink_deg"] == pytest.approx(at, abs=0.6)
