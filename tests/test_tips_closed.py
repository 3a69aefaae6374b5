"""The springs' tractions at a closed, kinked tip come from the tip's own straight run.

A closed tip that kinks in shear (70.5 degrees) ends in a segment of one growth step. Its
springs were left out within the end skip (1.5-3 h) and the traction there was the fit of the
points before, extended: on examples/slope_slanted.toml after event 1 (h = 0.4, a 1.2 m step
after a 70 degree kink) the five points left on the new segment (4.17-4.52 m of 5.16) spanned
0.35 m, and the level of their line taken 0.8 m further back, on the old segment, gave the tip a
normal traction of -1.5 kPa and a shear of -58.5 kPa where its springs carry 14-75 kPa of
compression and 11-43 kPa of shear. Fitted per run (a kink over 15 degrees ends one), K_II of
that tip over rings of 2-6 h reads 2.0-6.6 kPa m^0.5 (4.3 on the old 0.9 l ring); at 16.5 m of
water -15.8 to -17.1 (it was -16.4 to -19.6 over the same rings).
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.fracture.faces import ContactTractions, straight_runs

POLY = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, -1.2]])     # 4 m along x, then 1.2 m down


def _tractions(runs):
    """Points every 0.1 m: the first segment pressed by 100 kPa, the second by 30 kPa with
    10 kPa of shear (local components: along the left normal, along the crack)."""
    s = np.arange(0.05, 5.2, 0.1)
    local = np.where((s < 4.0)[:, None], [-1.0e5, 0.0], [-3.0e4, 1.0e4])
    return ContactTractions(s, local, np.ones(len(s), bool), np.full(len(s), 0.1), 0.8, POLY,
                            runs)


def test_straight_runs_end_at_sharp_kinks():
    assert straight_runs(POLY) == pytest.approx([4.0])
    gentle = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, np.tan(np.radians(10.0))]])
    assert len(straight_runs(gentle)) == 0
    assert len(straight_runs(POLY[:2])) == 0


def test_the_tip_takes_its_own_runs_tractions():
    """At the tip (s = 5.2) the traction is the last segment's own: its left normal is +x and
    its direction -y, so (-30, -10) kPa in global components; fitted over the kink, the first
    segment's 100 kPa leaks in."""
    tip = _tractions(straight_runs(POLY)).at(np.array([5.2, 2.0]))
    assert tip[0] == pytest.approx([-3.0e4, -1.0e4], abs=1e-6 * 1e5)
    assert tip[1] == pytest.approx([0.0, -1.0e5], abs=1e-6 * 1e5)     # first run: its own
    mixed = _tractions(None).at(np.array([4.3]))[0]
    assert abs(mixed[0] + 3.0e4) > 5e3                                 # without runs
