"""The open-close iteration's way out of a cycle (pmm.contact.iteration): one flip at a time,
and points that open and close in turn lose their bond; face slivers carry no contact point."""

from __future__ import annotations

import numpy as np

from pmm.contact import iteration
from pmm.contact.iteration import SLIVER, Tried, _bond_broken, _parted, _worst_change
from pmm.contact.law import OPEN, SLIP, STICK, joint_law


def test_only_the_worst_point_changes():
    state = np.array([STICK, STICK, OPEN, SLIP], dtype=np.int8)
    sign = np.array([0.0, 0.0, 0.0, 1.0])
    t = Tried(3, state, sign, [], False, 2.0, point_excess=np.array([10.0, 50.0, 40.0, 0.0]),
              proposal=(np.array([SLIP, SLIP, SLIP, SLIP], dtype=np.int8),
                        np.array([1.0, -1.0, 1.0, 1.0])))
    new, new_sign = _worst_change(t)
    np.testing.assert_array_equal(new, [STICK, SLIP, OPEN, SLIP])
    np.testing.assert_array_equal(new_sign, [0.0, -1.0, 0.0, 1.0])


def test_points_that_open_and_close_in_turn_lose_their_bond():
    def tried(*s):
        return Tried(1, np.array(s, dtype=np.int8), np.zeros(len(s)), [], False, 1.0)
    parted = _parted([tried(OPEN, STICK, SLIP, OPEN), tried(SLIP, SLIP, STICK, OPEN)],
                     np.array([OPEN, STICK, SLIP, OPEN], dtype=np.int8))
    np.testing.assert_array_equal(parted, [True, False, False, False])   # stick/slip: no
    law = joint_law(1e7, 0.1, 0.0, 28.0, 3.0e3, 1.0e3)
    at = law.at(np.zeros(4, int), np.zeros(4, int), np.zeros(4, int), np.zeros(4, int))
    weak = _bond_broken(at, parted)
    np.testing.assert_array_equal(weak.cohesion, [0.0, 3e3, 3e3, 3e3])
    np.testing.assert_array_equal(weak.tensile, [0.0, 1e3, 1e3, 1e3])
    np.testing.assert_array_equal(weak.tan_phi, at.tan_phi)             # friction stays


def test_slivers_of_face_carry_no_contact_point():
    """A crack along a column of grid nodes (x = 2.0 on h = 0.2 from the origin) has faces
    some 1e-8 h long where its strip passes each node: their points are left out, and the
    points still stand for the whole crack (2.0 long); off the nodes (x = 2.05) none is."""
    from test_contact import box_problem

    from pmm.contact.points import crack_contact_points
    from pmm.discretize import discretize
    from pmm.problem import CrackData
    for x, slivers in ((2.0, True), (2.05, False)):
        problem = box_problem([CrackData(np.array([[x, 1.0], [x, 3.0]]))])
        disc = discretize(problem)
        raw = crack_contact_points(problem, disc)
        points = iteration.contact_points(problem, disc)
        assert (raw.weight.min() < SLIVER * problem.h) == slivers
        assert points.weight.min() >= SLIVER * problem.h
        assert np.sum(points.weight) == np.sum(raw.weight) if not slivers else True
        assert abs(np.sum(points.weight) - 2.0) < 1e-6
