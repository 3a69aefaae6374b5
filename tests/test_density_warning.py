"""A density that disagrees with unit_weight / gravity is taken as given, with a warning
(the body then falls at unit_weight / density, which a user who typed one of the two wrong
would not expect); one that agrees, or none, gives no warning."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.scene import load_scene

pytest.importorskip("petsc4py")

SCENE = """[scene]
name = "fall"
[mesh]
size = 1.0
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
{density}
[domain]
boundary = [[0, 0], [2, 0], [2, 2], [0, 2]]
[analysis]
static = false
dynamic = "on"
"""


class Warnings:
    def __init__(self):
        self.messages: list[str] = []

    def warn(self, message: str) -> None:
        self.messages.append(message)


@pytest.mark.parametrize("density,warned", [("", False), ("density = 2038.7", False),
                                            ("density = 3000.0", True)])
def test_density_against_unit_weight(tmp_path, density, warned):
    from pmm.dynamic_stage import densities
    path = tmp_path / "fall.toml"
    path.write_text(SCENE.format(density=density))
    scene = load_scene(path)
    w = Warnings()
    rho = densities(scene, w)
    expected = 3000.0 if warned else (2038.7 if density else 2.0e4 / scene.gravity)
    assert np.allclose(rho, expected)
    assert bool(w.messages) == warned
    if warned:
        assert "falls at 6.667 m/s^2" in w.messages[0]
        assert "unit_weight / gravity = 2038.7" in w.messages[0]
