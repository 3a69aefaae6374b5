"""The end level of the crack faces' spring-traction fit (pmm.fracture.faces.ContactTractions)
where the faces turn from closed to open near an end: taken from the end's closed run in the
measure that run holds of the end's hat window, so that no point at the window's edge (hat
weight zero) switches it, and the mirror image reads the mirror value.

Before: the end's closed run counted when one of its points lay strictly within W of the
window's centre s_end +- W; the end point itself lies at W exactly, so a closed end point followed by
open ones set the whole level (its value) or nothing, by round-off (the mirrored closed kinked
crack of tests/test_outside5_wings.py read K_II 14471 against -14225 Pa m^0.5).
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.fracture.faces import ContactTractions

W = 0.25


def tractions(s, closed, values, weight=None) -> ContactTractions:
    s = np.asarray(s, float)
    left = np.stack([np.asarray(values, float), 0.1 * np.asarray(values, float)], axis=1)
    w = np.full(len(s), 0.03) if weight is None else np.asarray(weight, float)
    return ContactTractions(s, left, np.asarray(closed, bool), w, W)


def lone_closed_end(start: float = 0.39) -> ContactTractions:
    """A closed end point at ``start``, an open one next to it, closed ones beyond (the kink of
    the wing crack: 60 kPa at the end, 0 at the next point, about 55 kPa further on)."""
    s = start - 0.39 + np.array([0.39, 0.431, 0.456, 0.483, 0.507, 0.544, 0.577, 0.628, 0.651,
                                 0.7, 0.75, 0.8, 0.86, 0.9, 0.95, 1.0, 1.1, 1.2])
    closed = np.ones(len(s), bool)
    closed[1] = False
    values = np.where(closed, 55e3 + 2e3 * np.cos(40 * (s - start)), 0.0)
    values[0] = 60e3
    return tractions(s, closed, values)


def mirrored(t: ContactTractions, length: float) -> ContactTractions:
    return ContactTractions(length - t.s[::-1], t.left[::-1], t.closed[::-1], t.weight[::-1],
                            t.window)


def test_the_end_point_on_the_window_edge_does_not_decide_the_level():
    """The same points from other starts (|s_0 - (s_0 + W)| lands either side of W in floating
    point: below it from 0.1 and 0.41, not from 0.39 and 0.3): the level next to the end the
    same to 1e-9 (it had jumped by 5 %)."""
    q = np.array([0.01, 0.11])
    ref = lone_closed_end(0.39).at(0.39 + q)
    for start in (0.1, 0.41, 0.3):
        assert np.allclose(lone_closed_end(start).at(start + q), ref, rtol=1e-9, atol=0)


def test_the_mirror_image_reads_the_mirror_level():
    """The same points in reverse from the other end: the same traction at the mirrored s."""
    t = lone_closed_end()
    L = 1.6
    m = mirrored(t, L)
    q = np.array([0.39, 0.41, 0.5, 0.6])
    assert np.allclose(m.at(L - q), t.at(q), rtol=1e-12, atol=1e-6)


def test_a_lone_closed_end_point_holds_no_weight_so_the_window_mean_stands():
    """A run of one point at the window's edge holds nothing of the hat: the level at the
    end is the line of all points in the window (the open one's zero in it), not 60 kPa."""
    t = lone_closed_end()
    every = ContactTractions(t.s, t.left, np.ones(len(t.s), bool), t.weight, W)
    q = np.array([0.39 + W - 1e-12])            # at the window's centre: the level, no slope
    assert t.at(q)[0] == pytest.approx(every.at(q)[0], rel=1e-9)
    assert t.at(q)[0, 0] < 58e3


def test_the_level_moves_continuously_as_a_closed_run_grows_from_the_end_point():
    """The end's run [end point, a second point u from it], open points next, closed ones
    beyond: as u goes to 0 (the second point's hat weight with it) the level goes to the
    all-points line, in proportion to u (before, any u > 0 switched to the run's 80 kPa)."""
    def level(u, states=True):
        s = np.concatenate([[0.0, u], u + 0.02 + 0.03 * np.arange(30)])
        closed = np.r_[True, True, np.zeros(4, bool), np.ones(26, bool)]
        values = np.where(closed, 40e3, 0.0)
        values[:2] = 80e3
        flags = closed if states else np.ones(len(s), bool)    # all closed: the window's line
        return tractions(s, flags, values).at(np.array([W - 1e-12]))[0, 0]   # the level

    at_end = level(0.0)
    assert at_end == pytest.approx(level(0.0, states=False), rel=1e-12)
    for u in (1e-3, 1e-6, 1e-9):
        assert abs(level(u) - at_end) < 80e3 * u / W
    u = 0.5 * W                                 # the run holds 0.5 of its hat weight
    assert level(u, states=False) + 1e3 < level(u) < 80e3


def test_a_closed_run_over_the_whole_window_keeps_its_own_line():
    """No open point within 2 W of the end: the run's line, as before (the dry slope's closed
    tip side, docs in _fit)."""
    s = 0.05 * np.arange(30)
    closed = np.ones(30, bool)
    closed[20:24] = False                      # open well beyond the end's window
    values = np.where(closed, 1e4 * (1 + s), 0.0)
    t = tractions(s, closed, values)
    whole = tractions(s, np.ones(30, bool), values)
    assert t.at(np.array([0.0]))[0] == pytest.approx(whole.at(np.array([0.0]))[0], rel=1e-12)
