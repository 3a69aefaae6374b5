"""Outside checks, fifth pass: the slope in two layers of two materials.

test_outside5_mirror's slope (face 82 degrees, 3 m tension crack 2.5 m behind the crest)
as two bodies: soil (E = 5e7, 22 kN/m^3, strength 10 kPa) above y = 10 m on rock (E = 5e8,
25 kN/m^3), bonded by their interface (phi 35, c = 20 kPa, tension 10 kPa). The rain grows
the crack at 15 m of water straight down to the rock (a segment that meets a boundary stops
there), cutting off a 3.3 m wide column that stands on the rock: its weight (about
383 kN/m) against the water in the crack (about 123 kN/m), so on the rock's interface it
slides at a factor of about (20 x 3.3 + 383 tan 35) / 123 = 2.7 and does not topple.

The crack path alone does not hold that column: its seat is the other body. Measured before
the fix in pmm.static_stage (_stop_separated): factor of safety 0.000 (rigid block) with a
seat of nothing (the crack gives no base to stand on), as outside4 found for the scene's own
crack (fixed there in safety_of_cut_off); now null, and the reason says it rests on 'base'.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")

XC = 25.0 - 12.0 / np.tan(np.radians(82.0))
X10 = 25.0 - 6.0 / np.tan(np.radians(82.0))

SCENE = f"""[scene]
name = "lay"
[mesh]
size = 0.8
origin = [0.0173, 0.0291]
[materials.soil]
young = 5.0e7
poisson = 0.28
unit_weight = 2.2e4
tensile_strength = 1.0e4
[materials.rock]
young = 5.0e8
poisson = 0.25
unit_weight = 2.5e4
tensile_strength = 1.0e6
[[bodies]]
name = "base"
material = "rock"
boundary = {toml_points([(0, 0), (45, 0), (45, 4), (25, 4), (X10, 10), (0, 10)])}
[[bodies]]
name = "top"
material = "soil"
boundary = {toml_points([(0, 10), (X10, 10), (XC, 16), (0, 16)])}
[[interfaces]]
bodies = ["base", "top"]
friction_angle = 35.0
cohesion = 2.0e4
tensile_strength = 1.0e4
[[cracks]]
points = {toml_points([(XC - 2.5, 16.0), (XC - 2.5, 13.0)])}
[water]
level = 16.0
start_level = 13.0
increments = 6
[fracture]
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
[analysis]
dynamic = "auto"
[dynamic]
duration = 0.1
time_step = 0.01
beta = 0.3025
gamma = 0.6
[[probes]]
name = "crest"
point = [{XC!r}, 16.0]
"""


def test_a_column_cut_off_onto_the_rock_gets_no_factor_on_the_crack_alone(tmp_path):
    s = run_scene(tmp_path, SCENE, "lay")
    st = s["static"]
    assert st["separated"] and st["outcome"] == "separated"
    assert st["critical_water_level"] == 15.0
    (event,) = s["events"]
    assert event["reached"] == "boundary or crack" and event["to"][1] == pytest.approx(10.0)
    assert abs(event["angle_deg"] + 90.0) < 1.0
    assert st["factor_of_safety"] is None and st.get("safety") is None
    assert "rests on body 'base'" in st["reason"]
    assert s["dynamic"]["steps"] == 10
