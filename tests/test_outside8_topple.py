"""Outside checks, eighth pass: a block on the edge of a shelf, standing and toppling about the
edge, from SCENE.md and docs/scene.md alone.

A fixed shelf (1 m x 0.3 m, its top at y = 0 and its edge, the corner, at x = 0) and on it a
block 0.4 m wide, 0.8 m tall (E = 5e9, 20 kN/m^3), friction 45 degrees (no sliding: at the
start of a topple the pivot needs a friction ratio of 0.09), h = 0.05. By statics, a rigid
block stands when its centroid is over the shelf (x_c < 0) and topples about the corner when
it is beyond (x_c > 0). Toppling from rest about the corner, the turn theta (clockwise) obeys
I_O theta'' = m g (x_c cos theta + 0.4 sin theta), I_O = m ((0.4^2 + 0.8^2) / 12 + x_c^2 +
0.4^2) (a pendulum upside down; scipy integrates it).

Measured: with the centroid 3 mm inside the edge (0.75 % of the width) the static stage finds
no equilibrium, "body 'block' rotates clockwise about (-0.003966, 0)": the pivot it tests is
the outermost contact point of the block's bottom edge, 4 mm in from the shelf's corner, not
the corner (the contact points are sampled inside each piece edge; nothing stands at the end
of the overlap); 10 and 20 mm inside it stands. The toppling block (x_c = +0.05 m) turns
8.4-10.7 % ahead of the rigid rotation about the corner over 0.1-0.5 s, and within 1.1 % of the
rotation about a pivot 5 mm in (the measured centre of its turn, from its probes: (-0.004 to
-0.005, 0)). Both strict xfails: the pivot is h / 12 to h / 10 inside the edge.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from runner import run_scene

pytest.importorskip("petsc4py")

G = 9.81
WIDTH, HEIGHT = 0.4, 0.8


def shelf(xc: float, dynamic: bool) -> str:
    """The block with its centroid at x = ``xc`` (the shelf's edge at x = 0)."""
    x0, x1 = xc - WIDTH / 2, xc + WIDTH / 2
    stages = ('static = false\ndynamic = "on"\n[dynamic]\nduration = 0.5\ntime_step = 0.002\n'
              '[output]\nevery = 10\n') if dynamic else 'dynamic = "off"\n'
    return f"""[scene]
name = "topple8"
[mesh]
size = 0.05
origin = [0.0137, 0.0213]
[materials.rock]
young = 5.0e9
poisson = 0.25
unit_weight = 2.6e4
[materials.block]
young = 5.0e9
poisson = 0.3
unit_weight = 2.0e4
[[bodies]]
name = "shelf"
material = "rock"
boundary = [[-1.0, -0.3], [0.0, -0.3], [0.0, 0.0], [-1.0, 0.0]]
[[bodies]]
name = "block"
material = "block"
boundary = [[{x0!r}, 0.0], [{x1!r}, 0.0], [{x1!r}, {HEIGHT!r}], [{x0!r}, {HEIGHT!r}]]
[[supports]]
body = "shelf"
[joints]
friction_angle = 45.0
[analysis]
{stages}[[probes]]
name = "lo"
point = [{xc!r}, 0.2]
[[probes]]
name = "hi"
point = [{xc!r}, 0.6]
"""


def rigid_turn(t: np.ndarray, xc: float) -> np.ndarray:
    """theta(t) of the rigid block toppling from rest about a pivot xc to the left of its
    centroid, at the shelf's top."""
    inertia = (WIDTH ** 2 + HEIGHT ** 2) / 12 + xc ** 2 + (HEIGHT / 2) ** 2

    def rhs(_, y):
        return [y[1], G * (xc * math.cos(y[0]) + HEIGHT / 2 * math.sin(y[0])) / inertia]

    return solve_ivp(rhs, (0.0, float(t[-1])), [0.0, 0.0], t_eval=t, rtol=1e-10,
                     atol=1e-12).y[0]


def test_a_block_well_inside_the_edge_stands(tmp_path):
    s = run_scene(tmp_path, shelf(-0.02, dynamic=False), "topple8")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"


@pytest.mark.xfail(strict=True, reason=(
    "a block whose centroid is 3 mm inside the shelf's edge (h = 0.05) is 'no static "
    "equilibrium: body 'block' rotates clockwise about (-0.003966, 0)': the pivot tested is the "
    "outermost contact point of the block's bottom edge, 4 mm in from the corner, not the "
    "corner; 10 mm inside it stands"))
def test_a_block_just_inside_the_edge_stands(tmp_path):
    s = run_scene(tmp_path, shelf(-0.003, dynamic=False), "topple8")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE8_SLOW"),
                    reason="250 dynamic steps (about 30 s loaded): PMM_OUTSIDE8_SLOW=1")
@pytest.mark.xfail(strict=True, reason=(
    "the block toppling from the shelf's edge (x_c = 0.05 m, h = 0.05) turns 8.4-10.7 % ahead "
    "of the rigid rotation about the corner over 0.1-0.5 s (0.4078 rad against 0.3762 at "
    "0.5 s): it turns about a point 4-5 mm in from the corner (within 1.1 % of that rotation)"))
def test_a_block_beyond_the_edge_topples_about_the_corner(tmp_path):
    s = run_scene(tmp_path, shelf(0.05, dynamic=True), "topple8")
    assert s["status"] == "completed"
    lo = [r for r in s["probes"]["lo"] if r["stage"] == "dynamic"]
    hi = [r for r in s["probes"]["hi"] if r["stage"] == "dynamic"]
    t = np.array([r["time"] for r in lo])
    d = np.array([r["displacement"] for r in hi]) - np.array([r["displacement"] for r in lo])
    theta = np.arctan2(d[:, 0], 0.4 + d[:, 1])
    energy = s["dynamic"]["energy"][-1]
    assert energy["kinetic"] == pytest.approx(-energy["gravity"], rel=1e-3)   # rigid: no loss
    late = t >= 0.1
    np.testing.assert_allclose(theta[late], rigid_turn(t, 0.05)[late], rtol=0.03)
