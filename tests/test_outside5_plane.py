"""Outside checks, fifth pass: a crack in plane stress.

The pressurised crack of test_outside5_materials (5 m plate, a = 0.5 m, p = 100 kPa, E = 1e7,
nu = 0.3, gravity off, max_events = 0) in plane strain and in plane stress: under a load the
stress field, so K_I, K_II and T, do not depend on the plane; the opening does, by
E' = E / (1 - nu^2) in plane strain against E in plane stress: the plane-stress faces open
1 / (1 - nu^2) = 1.0989 times as far (measured 1.0968: the held base makes the field depend
on nu' a little; K_I 128.06 / 128.65 against 128.08 / 128.67 kPa m^0.5, T -103.9 kPa both). With `interaction_integral` a K computed with the other
plane's E' or kappa would differ by that much.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

SCENE = """[scene]
name = "pl"
plane = "{plane}"
gravity = 0.0
[mesh]
size = 0.1
origin = [0.0131, 0.0217]
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.5e5
[domain]
boundary = [[0, 0], [5, 0], [5, 5], [0, 5]]
[[cracks]]
points = [[2.0, 2.5], [3.0, 2.5]]
pressure = 1.0e5
[[supports]]
side = "bottom"
[fracture]
method = "{method}"
r0 = 0.05
max_events = 0
[analysis]
dynamic = "off"
"""


def opening_at_centre(out) -> float:
    """The largest gap_normal of the crack-face points within 0.05 m of the centre."""
    series = (out / "pl_cracks.pvd").read_text()
    m = meshio.read(out / re.findall(r'file="([^"]+)"', series)[-1])
    seg = np.concatenate([c.data for c in m.cells])
    mid = m.points[seg, :2].mean(axis=1)
    gap = np.concatenate([np.ravel(a) for a in m.cell_data["gap_normal"]])
    near = np.abs(mid[:, 0] - 2.5) < 0.05
    assert near.any()
    return float(gap[near].max())


@pytest.mark.parametrize("method", ["interaction_integral", "sampled_stress"])
def test_plane_stress_reads_the_same_K_and_opens_wider(tmp_path, method):
    runs = {p: run_scene(tmp_path, SCENE.format(plane=p, method=method), p)
            for p in ("strain", "stress")}
    strain, stress = (sorted(runs[p]["tips"], key=lambda t: t["point"][0])
                      for p in ("strain", "stress"))
    K = 1.0e5 * np.sqrt(np.pi * 0.5) * np.sqrt(1 / np.cos(np.pi * 0.5 / 5.0))
    for a, b in zip(strain, stress):
        assert a["K_I"] == pytest.approx(K, rel=0.01)
        assert b["K_I"] == pytest.approx(a["K_I"], rel=2e-3)
        assert b["T"] == pytest.approx(a["T"], rel=2e-3, abs=1e-3 * abs(a["K_I"]))
        assert b["sigma_theta_max"] == pytest.approx(a["sigma_theta_max"], rel=2e-3)
    ratio = opening_at_centre(tmp_path / "out_stress") / opening_at_centre(tmp_path / "out_strain")
    assert ratio == pytest.approx(1 / (1 - 0.3 ** 2), rel=5e-3)
