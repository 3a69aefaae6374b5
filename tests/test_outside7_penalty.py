"""Outside checks, seventh pass: BENCHMARKS 13, the penalty patch, at pressures and stiffnesses
no earlier pass used, and the automatic penalty between two materials.

Two blocks 2 m wide, 1 m high each, stacked (touching along y = 1, no cohesion), the lower of
E = 5e9, the upper of E = 2e7 (nu 0.25 both, gravity off), on rollers (bottom in y, both sides
in x), a pressure p on top: uniform sigma_yy = -p in both, and the faces between them
interpenetrate by p / k_n. With `contact.penalty` k_n = 1e11 and p = 2 MPa: 2e-5 m; with the
automatic penalty, 100 x the softer body's E / h (docs/scene.md) = 100 x 2e7 / 0.25 = 8e9,
and p = 50 kPa: 6.25e-6 m. Read from the crack-face series (`gap_normal`, `sigma_n`) and from
two probes 1e-6 m either side of the interface (their jump is the penetration plus the strain
p / M over the 1e-6 m on each side, M = E (1 - nu) / ((1 + nu)(1 - 2 nu)): 0.4 % of it at
2 MPa on the soft block). Measured: sigma_n = p and gap_normal = -p / k_n at every point to
1.04e-5 at k_n = 1e11 (the two Gauss points of an edge alternate +-21 Pa about p) and 8.5e-7
with the automatic penalty; the probes' stresses to 3e-8, their jump to 1e-5.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

H = 0.25


def stacked(p: float, penalty: float | None) -> str:
    contact = "" if penalty is None else f"[contact]\npenalty = {penalty!r}\n"
    return f"""[scene]
name = "pp7"
gravity = 0.0
[mesh]
size = {H!r}
origin = [0.0217, 0.0093]
[materials.hard]
young = 5.0e9
poisson = 0.25
[materials.soft]
young = 2.0e7
poisson = 0.25
[[bodies]]
name = "lower"
material = "hard"
boundary = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
[[bodies]]
name = "upper"
material = "soft"
boundary = [[0.0, 1.0], [2.0, 1.0], [2.0, 2.0], [0.0, 2.0]]
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[loads]]
side = "top"
pressure = {p!r}
{contact}[analysis]
dynamic = "off"
[[probes]]
name = "above"
point = [0.713, 1.000001]
[[probes]]
name = "below"
point = [0.713, 0.999999]
"""


def last_faces(out: Path) -> dict:
    """The cell data of the crack-face series' last frame."""
    files = sorted((out / "pp7_cracks").glob("*.vtu"))
    m = meshio.read(files[-1])
    return {k: np.asarray(v[0]).ravel() for k, v in m.cell_data.items()}


@pytest.mark.parametrize("p, penalty, k_n", [(2.0e6, 1.0e11, 1.0e11),
                                             (5.0e4, None, 100 * 2.0e7 / H)])
def test_penetration_is_pressure_over_penalty(tmp_path, p, penalty, k_n):
    s = run_scene(tmp_path, stacked(p, penalty), "pp7")
    assert s["status"] == "completed"
    faces = last_faces(tmp_path / "out_pp7")
    closed = faces["state"] != 0
    assert closed.all()
    np.testing.assert_allclose(faces["sigma_n"], p, rtol=1e-4)
    np.testing.assert_allclose(faces["gap_normal"], -p / k_n, rtol=1e-4)
    above, below = (s["probes"][n][-1] for n in ("above", "below"))
    jump = above["displacement"][1] - below["displacement"][1]
    M = np.array([5.0e9, 2.0e7]) * 0.75 / (1.25 * 0.5)
    assert jump == pytest.approx(-p / k_n - p * 1e-6 * np.sum(1 / M), rel=1e-4)
    for r in (above, below):
        assert r["stress"][1] == pytest.approx(-p, rel=1e-6)
        assert r["stress"][0] == pytest.approx(-p * 0.25 / 0.75, rel=1e-6)
