"""A closed crack face tears open by the compression of the stretch of face round a point, not
the point's alone (pmm.contact.law.face_compression): under the stiff automatic penalty a
slipping face's compression alternates from one grid-edge crossing to the next by more than
its mean, and a point-by-point decision opened every other crossing of a face pressed shut
(which then carried no cohesion). Points on a stretch that is in tension still open, and so do
points between bodies by their own compression.
"""

from __future__ import annotations

import numpy as np

from pmm.contact.law import (FACE_REACH, OPEN, SLIP, FaceWindow, JointLaw, face_compression,
                             law_excess, update_states)
from pmm.contact.points import ContactPoints

H = 0.1
K_N = 5.0e10


def face(sigma: np.ndarray, crack: int = 0) -> tuple[ContactPoints, np.ndarray, FaceWindow]:
    """Points 0.05 m apart along a horizontal crack carrying the compression ``sigma`` (Pa):
    the points, their jumps, the window of the open-close iteration at h = 0.1."""
    m = len(sigma)
    x = 0.05 * np.arange(m)
    z = np.zeros(m, dtype=np.int64)
    pts = ContactPoints(np.stack([x, np.zeros(m)], axis=1), z, z + 1, np.zeros((m, 3)),
                        np.zeros((m, 3)), np.tile([0.0, 1.0], (m, 1)), np.full(m, 0.05),
                        np.full(m, crack))
    jump = np.stack([np.zeros(m), -np.asarray(sigma, float) / K_N], axis=1)
    return pts, jump, FaceWindow(pts.crack, x, FACE_REACH * H)


def law(m: int) -> JointLaw:
    return JointLaw(np.full(m, K_N), np.full(m, 0.4 * K_N), np.full(m, np.tan(np.radians(15))),
                    np.full(m, 5.0e3), np.zeros(m))


def slipping(m: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(m, SLIP, dtype=np.int8), np.ones(m)


def test_alternating_compression_of_a_face_pressed_shut_keeps_it_closed():
    """Crossings in turn at 65 and -15 kPa (mean 25 kPa, as a 60 degree crack slipping under
    25 kPa had them): every point stays closed and keeps its cohesion; decided point by point
    (no window) every other pair opens."""
    sigma = np.tile([65e3, 65e3, -15e3, -15e3], 10)
    pts, jump, window = face(sigma)
    state, sign = slipping(len(sigma))
    new, _ = update_states(pts, state, sign, jump, law(len(sigma)), window)
    assert np.all(new == SLIP)
    alone, _ = update_states(pts, state, sign, jump, law(len(sigma)))
    assert np.sum(alone == OPEN) == 20
    excess, _ = law_excess(pts, new, sign, jump, law(len(sigma)), window)
    assert np.all(excess == 0.0)


def test_a_stretch_in_tension_still_opens():
    """The face's first half at 25 kPa of compression, its second at 20 kPa of tension: the
    points of the tensile half open but the first (its stretch's mean is still a
    compression); no compressed point opens."""
    sigma = np.r_[np.full(20, 25e3), np.full(20, -20e3)]
    pts, jump, window = face(sigma)
    state, sign = slipping(len(sigma))
    new, _ = update_states(pts, state, sign, jump, law(len(sigma)), window)
    assert np.all(new[:20] == SLIP)
    assert np.all(new[22:] == OPEN) and np.sum(new[20:] == OPEN) >= 19
    mean = face_compression(pts, state, jump[:, 1] * -K_N, window)
    assert np.all(mean >= jump[:, 1] * -K_N)


def test_points_between_bodies_decide_alone():
    """crack -1 (between bodies): the alternating pattern opens the tensile points."""
    sigma = np.tile([65e3, 65e3, -15e3, -15e3], 5)
    pts, jump, window = face(sigma, crack=-1)
    state, sign = slipping(len(sigma))
    new, _ = update_states(pts, state, sign, jump, law(len(sigma)), window)
    assert np.array_equal(new == OPEN, sigma < 0)


def test_the_stretch_keeps_its_length_at_a_tip():
    """Next to the crack's end the stretch is the 2 FACE_REACH h of face nearest the point:
    the first three points in tension (30 kPa) stay closed by the four compressed ones next to
    them (centred on the end point, the stretch would hold one of them: it would open)."""
    sigma = np.r_[np.full(3, -30e3), np.full(17, 25e3)]
    pts, jump, window = face(sigma)
    state, sign = slipping(len(sigma))
    new, _ = update_states(pts, state, sign, jump, law(len(sigma)), window)
    assert np.all(new == SLIP)
