"""Outside checks, fifth pass: the slope end to end, mirrored and in other units.

A scene and its mirror image (x -> -x, the grid's origin mirrored too, so that the triangular
grid maps onto itself) are the same problem: the rain must start the crack at the same water
level, grow it along the mirrored path (event angles 180 - a, K_I equal, K_II and the kink of
opposite sign), cut the same mass off and give it the same factor of safety. The same slope
written in N, mm, MPa (gravity 9810 mm/s^2, water 9.81e-6 N/mm^3) and scaled to kilometres
(E, strengths and cohesion scaled with the length, so that the strains are the same) must give
the same events, with K in the units of the scene (MPa mm^0.5: x 1e-6 sqrt(1000); scaled by
1000: x 1000^1.5).

Measured before the fix of pmm.fracture.tips.MIN_POINT_WEIGHT (1e-6 h, now 1e-4 h): the
mirrored slope's crack face held two contact points of 9.3e-7 m (1.17e-6 h) at the tip itself,
open (the jump vanishes at a tip), and the tip read open: at 13 m of water K_I 3818 Pa m^0.5
against 0 (closed) in the slope facing +x, at 14 m 14012 against 0; the mirrored crack grew
at 14.0 m, the other at 14.5 m, and down to the fixed base instead of out at the toe.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from runner import run_cli, run_pmm, run_scene, toml_points

pytest.importorskip("petsc4py")

H_FACE = 12.0 / np.tan(np.radians(82.0))
XC = 25.0 - H_FACE                       # the crest edge


def slope(sign: float = 1.0, scale: float = 1.0, units: str = "si", water: bool = True,
          levels: tuple[float, float, int] = (13.0, 15.0, 4), max_events: int = 50,
          dynamic: str = "off") -> str:
    """test_outside2_slope's 12 m slope (face 82 degrees, 3 m tension crack 2.5 m behind the
    crest edge, E = 5e7, nu = 0.28, 22 kN/m^3, strength 10 kPa, c = 3 kPa, phi = 30, h = 0.8),
    facing +x (sign 1) or -x (sign -1), lengths times ``scale``; ``units`` "mm" writes it in
    N, mm, MPa."""
    s = scale
    pts = lambda p: toml_points([(sign * x * s, y * s) for x, y in p])  # noqa: E731
    young, gamma, strength, cohesion, gw, g = 5.0e7, 2.2e4, 1.0e4, 3.0e3, 9810.0, 9.81
    if units == "mm":
        young, gamma, strength, cohesion, gw, g = 50.0, 2.2e-5, 0.01, 0.003, 9.81e-6, 9810.0
    else:                                    # scaled: stresses grow with the length
        young, strength, cohesion = young * s, strength * s, cohesion * s
    low, high, n = levels
    rain = (f"[water]\nlevel = {high * s!r}\nstart_level = {low * s!r}\nincrements = {n}\n"
            f"unit_weight = {gw!r}\n") if water else ""
    return f"""[scene]
name = "sl"
gravity = {g!r}
[mesh]
size = {0.8 * s!r}
origin = [{sign * 0.0173 * s!r}, {0.0291 * s!r}]
[material]
young = {young!r}
poisson = 0.28
unit_weight = {gamma!r}
tensile_strength = {strength!r}
[domain]
boundary = {pts([(0, 0), (45, 0), (45, 4), (25, 4), (XC, 16), (0, 16)])}
[[cracks]]
points = {pts([(XC - 2.5, 16.0), (XC - 2.5, 13.0)])}
{rain}[fracture]
method = "interaction_integral"
growth_length = {2.4 * s!r}
max_events = {max_events}
[joints]
friction_angle = 30.0
cohesion = {cohesion!r}
[[supports]]
side = "{'left' if sign > 0 else 'right'}"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
dynamic = "{dynamic}"
"""


@pytest.fixture(scope="module")
def rain(tmp_path_factory) -> dict:
    """The slope facing +x under the rain 13 -> 15 m (one run for the tests below)."""
    return run_scene(tmp_path_factory.mktemp("rain"), slope(), "rain")


def mirrored_angle(a: float) -> float:
    """The direction of a segment mirrored in x, in (-180, 180]."""
    m = 180.0 - a
    return m - 360.0 if m > 180.0 else m


@pytest.mark.parametrize("level", [13.0, 14.0])
def test_a_shut_tension_crack_reads_the_same_facing_either_way(tmp_path, level):
    """One water level, no growth: the tip is closed (K_I = 0) both ways, sigma_theta_max and
    T equal, K_II and the kink (the MTS shear angle) of opposite sign."""
    tips = []
    for sign in (1.0, -1.0):
        s = run_scene(tmp_path, slope(sign, levels=(level, level, 1), max_events=0)
                      .replace("start_level", "# start_level").replace("increments", "# n"),
                      f"lv{sign:+.0f}")
        tips.append(s["tips"][0])
    right, left = tips
    assert right["closed"] and left["closed"]
    assert right["K_I"] == left["K_I"] == 0.0
    assert left["K_II"] == pytest.approx(-right["K_II"], rel=1e-5)
    assert left["T"] == pytest.approx(right["T"], rel=1e-5)
    assert left["sigma_theta_max"] == pytest.approx(right["sigma_theta_max"], rel=1e-5)
    assert left["kink_deg"] == pytest.approx(-right["kink_deg"], abs=1e-6)
    assert abs(right["kink_deg"]) == pytest.approx(70.5288, abs=1e-3)


def test_the_rain_cuts_the_same_mass_off_facing_either_way(tmp_path, rain):
    """Water rising 13 -> 15 m in 0.5 m steps: measured growth from 14.5 m, 6 unstable events
    out at the toe, factor of safety 12.05 (rigid block) facing either way."""
    runs = [rain, run_scene(tmp_path, slope(-1.0), "rain-1")]
    right, left = runs
    for s in runs:
        assert s["static"]["separated"] and s["static"]["outcome"] == "separated"
        assert s["static"]["critical_water_level"] == 14.5
    assert len(left["events"]) == len(right["events"]) == 6
    for a, b in zip(right["events"], left["events"]):
        assert b["step"] == a["step"]
        assert b["to"][0] == pytest.approx(-a["to"][0], abs=1e-4)
        assert b["to"][1] == pytest.approx(a["to"][1], abs=1e-4)
        assert b["angle_deg"] == pytest.approx(mirrored_angle(a["angle_deg"]), abs=1e-3)
        assert b["K_I"] == pytest.approx(a["K_I"], rel=1e-4)
        assert b["K_II"] == pytest.approx(-a["K_II"], rel=1e-4, abs=1.0)
    assert right["events"][-1]["to"][1] == pytest.approx(4.0)          # out at the toe
    assert left["static"]["factor_of_safety"] == pytest.approx(
        right["static"]["factor_of_safety"], rel=1e-4)


def test_with_sampled_stress_the_rain_cuts_the_same_mass_facing_either_way(tmp_path):
    """The paper's criterion, water 13 -> 17 m in 0.5 m steps: measured growth from 15.5 m,
    4 events, factor 0.3066 (0.3071 before the body-force term of the interaction integral took
    its tip-centred quadrature), mirrored."""
    runs = [run_scene(tmp_path, slope(sign, levels=(13.0, 17.0, 8)).replace(
        '"interaction_integral"', '"sampled_stress"'), f"ss{sign:+.0f}", status=1)
        for sign in (1.0, -1.0)]        # the mass slides: with dynamic "off", exit 1
    right, left = runs
    for s in runs:
        assert s["static"]["separated"] and s["static"]["outcome"] == "failed"
        assert "no static equilibrium" in s["error"]
        assert s["static"]["critical_water_level"] == 15.5
        assert len(s["events"]) == 4
    for a, b in zip(right["events"], left["events"]):
        assert b["to"][0] == pytest.approx(-a["to"][0], abs=1e-4)
        assert b["to"][1] == pytest.approx(a["to"][1], abs=1e-4)
        assert b["angle_deg"] == pytest.approx(mirrored_angle(a["angle_deg"]), abs=1e-3)
        assert b["sigma_theta_max"] == pytest.approx(a["sigma_theta_max"], rel=1e-5)
    assert left["static"]["factor_of_safety"] == pytest.approx(
        right["static"]["factor_of_safety"], rel=1e-5)
    assert right["static"]["factor_of_safety"] == pytest.approx(0.30665, abs=1e-4)


def test_a_column_cut_off_between_two_tension_cracks_gets_no_factor_on_one(tmp_path):
    """A second, 2 m tension crack 6 m behind the crest edge, water 13 -> 16 m: measured
    growth from 14.5 m, crack 1 kinking in shear (-19.47 degrees, closed tips) down to meet
    crack 0 at (20.84, 10.35) after 8 events, cutting off the column between the two cracks,
    mirrored exactly. That column stands on crack 1's path and against crack 0's faces (the
    ground beyond crack 0 still holds at the toe): before the fix in pmm.static_stage it got
    0.708 (planar Hoek & Bray) on crack 1's path alone, crack 0's faces and water left out;
    now no factor, the reason naming crack 0."""
    runs = []
    for sign in (1.0, -1.0):
        second = toml_points([(sign * (XC - 6.0), 16.0), (sign * (XC - 6.0), 14.0)])
        text = slope(sign, levels=(13.0, 16.0, 6)).replace(
            "[water]", f"[[cracks]]\npoints = {second}\n[water]")
        runs.append(run_scene(tmp_path, text, f"two{sign:+.0f}"))
    right, left = runs
    for s in runs:
        st = s["static"]
        assert st["outcome"] == "separated" and st["critical_water_level"] == 14.5
        assert len(s["events"]) == 8 and s["events"][-1]["crack"] == 1
        assert st["factor_of_safety"] is None
        assert "bounded by crack 0 too" in st["reason"]
    for a, b in zip(right["events"], left["events"]):
        assert (b["step"], b["crack"]) == (a["step"], a["crack"])
        assert b["angle_deg"] == pytest.approx(mirrored_angle(a["angle_deg"]), abs=1e-3)
    assert right["events"][-1]["to"] == pytest.approx([20.8422, 10.3524], abs=1e-3)


@pytest.mark.parametrize("units,scale,k_factor", [("mm", 1000.0, 1e-6 * np.sqrt(1000.0)),
                                                   ("si", 1000.0, 1000.0 ** 1.5)])
def test_the_rain_in_millimetres_and_at_kilometre_scale(tmp_path, rain, units, scale, k_factor):
    """The same slope in N, mm, MPa, and as a 12 km slope: the same critical level (x 1000),
    the same path (angles to 1e-3 degrees), K_I and K_II times the unit factor, the same
    factor of safety."""
    base = rain
    other = run_scene(tmp_path, slope(scale=scale, units=units), f"{units}{scale:g}")
    assert other["static"]["critical_water_level"] == pytest.approx(
        base["static"]["critical_water_level"] * scale)
    assert other["static"]["separated"]
    assert len(other["events"]) == len(base["events"]) == 6
    for a, b in zip(base["events"], other["events"]):
        assert b["angle_deg"] == pytest.approx(a["angle_deg"], abs=1e-3)
        assert np.allclose(b["to"], np.array(a["to"]) * scale, atol=1e-4 * scale)
        assert b["K_I"] == pytest.approx(a["K_I"] * k_factor, rel=1e-4)
        assert b["K_II"] == pytest.approx(a["K_II"] * k_factor, rel=1e-4)
    assert other["static"]["factor_of_safety"] == pytest.approx(
        base["static"]["factor_of_safety"], rel=1e-4)


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE5_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE5_SLOW=1")
def test_the_rain_on_two_ranks(tmp_path):
    """mpirun -n 2 (11 s): the same critical level, path (to 1e-5 m) and factor (measured
    12.04855 against 12.04829 on one rank)."""
    (tmp_path / "sl.toml").write_text(slope())
    one = run_cli(["sl.toml", "--out", "one", "--quiet"], tmp_path)
    two = run_pmm(["sl.toml", "--out", "two", "--quiet"], tmp_path, ranks=2)
    assert one.returncode == 0 and two.returncode == 0, two.stderr[-2000:]
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s2["ranks"] == 2
    assert s2["static"]["critical_water_level"] == s1["static"]["critical_water_level"]
    assert len(s2["events"]) == len(s1["events"]) == 6
    for a, b in zip(s1["events"], s2["events"]):
        assert np.allclose(a["to"], b["to"], atol=1e-5)
        assert b["K_I"] == pytest.approx(a["K_I"], rel=1e-5)
    assert s2["static"]["factor_of_safety"] == pytest.approx(s1["static"]["factor_of_safety"],
                                                             rel=1e-4)


def test_the_dynamic_stage_after_the_cut_in_millimetres(tmp_path):
    """The rain slope handed over to 0.05 s of dynamics (dt 0.01, 0.3025 / 0.6), in SI and
    in N, mm, MPa: the crest's displacement x 1000 and stress x 1e-6 at every step (measured
    to 6e-12 m and 2.5e-6 Pa of 0.04 m and 2.1 kPa), the same kinetic energy (J/m = N/mm
    x mm/mm: 1909.05 both)."""
    runs = {}
    for units, scale in (("si", 1.0), ("mm", 1000.0)):
        text = slope(scale=scale, units=units, dynamic="auto") + f"""[dynamic]
duration = 0.05
time_step = 0.01
beta = 0.3025
gamma = 0.6
[[probes]]
name = "crest"
point = [{XC * scale!r}, {16.0 * scale!r}]
"""
        s = run_scene(tmp_path, text, f"dyn{units}")
        assert s["dynamic"]["steps"] == 5
        rec = [r for r in s["probes"]["crest"] if r["stage"] == "dynamic"]
        runs[units] = (np.array([[r["time"], *r["displacement"], *r["stress"]] for r in rec]),
                       s["dynamic"]["energy"][-1]["kinetic"])
    (si, k_si), (mm, k_mm) = runs["si"], runs["mm"]
    assert si.shape == mm.shape == (6, 6)
    assert np.allclose(mm[:, 0], si[:, 0])
    assert np.allclose(mm[:, 1:3] / 1000.0, si[:, 1:3], rtol=1e-7, atol=1e-9)
    assert np.allclose(mm[:, 3:] * 1e6, si[:, 3:], rtol=1e-7, atol=1e-3)
    assert np.abs(si[:, 1:3]).max() > 0.03                     # it moved
    # the interaction integral's parts are snapped to 1e-9 h (pmm.fracture.sif): the snap
    # lands on other binary digits in mm than in m, so the path and the motion after the cut
    # agree to round-off amplified by the run of events (measured 3.6e-7 in the kinetic energy)
    assert k_mm == pytest.approx(k_si, rel=2e-6)
