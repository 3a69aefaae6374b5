"""pmm.contact.warm: a contact point that the last solve had too (same place, normal, crack)
starts the open-close iteration in the state it settled in; a new one as the nearest old point
of its crack; one on a crack that had none (or between bodies) closed."""

from __future__ import annotations

import numpy as np

from pmm.contact.law import OPEN, SLIP, STICK
from pmm.contact.points import ContactPoints
from pmm.contact.warm import carried_states


def points(xy, normal, crack) -> ContactPoints:
    m = len(xy)
    return ContactPoints(xy=np.asarray(xy, float), piece_a=np.arange(m), piece_b=np.arange(m),
                         phi_a=np.zeros((m, 3)), phi_b=np.zeros((m, 3)),
                         normal=np.asarray(normal, float), weight=np.ones(m),
                         crack=np.asarray(crack))


def test_states_carry_over_to_the_same_points_only():
    h = 0.1
    old = points([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [[0, 1], [0, 1], [0, 1]], [0, 0, 1])
    state = np.array([OPEN, SLIP, OPEN], dtype=np.int8)
    sign = np.array([0.0, -1.0, 0.0])
    new = points([[2.0, 0.0], [1.0, 1e-12], [0.1, 0.0], [0.0, 0.0], [3.0, 0.0], [1.0, 0.0],
                  [0.5, 0.5], [0.5, 0.5]],
                 [[0, 1], [0, 1], [0, -1], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1]],
                 [1, 0, 0, 1, 1, 0, 2, -1])
    got, got_sign = carried_states(old, state, sign, new, h)
    # same point; same within round-off; new, nearest of crack 0 is (0, 0); new, nearest of
    # crack 1 is (2, 0) (crack 0's (0, 0) does not count); new on crack 1; same point; a crack
    # with no old point; between bodies
    assert got.tolist() == [OPEN, SLIP, OPEN, OPEN, OPEN, SLIP, STICK, STICK]
    assert got_sign.tolist() == [0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0]
