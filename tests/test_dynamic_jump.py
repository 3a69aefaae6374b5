"""The dynamic stage's step control: moves are measured at material points, and a jump that
smaller steps do not resolve ends the stage with a clear message instead of crawling (the
slanted slope's stage cut its step 52 times to 2.4e-5 s on "a point moves 0.104 m")."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from pmm.dynamic_stage import DynamicStage, MaterialPoints
from pmm.solvers.static import SolverError


def stage() -> SimpleNamespace:
    return SimpleNamespace(jumps=[], step=7, t=0.686)


def test_a_jump_that_smaller_steps_do_not_shrink_ends_the_stage():
    s = stage()
    for dt, move in [(0.01, 0.104), (0.003, 0.104), (0.0009, 0.103)]:
        DynamicStage._unresolved(s, dt, move)
    with pytest.raises(SolverError, match=r"dynamic step 7 at t = 0.686 s: unstable: a point "
                                          r"jumps 0.104 m in 0.01 s and still 0.1 m in 0.00027 s"):
        DynamicStage._unresolved(s, 0.00027, 0.1)


def test_a_move_that_shrinks_with_the_step_is_a_motion():
    s = stage()
    for k in range(8):                  # each cut by 0.3 moves 0.3 as far: a velocity
        DynamicStage._unresolved(s, 0.01 * 0.3**k, 0.2 * 0.3**k)


def test_moves_are_those_of_material_points():
    from pmm.discretize import discretize
    from test_slanted_water import priest_problem
    disc = discretize(priest_problem(h=3.0))
    points = MaterialPoints(disc, None)
    du = np.tile([0.03, -0.04], disc.covers.n)           # a translation moves every point 5 cm
    assert points.largest_move(du) == pytest.approx(0.05)
    # covers whose support is a sliver: a large value on one of them moves its points only by
    # its shape function there
    one = np.zeros(2 * disc.covers.n)
    area = np.bincount(disc.covers.piece_covers.ravel(), np.repeat(disc.pieces.area, 3),
                       disc.covers.n)
    k = int(np.argmin(area))
    one[2 * k] = 1.0
    assert points.largest_move(one) < 1.0
