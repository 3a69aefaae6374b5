"""Outside checks, fifth pass: two materials, each crack judged by its own.

Two 5 m square plates side by side (apart), gravity off, the base of each held, each with a
centre crack of half length a = 0.5 m under a face pressure of 100 kPa: K_I = p sqrt(pi a)
times the finite-width factor sqrt(sec(pi a / W)) = 1.0254, 128.5 kPa m^0.5, whatever the
plate's modulus. The soft plate (E = 1e7) has `tensile_strength` = 150 kPa, the stiff one
(E = 1e9) `fracture_toughness` = 200 kPa m^0.5, i.e. a strength of K_IC / sqrt(2 pi r0) =
356.8 kPa at r0 = 0.05 m. With K_I / sqrt(2 pi r0) = 229 kPa the soft plate's crack grows at
both tips, the stiff one's does not.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")

SCENE = """[scene]
name = "mat"
gravity = 0.0
[mesh]
size = 0.1
origin = [0.0131, 0.0217]
[materials.soft]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.5e5
[materials.stiff]
young = 1.0e9
poisson = 0.2
fracture_toughness = 2.0e5
[[bodies]]
name = "a"
material = "soft"
boundary = [[0, 0], [5, 0], [5, 5], [0, 5]]
[[bodies]]
name = "b"
material = "stiff"
boundary = [[6, 0], [11, 0], [11, 5], [6, 5]]
[[cracks]]
points = [[2.0, 2.5], [3.0, 2.5]]
pressure = 1.0e5
[[cracks]]
points = [[8.0, 2.5], [9.0, 2.5]]
pressure = 1.0e5
[[supports]]
side = "bottom"
[fracture]
method = "interaction_integral"
r0 = 0.05
growth_length = 0.3
max_events = 2
[analysis]
dynamic = "off"
"""


def test_each_crack_takes_its_own_material_s_strength(tmp_path):
    """Measured: K_I 128.08 / 128.67 (soft, at its events) and 128.05 / 128.64 (stiff) kPa
    m^0.5 against 128.5; the soft crack grows straight on at both tips (0.19 and 179.83
    degrees), the stiff one stays."""
    s = run_scene(tmp_path, SCENE, "mat")
    K = 1.0e5 * np.sqrt(np.pi * 0.5) * np.sqrt(1 / np.cos(np.pi * 0.5 / 5.0))
    strength = {0: 1.5e5, 1: 2.0e5 / np.sqrt(2 * np.pi * 0.05)}
    for tip in s["tips"]:
        assert tip["strength"] == pytest.approx(strength[tip["crack"]], rel=1e-12)
    stiff = sorted([t for t in s["tips"] if t["crack"] == 1], key=lambda t: t["point"][0])
    assert [t["grows"] for t in stiff] == [False, False]
    assert [t["point"] for t in stiff] == [[8.0, 2.5], [9.0, 2.5]]
    events = sorted(s["events"], key=lambda e: e["from"][0])
    assert [e["crack"] for e in events] == [0, 0] and [e["step"] for e in events] == [1, 1]
    assert [e["from"] for e in events] == [[2.0, 2.5], [3.0, 2.5]]
    assert abs(abs(events[0]["angle_deg"]) - 180.0) < 1.0 and abs(events[1]["angle_deg"]) < 1.0
    for e, t in zip(events, stiff):                       # K does not depend on E
        assert e["K_I"] == pytest.approx(K, rel=0.01)
        assert t["K_I"] == pytest.approx(e["K_I"], rel=1e-3)
        assert t["sigma_theta_max"] < t["strength"] < strength[1] * 1.0000001
        assert e["sigma_theta_max"] > strength[0]
