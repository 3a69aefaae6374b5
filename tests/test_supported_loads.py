"""A boundary load on a supported edge: the support takes the held components, as a strong
support would (BENCHMARKS 1 with the exact tractions on every edge, rollers included)."""

from __future__ import annotations

import numpy as np
import pytest

from test_outside import last_step, run_scene, xy

pytest.importorskip("petsc4py")


@pytest.mark.parametrize("fix", ["x", "xy"])
def test_traction_on_a_roller_edge_is_taken_by_the_roller(tmp_path, fix):
    """Uniaxial tension: the exact traction on both ends, the left end also on rollers (or
    held in both components, with the bottom's y roller): the stress is uniform to round-off.
    Before, the left edge's x traction also pushed the weak (Nitsche) support off zero: the
    pieces along it read 98-110 kPa for 100 kPa."""
    s = 1.0e5
    ring = [[0, 0], [2, 0], [2, 1], [0, 1]]
    support = ('[[supports]]\nside = "left"\nfix = "x"\n[[supports]]\nside = "bottom"\n'
               'fix = "y"\n' if fix == "x" else
               '[[supports]]\nside = "left"\nfix = "xy"\n')
    summary = run_scene(tmp_path, f"""[scene]
name = "bar"
gravity = 0
plane = "stress"
[mesh]
size = 0.25
origin = [0.013, 0.021]
[material]
young = 1e8
poisson = {0.3 if fix == "x" else 0.0}
[domain]
boundary = {xy(ring)}
{support}[[loads]]
side = "right"
traction = [{s}, 0.0]
[[loads]]
side = "left"
traction = [{-s}, 0.0]
[analysis]
dynamic = "off"
""", "bar")
    assert summary["status"] == "completed"
    stress = np.concatenate(last_step(tmp_path, "bar", "bar.pvd").cell_data["stress"])
    assert np.abs(stress - [s, 0.0, 0.0]).max() < 1e-6 * s

