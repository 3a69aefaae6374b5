"""Outside checks, seventh pass: BENCHMARKS 12, a closed crack under compression and shear,
at angles, frictions and cohesions no earlier pass ran (the suite's is a horizontal crack,
sigma_xx = sigma_yy = -100 kPa, tau = 40 kPa, phi 20, no cohesion).

Written from SCENE.md alone: a 10 m square plate, gravity off, E = 5e7, nu = 0.25, on rollers
(left side in x, bottom in y), a pressure p = 100 kPa on its top: the uniform field
sigma_yy = -p, sigma_xx = 0. A centre crack of half length a = 1 m at beta degrees from x
(its own `joints` law, no growth: `max_events = 0`, the interaction integral) carries the
normal compression sigma_n = p cos^2 beta and the shear tau = p sin beta cos beta. It slips
when tau > c + sigma_n tan phi, and then K_II = (tau - c - sigma_n tan phi) sqrt(pi a) at both
tips, K_I = 0 (closed); a crack that sticks has no K_II to speak of (the sticking shear
springs, 0.4 k_n, carry the shear across).

h = 0.1 m = a/10 (docs/scene.md: a closed crack's K_II within -1 % there); the plate is 10 a
wide, so the finite plate adds about 1 % more. Each test's docstring gives what was measured.
With a face pressure the friction takes the effective normal stress sigma_n - p.
A defect found: at 60 degrees the slipping faces hold about half of their cohesion (the
strict xfail below). The tests marked slow run only with PMM_OUTSIDE7_SLOW=1.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")

SLOW = pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE7_SLOW"),
                          reason="over 10 s: set PMM_OUTSIDE7_SLOW=1")

P, A = 1.0e5, 1.0
CENTRE = np.array([5.013, 4.987])


def plate(beta: float, phi: float, cohesion: float, pressure: float = 0.0) -> str:
    b = np.radians(beta)
    d = A * np.array([np.cos(b), np.sin(b)])
    return f"""[scene]
name = "shear7"
gravity = 0.0
[mesh]
size = 0.1
origin = [0.0037, 0.0061]
[material]
young = 5.0e7
poisson = 0.25
tensile_strength = 1.0e9
[domain]
boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
[[cracks]]
points = {toml_points([CENTRE - d, CENTRE + d])}
joints = {{ friction_angle = {phi!r}, cohesion = {cohesion!r} }}
pressure = {pressure!r}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "top"
pressure = {P!r}
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def driving_shear(beta: float, phi: float, cohesion: float, pressure: float = 0.0) -> float:
    """tau - c - (sigma_n - pressure) tan phi on the crack (Pa), negative when it sticks."""
    b = np.radians(beta)
    sigma_n, tau = P * np.cos(b) ** 2 - pressure, P * np.sin(b) * np.cos(b)
    return tau - cohesion - sigma_n * np.tan(np.radians(phi))


def sheared(tmp_path, beta: float, phi: float, cohesion: float) -> tuple[dict, float]:
    """The run's summary and the closed form's K_II magnitude (0 when the crack sticks)."""
    s = run_scene(tmp_path, plate(beta, phi, cohesion), "shear7")
    assert s["status"] == "completed" and len(s["tips"]) == 2 and not s["events"]
    return s, max(driving_shear(beta, phi, cohesion), 0.0) * np.sqrt(np.pi * A)


def test_slipping_crack_with_cohesion_at_30_degrees(tmp_path):
    """beta = 30, phi = 0, c = 10 kPa: sigma_n = 75, tau = 43.3 kPa, K_II = 33.3 kPa
    sqrt(pi a) = 59.02 kPa m^0.5 at both tips (opposite signs of the tips' direction: the
    same slip), K_I = 0, closed. Measured |K_II| 59.40 / 59.81 (+0.6 / +1.3 %); without the
    cohesion it would be 76.7."""
    s, K = sheared(tmp_path, 30.0, 0.0, 1.0e4)
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.03)


def test_face_pressure_lowers_the_friction_of_a_closed_crack(tmp_path):
    """Effective stress: beta = 30, phi = 30, c = 0 and a face pressure of 30 kPa
    (`cracks.pressure`): dry the faces would be at the limit (sigma_n tan phi = 43.3 kPa =
    tau); with the pressure they carry (75 - 30) tan 30 = 26.0 kPa and slip under the rest,
    K_II = 17.3 kPa sqrt(pi a) = 30.70 kPa m^0.5; still closed (the pressure is below the
    75 kPa of compression). Measured |K_II| 30.58 / 31.25 (-0.4 / +1.8 %)."""
    s = run_scene(tmp_path, plate(30.0, 30.0, 0.0, pressure=3.0e4), "wet7")
    K = driving_shear(30.0, 30.0, 0.0, 3.0e4) * np.sqrt(np.pi * A)
    assert K == pytest.approx(30.70e3, rel=1e-3)
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.03)


@pytest.mark.xfail(strict=True, reason=(
    "measured: beta = 60, phi = 15, c = 5 kPa: |K_II| 59.97 / 60.47 kPa m^0.5 against "
    "56.01 (+7.1 / +8.0 %; phi 15 without cohesion +0.2 / +1.0 %, phi 0 with c 5 kPa "
    "+6.8 / +7.4 %): the slipping faces' normal stress alternates from one contact point to "
    "the next (the two Gauss points of a piece edge: 68, 0, 11, 0, 36, 0, 47 kPa ...), 32 to "
    "40 of the 78 points stand open, and an open point carries no cohesion, so the faces hold "
    "about half of c; one tip then reads open (K_I -52 Pa m^0.5). With `contact.penalty` "
    "5e9 (10 E / h, not the automatic 100 E / h) 4 points stand open and phi 0, c 5 kPa "
    "gives +0.3 / +0.9 %; at h = a/20 the default penalty still leaves 35 of 158 points "
    "open, +4.3 / +5.0 %. Cause (measured): not the cohesion nor the friction coupling "
    "(phi 0, c 0 opens 40 of 78 too): sticking, sigma_n is 25.0 kPa at every point; slipping, "
    "it alternates from one grid-edge crossing to the next (65, 68 | -12, -14 | 60, 62 kPa: "
    "the two Gauss points either side of a crossing agree), the instability of multipliers "
    "at every edge crossing of a cut mesh (Bechet, Moes & Wohlmuth 2009) under the stiff "
    "penalty; Lobatto points at the edge ends make it worse, one midpoint per edge leaves 3-5 "
    "open near the tips. Deciding the tearing by the mean compression of the face within "
    "1.5 h mends this test (+1.0 / +0.6 %, none open; 75 degrees +13 % -> +0.4 %) but lets "
    "test_outside3_slope's planar mass at factor 0.97 stand (also with the Coulomb limit "
    "taken from that mean): not kept"))
def test_slipping_crack_with_cohesion_at_60_degrees(tmp_path):
    """beta = 60, phi = 15, c = 5 kPa: sigma_n = 25, tau = 43.3 kPa, K_II = 31.6 kPa
    sqrt(pi a) = 56.01 kPa m^0.5; the faces are pressed shut, so both tips are closed."""
    s, K = sheared(tmp_path, 60.0, 15.0, 5.0e3)
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.03)


@pytest.mark.xfail(strict=True, reason=(
    "measured: beta = 60, phi = 0, c = 0: 40 of the 78 contact points stand open on faces "
    "pressed shut by 25 kPa (every other grid-edge crossing: sigma_n 70 and -17 kPa in turn "
    "once all slip); K_II is right (+0.3 / +0.8 %) only because friction-free open points "
    "carry nothing anyway"))
def test_frictionless_face_pressed_shut_stays_closed_as_it_slips(tmp_path):
    """beta = 60, phi = 0, c = 0: the faces slip freely under tau = 43.3 kPa, pressed shut by
    25 kPa: no contact point should open."""
    s, K = sheared(tmp_path, 60.0, 0.0, 0.0)
    assert s["contact"]["open"] == 0
    for tip in s["tips"]:
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.02)


@pytest.mark.xfail(strict=True, reason=(
    "measured: beta = 75, phi = 15, c = 5 kPa (K_II 32.27 kPa m^0.5): +13.3 / +12.8 %, 31 of "
    "84 points open, both tips read open; beta = 80, phi = 0, c = 2 kPa (26.77): +7.9 / "
    "+8.1 %, 49 of 88 open: the 60 degree defect, larger on steeper, less compressed cracks"))
@pytest.mark.parametrize("beta, phi, cohesion", [(75.0, 15.0, 5.0e3), (80.0, 0.0, 2.0e3)])
def test_steep_slipping_crack_keeps_its_cohesion(tmp_path, beta, phi, cohesion):
    """Steeper cracks pressed shut by less (sigma_n 6.70 and 3.02 kPa): K_II within 3 %."""
    s, K = sheared(tmp_path, beta, phi, cohesion)
    for tip in s["tips"]:
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.03)


@SLOW
def test_slipping_crack_with_friction_at_45_degrees(tmp_path):
    """beta = 45, phi = 10, c = 0: sigma_n = tau = 50 kPa, K_II = 41.18 kPa sqrt(pi a) =
    73.00 kPa m^0.5. Measured 73.30 / 73.27 (+0.4 %)."""
    s, K = sheared(tmp_path, 45.0, 10.0, 0.0)
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert abs(tip["K_II"]) == pytest.approx(K, rel=0.02)


@SLOW
@pytest.mark.parametrize("beta, phi, cohesion", [(20.0, 30.0, 0.0), (45.0, 0.0, 6.0e4)])
def test_crack_that_friction_or_cohesion_holds_has_no_K(tmp_path, beta, phi, cohesion):
    """Friction (beta = 20, phi = 30: tau 32.1 kPa against sigma_n tan phi = 51.0) or cohesion
    alone (beta = 45, phi = 0, c = 60 kPa against tau = 50) holds the faces: they stick, and
    K_II is below 1 % of tau sqrt(pi a) (56.9 and 88.6 kPa m^0.5). Measured |K_II| 46 / 62 and
    119 / 65 Pa m^0.5; every contact point sticks (two of 86 slip at c = 60 kPa)."""
    s, K = sheared(tmp_path, beta, phi, cohesion)
    assert K == 0.0
    b = np.radians(beta)
    tau = P * np.sin(b) * np.cos(b)
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert abs(tip["K_II"]) < 0.01 * tau * np.sqrt(np.pi * A)
