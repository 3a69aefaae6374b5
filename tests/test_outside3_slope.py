"""Outside checks, third pass: the slope end to end with values not tried before.

Hoek & Bray's planar failure (BENCHMARKS 14) on a 12 m slope, face 65, plane 28 degrees, a
4 m tension crack, written as one crack cut through from the start: the factor of safety in
summary.json dry, with 2 m of water in the tension crack, and at 1.03 and 0.97 (the deformable
model stands and finds no static equilibrium); a second, dead-end tension crack behind the
first (which crashed the run before: the cracks' vertex counts differed); a 10 m slope that
stands dry and, with water to the crest, grows a crack that cuts its mass off, hands it to the
dynamic stage and reports a factor of safety below 1; the water level at which growth
starts, at h and h/2 (slow).

The tests marked ``slow`` (each over 10 s) run only with PMM_OUTSIDE3_SLOW=1.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from runner import run_scene as run

pytest.importorskip("petsc4py")

slow = pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE3_SLOW"),
                          reason="over 10 s: set PMM_OUTSIDE3_SLOW=1")


# -- Hoek & Bray's planar failure -----------------------------------------------------------------

H, FACE, PLANE, Z, GAMMA = 12.0, 65.0, 28.0, 4.0, 21.0e3
XB = -(H - Z) / np.tan(np.radians(PLANE))          # the tension crack's x


def planar(zw: float, c: float, phi: float, extra_crack: bool = False) -> str:
    """The slope's toe at (0, 0), the crest at (-H cot(face), H); the tension crack Z deep at
    XB and the plane from its foot to the toe, one crack; water zw deep in the tension crack."""
    crest = -H / np.tan(np.radians(FACE))
    water = f"[water]\nlevel = {H - Z + zw!r}\n" if zw > 0 else ""
    behind = (f"[[cracks]]\npoints = [[{XB - 3.0!r}, {H!r}], [{XB - 3.0!r}, {H - 5.0!r}]]\n"
              if extra_crack else "")
    return f"""[scene]
name = "pl"
[mesh]
size = 1.0
origin = [0.0173, 0.0411]
[material]
young = 1.0e9
poisson = 0.25
unit_weight = {GAMMA!r}
[domain]
boundary = [[{-3 * H!r}, {-H / 2!r}], [{H!r}, {-H / 2!r}], [{H!r}, 0.0], [0.0, 0.0], [{crest!r}, {H!r}], [{-3 * H!r}, {H!r}]]
[[cracks]]
points = [[{XB!r}, {H!r}], [{XB!r}, {H - Z!r}], [0.0, 0.0]]
{behind}{water}[[supports]]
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


def hoek_bray(zw: float, c: float, phi: float) -> float:
    from pmm.verify import exact
    return exact.hoek_bray_planar(H, FACE, PLANE, Z, zw, c, phi, GAMMA, 9810.0)


@pytest.mark.parametrize("zw, c, phi", [(0.0, 10.0e3, 32.0), (2.0, 10.0e3, 32.0)])
def test_planar_factor_of_safety_dry_and_with_water_part_way(tmp_path, zw, c, phi):
    """Dry: 1.3744; 2 m of water in the 4 m tension crack: 1.2208; the mass stands."""
    s = run(tmp_path, planar(zw, c, phi), "fs")
    assert s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] == pytest.approx(hoek_bray(zw, c, phi), rel=1e-6)
    assert s["static"]["safety"]["method"] == "planar (Hoek & Bray)"


def test_planar_mass_stands_at_1_03_and_not_at_0_97(tmp_path):
    """2.5 m of water, phi = 25, c = 15.43 kPa (1.03) and 12.32 kPa (0.97): the deformable
    model with contact agrees with limit equilibrium, and summary.json carries the factor
    in both (failed: exit 1, "no static equilibrium", the mass sliding down the 28 degree
    plane, (cos 28, -sin 28))."""
    from scipy.optimize import brentq
    c_hi, c_lo = (brentq(lambda c: hoek_bray(2.5, c, 25.0) - f, 0.0, 1e6) for f in (1.03, 0.97))
    s = run(tmp_path, planar(2.5, c_hi, 25.0), "holds")
    assert s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] == pytest.approx(1.03, rel=1e-6)
    s = run(tmp_path, planar(2.5, c_lo, 25.0), "slides", status=1)
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]
    assert "slides along (0.8829, -0.4695)" in s["error"]
    assert s["static"]["factor_of_safety"] == pytest.approx(0.97, rel=1e-6)


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=slow)])
def test_a_second_tension_crack_behind_the_cut_leaves_the_factor_alone(tmp_path, ranks):
    """A dead-end vertical crack 3 m behind the tension crack (2 points, the cut 3): the
    factor is still the cut-off mass's, 1.03 (before the fix: exit 1, "ValueError: setting an
    array element with a sequence", from the cracks given to shapely as one array)."""
    from scipy.optimize import brentq
    c = brentq(lambda c: hoek_bray(2.5, c, 25.0) - 1.03, 0.0, 1e6)
    s = run(tmp_path, planar(2.5, c, 25.0, extra_crack=True), "two", ranks=ranks)
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] == pytest.approx(1.03, rel=1e-6)
    assert "the mass crack 0 cuts off stands" in s["static"]["reason"]


# -- a slope whose crack grows ------------------------------------------------------------------------

def slope(face: float, water: str = "", h: float = 0.8, dynamic: str = "auto") -> str:
    """A 10 m slope on 4 m of ground (toe at x = 22), E = 5e7, nu = 0.3, 25 kN/m^3 (K0 gamma =
    10.7 kPa/m above gamma_w: deep faces stay shut), strength 8 kPa, a 3 m tension crack 2 m
    behind the crest; interaction integral, growth 3 h."""
    crest = 22.0 - 10.0 / np.tan(np.radians(face))
    xc = crest - 2.0
    return f"""[scene]
name = "sl"
[mesh]
size = {h!r}
origin = [0.0173, 0.0291]
[material]
young = 5.0e7
poisson = 0.3
unit_weight = 2.5e4
tensile_strength = 8.0e3
[domain]
boundary = [[0, 0], [37, 0], [37, 4], [22, 4], [{crest!r}, 14], [0, 14]]
[[cracks]]
points = [[{xc!r}, 14.0], [{xc!r}, 11.0]]
{water}[fracture]
method = "interaction_integral"
growth_length = 2.4
max_events = 20
[joints]
friction_angle = 30.0
cohesion = 3.0e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
dynamic = "{dynamic}"
[dynamic]
duration = 0.05
time_step = 0.01
beta = 0.3025
gamma = 0.6
"""


def test_dry_slope_stands_and_the_wet_one_fails_into_the_dynamic_stage(tmp_path):
    """80 degree face. Dry: no event, `stands`, the tip closed (K_I = 0) below the strength,
    no dynamic stage. Water to the crest: the crack grows (5 events at h = 0.8, the first
    at the water level given, every one unstable), cuts the mass off to the face, the
    factor of safety of the mass is below 1 (measured 0.870, rigid block) and the dynamic
    stage runs."""
    s = run(tmp_path, slope(80.0), "dry")
    st = s["static"]
    assert s["status"] == "completed" and st["outcome"] == "stands" and st["events"] == 0
    tip, = s["tips"]
    assert tip["closed"] is True and tip["K_I"] == 0.0 and not tip["grows"]
    assert st["factor_of_safety"] is None
    assert "dynamic" not in s or s["dynamic"]["steps"] == 0
    s = run(tmp_path, slope(80.0, "[water]\nlevel = 14.0\n"), "wet")
    st = s["static"]
    assert s["status"] == "completed" and st["outcome"] == "separated" and st["separated"]
    assert st["critical_water_level"] == 14.0 and st["events"] >= 3
    assert all(e["unstable"] for e in s["events"])
    end = s["cracks"][0]["points"][-1]
    assert end[1] >= 4.0 - 1e-6 or end[0] >= 22.0          # out through the face or the toe
    assert 0.0 < st["factor_of_safety"] < 1.0
    assert s["dynamic"]["steps"] > 0


@slow
def test_critical_water_level_at_h_and_h_over_2(tmp_path):
    """The water rising from 11 m to 14 m in 12 steps of 0.25 m: growth starts at 12.25 m at
    h = 0.8 and at h = 0.4 (before the tip nodes K was first order low in h and the coarser
    mesh needed 12.5 m); in both the path runs down to the fixed base (the part cut off held
    there)."""
    rain = "[water]\nlevel = 14.0\nstart_level = 11.0\nincrements = 12\n"
    levels = []
    for h in (0.8, 0.4):
        s = run(tmp_path, slope(80.0, rain, h=h, dynamic="off"), f"rain{h}")
        levels.append(s["static"]["critical_water_level"])
        assert s["static"]["separated"] and s["static"].get("held_parts") == 1
    assert levels == [12.25, 12.25]


def standing_fs(zw: float, c: float, phi: float) -> float:
    """Hoek & Bray's form with the water standing at its level on the whole plane down to
    the toe (water.exit = "standing"): U = gamma_w A (level - mean height of the plane)."""
    pp, pf = np.radians(PLANE), np.radians(FACE)
    A = (H - Z) / np.sin(pp)
    W = GAMMA * H**2 * ((1 - (Z / H)**2) / np.tan(pp) - 1 / np.tan(pf)) / 2
    U = 9810.0 * A * (H - Z + zw - (H - Z) / 2)
    V = 9810.0 * zw**2 / 2
    return float((c * A + (W * np.cos(pp) - U - V * np.sin(pp)) * np.tan(np.radians(phi)))
                 / (W * np.sin(pp) + V * np.cos(pp)))


def test_standing_water_on_the_plane_enters_the_factor(tmp_path):
    """water.exit = "standing": 2.5 m in the tension crack standing on the plane down to the
    toe (6.5 m of head on average against 1.25 m drained), phi = 25 and c = 39.4 kPa, for
    1.03 by that closed form (1.494 drained): summary.json's factor is it. The deformable
    model finds no static equilibrium there (the plane opens under the uplift near the toe
    and loses its cohesion; with joints.tensile_strength = 1 GPa it stands, at 0.97 too):
    see test_outside3_defects for the factor then reported."""
    from scipy.optimize import brentq
    c = brentq(lambda c: standing_fs(2.5, c, 25.0) - 1.03, 0.0, 1e6)
    text = planar(2.5, c, 25.0).replace("[water]\n", '[water]\nexit = "standing"\n')
    s = run(tmp_path, text, "standing", status=1)
    assert "no static equilibrium" in s["error"]
    assert s["static"]["factor_of_safety"] == pytest.approx(1.03, rel=1e-6)
    assert hoek_bray(2.5, c, 25.0) == pytest.approx(1.494, abs=1e-3)
