"""A block placed at rest on a 30 degree slab with a friction angle of 40 (tan 40 = 0.84 against
the 0.58 it needs) stays where it is: the points that stick hold their shear springs' anchors
from step to step (pmm.contact.motion), so a block whose friction is not used up does not creep.

From the static stage's equilibrium nothing moves. From rest at u = 0 with gravity applied at
once, the block rings (its normal force swinging between 0.07 and 2.6 times its
weight); undamped, that vibration sets off the friction-induced instability of an elastic block
under Coulomb friction (README, known differences) and the block walks down the slab; with
[dynamic] stiffness_damping it dies out and the block stays.

The numbers in the docstrings are what this version measures.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")

ALPHA = np.radians(30.0)
S = np.array([np.cos(ALPHA), np.sin(ALPHA)])        # up the slope
N = np.array([-np.sin(ALPHA), np.cos(ALPHA)])       # out of the slab


def scene(static: str, duration: float, dt: float = 0.01, damping: float = 0.0) -> str:
    """A 3 m x 0.4 m slab (E 5e9, held) inclined at 30 degrees, a 0.8 x 0.5 m block (E 2e7) on
    it 1 m from its top end, friction angle 40 between them, average acceleration (stiffness
    damping ``damping`` s); probe near the block's bottom centre."""
    o = np.array([0.031, -0.047])
    slab = [o, o + 3.0 * S, o + 3.0 * S + 0.4 * N, o + 0.4 * N]
    P = o + 0.4 * N + 1.2 * S
    block = [P, P + 0.8 * S, P + 0.8 * S + 0.5 * N, P + 0.5 * N]
    c = P + 0.4 * S + 0.125 * N
    return f"""[scene]
name = "rest"
[mesh]
size = 0.25
origin = [0.0071, 0.0133]
[materials.base]
young = 5.0e9
poisson = 0.25
unit_weight = 2.5e4
[materials.blk]
young = 2.0e7
poisson = 0.2
unit_weight = 1.8e4
[[bodies]]
name = "base"
material = "base"
boundary = {toml_points(slab)}
[[bodies]]
name = "block"
material = "blk"
boundary = {toml_points(block)}
[[supports]]
body = "base"
[joints]
friction_angle = 40.0
[analysis]
static = {static}
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
stiffness_damping = {damping!r}
[output]
every = 10
[[probes]]
name = "c"
point = {toml_points([c])[1:-1]}
"""


def down_slope(s: dict) -> tuple[np.ndarray, np.ndarray]:
    """(time, the probe's displacement down the slope) of the dynamic records."""
    rows = [(r["time"], *r["displacement"]) for r in s["probes"]["c"] if r["stage"] == "dynamic"]
    h = np.array(rows)
    return h[:, 0], -(h[:, 1:3] @ S)


def test_a_block_in_static_equilibrium_stays_through_the_dynamic_stage(tmp_path):
    """static = true, dynamic = "on": the stage starts settled and its 50 steps do not move the
    block (measured: constant to 1e-16 m, kinetic energy 3e-24 J, friction work 2e-13 J; with
    the sticking points' anchors reset at every step it creeps at 0.37 mm/s)."""
    s = run_scene(tmp_path, scene("true", 0.5), "static_start")
    assert s["static"]["outcome"] == "stands"
    assert s["dynamic"]["start"]["settled"] is True
    t, d = down_slope(s)
    assert t[0] == pytest.approx(1.0) and t[-1] == pytest.approx(1.5)
    assert abs(d[0]) < 1e-3                                 # its elastic offset: 65 um
    assert np.ptp(d) < 1e-9
    e = s["dynamic"]["energy"][-1]
    assert e["kinetic"] < 1e-12
    assert e["friction"] < 1e-6


@pytest.mark.parametrize("damping, dt", [
    (1e-3, 0.01),
    pytest.param(0.0, 0.005, marks=pytest.mark.xfail(strict=True, reason=(
        "measured: undamped, the block that gravity loads at once walks down the slab: 3.09 mm "
        "from 0.25 to 0.5 s (14 mm/s; 25 mm/s later, its kinetic energy 1-2 J) against a "
        "ring-down of 1.8 um with stiffness_damping 1e-3: the sudden load's ringing opens and "
        "slips the contact points, and the friction-induced instability of the elastic block "
        "(tests/test_wet_incline_newmark.py) feeds it from the slide; at dt 0.01 average "
        "acceleration stays (44 um), the shorter step resolving the instability better")))])
def test_a_block_loaded_at_once_comes_to_rest_and_stays(tmp_path, damping, dt):
    """static = false: gravity is applied at once at u = 0; the block settles within 0.25 s
    (an elastic shear offset and a slip of 0.18 mm) and then stays: measured 1.8 um from 0.25
    to 0.5 s with stiffness_damping 1e-3 at dt 0.01 (undamped: 44 um at dt 0.01, 3.1 mm at
    0.005)."""
    s = run_scene(tmp_path, scene("false", 0.5, dt, damping), "loaded")
    t, d = down_slope(s)
    assert t[-1] == pytest.approx(0.5)
    assert np.abs(d).max() < 1e-3
    assert np.ptp(d[t >= 0.25]) < 1e-5
