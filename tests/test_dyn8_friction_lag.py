"""[dynamic] friction_lag: its default, its range, and the resolved scene keeping it (the
physics: tests/test_wet_incline_newmark.py, docs/scene.md [dynamic] Friction lag)."""

from __future__ import annotations

import tomllib

import pytest

from pmm.scene import FRICTION_LAG, SceneError, parse_scene, scene_document

BOX = """
[scene]
name = "box"
[mesh]
size = 1.0
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]
[[supports]]
side = "bottom"
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.1
"""


def test_the_default_is_a_hundredth_of_a_second_and_the_resolved_scene_keeps_it():
    scene = parse_scene(tomllib.loads(BOX))
    assert FRICTION_LAG == 0.01 and scene.dynamic.friction_lag == 0.01
    doc = scene_document(scene)
    assert doc["dynamic"]["friction_lag"] == 0.01
    again = parse_scene(tomllib.loads(BOX + "friction_lag = 0.0\n"))
    assert again.dynamic.friction_lag == 0.0


def test_a_negative_lag_is_refused_naming_the_key():
    with pytest.raises(SceneError) as err:
        parse_scene(tomllib.loads(BOX + "friction_lag = -0.01\n"), "k.toml")
    assert "dynamic.friction_lag" in str(err.value) and ">= 0" in str(err.value)
