"""Outside checks, second pass: the slope end to end with values of its own (BENCHMARKS 14
and 15): a 12 m slope with an 82 degree face whose 3 m tension crack stands dry and, with the
water rising, grows, cuts the mass off and hands it to the dynamic stage; and Hoek & Bray's
planar failure on another geometry held and not held by cohesion 2 % either side of FS = 1.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import run_cli

pytest.importorskip("petsc4py")


def slope(water: str = "", duration: float = 0.1) -> str:
    """A 12 m slope on 4 m of ground, face 82 degrees, a 3 m tension crack 2.5 m behind the
    crest edge, E = 5e7, nu = 0.28, 22 kN/m^3, strength 10 kPa, h = 0.8 (coarse)."""
    xc = 25.0 - 12.0 / np.tan(np.radians(82.0))
    return f"""[scene]
name = "sl"
[mesh]
size = 0.8
origin = [0.0173, 0.0291]
[material]
young = 5.0e7
poisson = 0.28
unit_weight = 2.2e4
tensile_strength = 1.0e4
[domain]
boundary = [[0, 0], [45, 0], [45, 4], [25, 4], [{xc!r}, 16], [0, 16]]
[[cracks]]
points = [[{xc - 2.5!r}, 16.0], [{xc - 2.5!r}, 13.0]]
{water}[fracture]
method = "interaction_integral"
growth_length = 2.4
[joints]
friction_angle = 30.0
cohesion = 3.0e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
[[probes]]
name = "crest"
point = [{xc!r}, 16.0]
[[probes]]
name = "mass"
point = [{xc - 1.0!r}, 12.0]
[analysis]
dynamic = "auto"
[dynamic]
duration = {duration!r}
time_step = 0.01
beta = 0.3025
gamma = 0.6
"""


def run(tmp_path, text: str, name: str, status: int = 0) -> dict:
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", f"out_{name}", "--quiet"], tmp_path)
    assert done.returncode == status, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    return json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())


def test_dry_slope_with_its_crack_stands_without_a_dynamic_stage(tmp_path):
    """BENCHMARKS 15, dry: no event, `stands` with the reason per tip, no dynamic stage; the
    crest settles by about gamma H^2 / (2 M) of the 16 m column (measured 40.4 mm)."""
    s = run(tmp_path, slope(), "dry")
    st = s["static"]
    assert s["status"] == "completed" and st["outcome"] == "stands" and st["events"] == 0
    assert st["reason"].startswith("crack 0 ") and "against 10.0" in st["reason"]
    assert "dynamic" not in s or s["dynamic"]["steps"] == 0
    assert not s["tips"][0]["grows"]
    E, nu = 5.0e7, 0.28
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    uy = s["probes"]["crest"][-1]["displacement"][1]
    assert -2.2e4 * 16.0**2 / (2 * M) == pytest.approx(uy, rel=0.15)


def test_rain_cuts_the_mass_off_and_the_dynamic_stage_starts_from_the_last_equilibrium(
        tmp_path):
    """Water rising from 13 m to 16 m in 0.5 m steps: growth starts at 14.5 m, 6 unstable
    events cut the mass off; the dynamic stage starts at rest from the static step solved at
    14.5 m before the first event (the probes' first dynamic record is that step's), in
    physical time after the static steps, and the mass moves out of the slope."""
    s = run(tmp_path, slope("[water]\nlevel = 16.0\nstart_level = 13.0\nincrements = 6\n"),
            "wet")
    st = s["static"]
    assert s["status"] == "completed" and st["outcome"] == "separated" and st["separated"]
    assert st["critical_water_level"] == 14.5 and st["water_level"] == 14.5
    assert s["bodies"] == 2 and all(e["unstable"] for e in s["events"])
    start = st["dynamic_start"]
    assert start["cause"] == "separated" and start["events_before"] == 0
    assert st["factor_of_safety"] is not None and st["safety"]["weight"] > 0
    d = s["dynamic"]
    assert d["offset"] == st["steps"] and d["steps"] == 10
    for probe in ("crest", "mass"):
        rec = s["probes"][probe]
        static = [r for r in rec if r["stage"] == "static" and r["step"] == start["static_step"]]
        dynamic = [r for r in rec if r["stage"] == "dynamic"]
        assert dynamic[0]["time"] == d["offset"]
        assert dynamic[0]["displacement"] == static[0]["displacement"]
        assert dynamic[-1]["time"] == pytest.approx(d["offset"] + 0.1)
    mass = [r["displacement"] for r in s["probes"]["mass"] if r["stage"] == "dynamic"]
    assert mass[-1][0] - mass[0][0] > 1e-3            # out of the slope (+x), measured 4 mm
    energy = d["energy"]
    assert energy[0]["kinetic"] == 0.0 and energy[-1]["kinetic"] > 0


H_, FACE, PLANE, Z, ZW, PHI, GAMMA = 16.0, 65.0, 28.0, 5.0, 3.0, 25.0, 2.4e4


def hoek_bray(c: float) -> float:
    from pmm.verify import exact
    return exact.hoek_bray_planar(H_, FACE, PLANE, Z, ZW, c, PHI, GAMMA, 9810.0)


def planar(c: float) -> str:
    return B.planar_slope_scene(H_, FACE, PLANE, Z, ZW, c, PHI, GAMMA, left=-50, depth=8,
                                right=15, origin=(0.0137, 0.0291))


def test_planar_failure_on_another_geometry_holds_and_slides_at_hoek_and_bray_s_one(
        tmp_path):
    """BENCHMARKS 14 with H = 16, face 65, plane 28, z = 5, z_w = 3, phi = 25, 24 kN/m^3, the
    tension crack and plane cut through, water drained at the toe: Hoek & Bray's FS = 1 at
    c = 18.26 kPa. At 1.02 c (FS 1.0047) the deformable model with contact holds the wedge;
    at 0.98 c (FS 0.9953) it finds no static equilibrium, the part sliding down the plane."""
    c1 = 18255.95
    assert hoek_bray(c1) == pytest.approx(1.0, abs=1e-6)
    s = run(tmp_path, planar(1.02 * c1), "holds")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    s = run(tmp_path, planar(0.98 * c1), "slides", status=1)
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]
    assert "slides along (0.8829, -0.4695)" in s["error"]       # (cos 28, -sin 28)
