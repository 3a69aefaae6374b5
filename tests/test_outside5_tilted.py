"""Outside checks, fifth pass: tilted geometry.

The soft plate of test_outside5_materials (5 m square, a centre crack of half length 0.5 m
under 100 kPa, gravity off, its base held) turned as a whole by 17 and by -62 degrees about
its centre, off the grid's directions: the same K_I (the grid cuts it differently: to 1 %),
no K_II to speak of (below 1 % of K_I), and the crack grows straight on, along the turned
crack at both tips. Measured: upright K_I 128.67 / 128.08 kPa m^0.5, K_II -0.51 / 0.47, growth
at 0.19 / 179.83 degrees; at 17: 128.17 / 127.93, K_II 0.75 / -0.52, 17.19 / -163.28; at
-62: 128.20 / 128.17, -61.89 / 117.90.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")


def plate(turn: float) -> str:
    c = np.radians(turn)
    R = np.array([[np.cos(c), -np.sin(c)], [np.sin(c), np.cos(c)]])
    centre = np.array([2.5, 2.5])
    at = lambda p: [centre + R @ (np.array(q, float) - centre) for q in p]  # noqa: E731
    ring = at([(0, 0), (5, 0), (5, 5), (0, 5)])
    return f"""[scene]
name = "tilt"
gravity = 0.0
[mesh]
size = 0.1
origin = [0.0131, 0.0217]
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.5e5
[domain]
boundary = {toml_points(ring)}
[[cracks]]
points = {toml_points(at([(2.0, 2.5), (3.0, 2.5)]))}
pressure = 1.0e5
[[supports]]
segment = {toml_points(ring[:2])}
[fracture]
method = "interaction_integral"
r0 = 0.05
growth_length = 0.3
max_events = 2
[analysis]
dynamic = "off"
"""


def first_events(s: dict) -> list[dict]:
    return sorted([e for e in s["events"] if e["step"] == 1], key=lambda e: e["angle_deg"])


@pytest.mark.parametrize("turn", [17.0, -62.0])
def test_a_tilted_pressurised_crack_reads_and_grows_as_the_upright_one(tmp_path, turn):
    upright = first_events(run_scene(tmp_path, plate(0.0), "upright"))
    tilted = first_events(run_scene(tmp_path, plate(turn), "tilted"))
    assert len(upright) == len(tilted) == 2
    K = np.mean([e["K_I"] for e in upright])
    for e in tilted:
        assert e["K_I"] == pytest.approx(K, rel=0.01)
        assert abs(e["K_II"]) < 0.01 * e["K_I"]
        assert e["closed"] is False
    directions = sorted(((turn + d + 180.0) % 360.0) - 180.0 for d in (0.0, 180.0))
    got = sorted(e["angle_deg"] for e in tilted)
    assert np.allclose(got, directions, atol=1.0)
