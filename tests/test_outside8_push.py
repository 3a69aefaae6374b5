"""Outside checks, eighth pass: two free blocks, one pushed into the other, keep the momentum
of the push (Newton's third law at the contact in the dynamic stage), from SCENE.md alone.

Gravity off, no supports, `static = false`: block a (0.4 m square, density 2000, so
m = 320 kg/m) and block b, the same, 0.01 m to its right; a traction q = 10 kPa pushes a's left
side, F = 4000 N/m. Until the gap closes a moves alone, x_a = F t^2 / (2 m) (at t = 0.04 s);
from then on the blocks collide and part again, but the forces between them cancel, so their
centre of mass moves as F t^2 / (2 (2 m)) whatever happens at the contact (the mean of the
centroids' motion, to the blocks' vibration), and the centroids come no closer than the
blocks' elastic compression allows.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")

F, M = 4000.0, 320.0

SCENE = """[scene]
name = "push8"
gravity = 0.0
[mesh]
size = 0.05
origin = [0.0137, 0.0213]
[material]
young = 1.0e8
poisson = 0.25
density = 2000.0
[[bodies]]
name = "a"
boundary = [[0, 0], [0.4, 0], [0.4, 0.4], [0, 0.4]]
[[bodies]]
name = "b"
boundary = [[0.41, 0], [0.81, 0], [0.81, 0.4], [0.41, 0.4]]
[[loads]]
segment = [[0, 0], [0, 0.4]]
traction = [1.0e4, 0.0]
[joints]
friction_angle = 20.0
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.2
time_step = 0.001
[output]
every = 10
[[probes]]
name = "a"
point = [0.2, 0.2]
[[probes]]
name = "b"
point = [0.61, 0.2]
"""


def test_the_pushed_pair_keeps_the_momentum_of_the_push(tmp_path):
    """Measured: a alone within 1.7e-3 of F t^2 / (2 m) over 0.015-0.035 s (its centroid's
    share of the push's elastic wave); b moves from 0.041 s; the mean of the two centroids
    within 1.3e-3 of F t^2 / (4 m) from 0.02 s on, 3.7e-4 from 0.05 s (the blocks' own
    vibration), 0.125002 of 0.125 m at 0.2 s, while a and b part and meet again (a 7.1 mm
    ahead of b's travel at 0.2 s). The centroids come 0.51 mm closer than at the start during
    the impacts: the blocks' elastic compression (strain about v / c = 0.5 / 224 over 0.4 m),
    not an overlap."""
    s = run_scene(tmp_path, SCENE, "push8")
    assert s["status"] == "completed" and s["dynamic"]["steps"] >= 200
    rec = {n: [r for r in s["probes"][n] if r["stage"] == "dynamic"] for n in ("a", "b")}
    t = np.array([r["time"] for r in rec["a"]])
    xa = np.array([r["displacement"][0] for r in rec["a"]])
    xb = np.array([r["displacement"][0] for r in rec["b"]])
    alone = (t > 0.015) & (t < 0.035)
    np.testing.assert_allclose(xa[alone], F * t[alone] ** 2 / (2 * M), rtol=4e-3)
    assert np.all(xb[t < 0.035] == 0.0)
    assert xb[-1] > 0.1                                  # the push reached b
    later = t >= 0.02
    np.testing.assert_allclose((xa + xb)[later] / 2, F * t[later] ** 2 / (4 * M), rtol=3e-3)
    settled = t >= 0.05
    np.testing.assert_allclose((xa + xb)[settled] / 2, F * t[settled] ** 2 / (4 * M), rtol=1e-3)
    assert (0.01 + xb - xa).min() > -1.5e-3
