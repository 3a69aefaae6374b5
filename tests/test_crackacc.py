"""Open-crack accuracy (BENCHMARKS 6, 7): what the Griffith opening and the edge crack's K_I
converge by, on coarse meshes.

The faces carry the whole pressure, the covers on the two faces are apart wherever the crack
cuts a node's star through, and a node sits on each tip (pmm.geometry.tipnodes): the opening's
error is first order in h, as body-fitted P1's with the tip at a node. The edge
crack's reference (Brown-Srawley) holds for the suite's strip: its own K_I by body-fitted P1.
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.verify import builders as B
from pmm.verify import exact

pytest.importorskip("petsc4py")

G = B.GRIFFITH
CENTRE = np.array(B.GRIFFITH_CENTRE)
#: the grid origin's offset from the crack's centre, in h (x) and row heights (y)
PLACE = (0.37, 0.46)


def placed_griffith(h: float):
    """The Griffith plate with its grid placed at the same fractions of h from the crack at every
    h, so that both tips fall at the same place in their triangles (a/h an integer)."""
    origin = (CENTRE[0] - PLACE[0] * h, CENTRE[1] - PLACE[1] * h * np.sqrt(3) / 2)
    return B.griffith(h, origin=origin)


def test_face_pressure_acts_on_the_whole_of_both_faces():
    """Each face takes p over its full length 2 a: the sum of the loads on its covers is p 2 a
    (the P1 weights sum to one), on the cut pieces and the tip pieces alike."""
    from pmm.discretize import discretize
    from pmm.fem.tractions import pressure_load

    d = discretize(B.griffith(0.2))
    faces = d.faces
    n = faces.normal
    for side, sign in ((n[:, 1] < -0.999, 1.0), (n[:, 1] > 0.999, -1.0)):
        e = faces.subset(side)
        assert e.length.sum() == pytest.approx(2 * G["a"], rel=1e-7)
        f = pressure_load(d.grid, d.pieces.tri, e, lambda x: np.full(len(x), G["p"]))
        assert f[:, 1::2].sum() == pytest.approx(sign * G["p"] * 2 * G["a"], rel=1e-7)
        assert abs(f[:, 0::2].sum()) < 1e-12
    # the rest: the rounded ends of the cut-out strip (its half-width 1e-8 h) at the tips
    assert faces.subset(np.abs(n[:, 1]) <= 0.999).length.sum() < 1e-7


def test_covers_on_the_two_faces_are_apart_behind_the_tips():
    """A node whose star the crack cuts through (more than 2 h behind either tip, within a row
    of the crack) has two covers: none spans both faces there."""
    from pmm.discretize import discretize

    h = 0.2
    d = discretize(B.griffith(h))
    node, count = np.unique(d.covers.node, return_counts=True)
    xy = d.grid.node_xy(node) - CENTRE
    crossed = (np.abs(xy[:, 1]) < d.grid.dy) & (np.abs(xy[:, 0]) < G["a"] - 2.0 * h)
    assert np.count_nonzero(crossed) >= 6
    assert np.all(count[crossed] == 2)


def test_griffith_opening_converges_first_order_from_the_tips():
    """With the tips at one place in their triangles the centre opening's error halves with h
    (-14.6 %, -6.9 % at h = 0.4, 0.2; -3.3 % at 0.1), about -0.35 h/a, as body-fitted P1 with
    the tip at a node (-0.36 h/a): a node sits on each tip (pmm.geometry.tipnodes), so the jump
    reaches it. K_I of the same solves is within 2.0 %, 0.7 %."""
    from pmm.verify.solve import solve

    closed = exact.griffith_opening(0.0, G["p"], G["a"], G["E"], G["nu"])
    err, K = [], []
    for h in (0.4, 0.2):
        s = solve(placed_griffith(h))
        err.append(s.jump(CENTRE, (0.0, 1.0))[1] / closed - 1)
        K.append(np.mean([t.K_I for t in s.tips("interaction_integral")]))
        assert -0.4 * h < err[-1] < -0.3 * h
        # the jump goes on to the tip, falling linearly to zero there
        tip = CENTRE + [G["a"] - 0.02 * h, 0.0]
        half = CENTRE + [G["a"] - 0.5 * h, 0.0]
        assert 0.02 < s.jump(tip, (0.0, 1.0))[1] / s.jump(half, (0.0, 1.0))[1] < 0.06
    assert err[1] / err[0] == pytest.approx(0.5, abs=0.05)
    assert np.abs(np.array(K) / exact.griffith_K(G["p"], G["a"]) - 1) == pytest.approx(
        [0.020, 0.007], abs=0.004)


def test_p1_griffith_opening_is_first_order_too():
    """Body-fitted P1 with the tip at a node: -7.2 %, -3.6 % at h = 0.2, 0.1 (-0.36 h/a)."""
    pytest.importorskip("skfem")
    from pmm.verify import fem_p1

    closed = exact.griffith_opening(0.0, G["p"], G["a"], G["E"], G["nu"])
    err = [fem_p1.griffith_opening(h) / closed - 1 for h in (0.2, 0.1)]
    assert err == pytest.approx([-0.0724, -0.0363], abs=0.002)
    with pytest.raises(ValueError, match="multiples of h"):
        fem_p1.griffith_opening(0.3)


def test_edge_crack_reference_holds_for_the_strip():
    """The strip of height 2 W with free ends is long enough for Brown-Srawley: its own K_I by
    body-fitted P1 graded to the tip rises to the formula as the grading refines (2.5 % below
    at n = 80, 1.3 % at 120; 0.25 % at 400), and a strip twice as high changes it by 0.1 %."""
    pytest.importorskip("skfem")
    from pmm.verify import fem_p1

    E = B.EDGE
    a = E["ratio"] * E["W"]
    bs = E["s"] * np.sqrt(np.pi * a) * exact.brown_srawley(E["ratio"])
    coarse, finer = fem_p1.edge_crack_K(n=80, first=1e-3), fem_p1.edge_crack_K(n=120, first=5e-4)
    assert coarse / bs - 1 == pytest.approx(-0.025, abs=0.003)
    assert finer / bs - 1 == pytest.approx(-0.013, abs=0.003)
    taller = fem_p1.edge_crack_K(n=80, first=1e-3, height=2 * E["height"])
    assert taller / coarse - 1 == pytest.approx(0.0, abs=0.001)
