"""Outside checks, sixth pass: BENCHMARKS 15, the Lin & Ku slope itself, dry.

The paper's slope (reference/, section 4; SCENE.md's example geometry): 15 m high on 5 m of
ground, a 60 degree face, the 2 m tension crack 3 m behind the crest, E = 71.82 MPa,
nu = 0.3, 23.6 kN/m^3, strength 11.97 kPa, new faces phi 28 and c 3.59 kPa, growth 1.2 m
(3 elements of h = 0.4), the left and bottom boundaries fixed, the paper's criterion
(sampled_stress). Dry it must stay put: no event, no dynamic stage, the tip closed. By hand,
at the tip (2 m deep) the ground's weight presses the faces with the lateral stress
K0 gamma z = 0.4286 x 47.2 = 20.2 kPa (K0 = nu / (1 - nu) of a laterally confined column),
which is what sigma_theta_theta at r0 straight ahead samples; the crest settles about
gamma H^2 / (2 M) of the 20 m column, 48.8 mm. Measured: sigma_theta_max -21.77 kPa, the crest
-42.45 mm; 2 ranks the same to 4e-10.
"""

from __future__ import annotations

import os

import pytest

from runner import run_scene

pytest.importorskip("petsc4py")

SCENE = """[scene]
name = "linku"
[mesh]
size = 0.4
origin = [0.0137, 0.0211]
[material]
young = 71.82e6
poisson = 0.3
unit_weight = 23.6e3
tensile_strength = 11.97e3
[domain]
boundary = [[0, 0], [60, 0], [60, 5], [38.66, 5], [30, 20], [0, 20]]
[[cracks]]
points = [[27.0, 20.0], [27.0, 18.0]]
[fracture]
growth_length = 1.2
[joints]
friction_angle = 28.0
cohesion = 3.59e3
[[supports]]
side = "left"
[[supports]]
side = "bottom"
[analysis]
dynamic = "auto"
[[probes]]
name = "crest"
point = [30.0, 20.0]
"""


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE6_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE6_SLOW=1 (about 25 s)")
def test_the_dry_lin_ku_slope_stays_put_on_one_and_two_ranks(tmp_path):
    one = run_scene(tmp_path, SCENE, "one")
    two = run_scene(tmp_path, SCENE, "two", ranks=2)
    for s in (one, two):
        st = s["static"]
        assert s["status"] == "completed" and st["outcome"] == "stands"
        assert st["events"] == 0 and not st["separated"] and s["events"] == []
        assert s.get("dynamic", {}).get("steps", 0) == 0
        (tip,) = s["tips"]
        assert tip["closed"] and tip["K_I"] == 0.0 and not tip["grows"]
        assert tip["sigma_theta_max"] == pytest.approx(-0.3 / 0.7 * 23.6e3 * 2.0, rel=0.15)
        M = 71.82e6 * 0.7 / (1.3 * 0.4)
        settle = s["probes"]["crest"][-1]["displacement"][1]
        assert -1.2 * 23.6e3 * 20.0**2 / (2 * M) < settle < -0.7 * 23.6e3 * 20.0**2 / (2 * M)
    assert two["ranks"] == 2
    for key in ("sigma_theta_max", "K_II", "T"):
        assert two["tips"][0][key] == pytest.approx(one["tips"][0][key], rel=1e-8), key
    assert two["probes"]["crest"][-1]["displacement"] == pytest.approx(
        one["probes"]["crest"][-1]["displacement"], rel=1e-9)
