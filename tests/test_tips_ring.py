"""The interaction integral's ring does not shrink with the growth step, may hold the crack's
kinks, and stays off the body's boundary and other cracks.

A crack grown in steps of l ends in a last segment l long. The ring used to stay within 0.9 l
(the auxiliary fields took the faces as one straight line behind the tip): at l = 0.05 h it lay
inside the tip's triangle and K_I came out 60-80 % low (Griffith crack, h = a/10: -79 and -61 %
at the two tips, 0.045 h ring). Now the auxiliary fields' cut follows the crack
(``CrackBranch``) and the faces behind the last kink carry their terms, so the ring is 4 h
whatever the step: K_I -0.9 % at every l from 0.05 h to 5 h on the straight path, -0.7 to
-1.3 % on a path zigzagging +-3 degrees from step to step.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pmm.fracture.sif import CrackBranch, interaction_integrals
from pmm.fracture.tips import (SIF_FLOOR_H, SIF_RADIUS_H, find_tips, ring_limits,
                               short_ring_message, sif_radius)
from pmm.problem import CrackData
from pmm.verify import builders as B, exact
from pmm.verify.solve import solve

H = 0.2                                 # a / 5
K0 = exact.griffith_K(B.GRIFFITH["p"], B.GRIFFITH["a"])


def _grown(l: float, jitter_deg: float = 0.0, grown: float = 5 * H):
    """The Griffith crack (half width 4 a) whose last ``grown`` at each tip came in steps of l,
    each turned by +-jitter_deg from the line, alternately."""
    P = B.griffith(H, half_width=4.0)
    c = np.asarray(P.cracks[0].points, float)
    ctr, a = 0.5 * (c[0] + c[1]), B.GRIFFITH["a"]
    n = int(round(grown / l))
    ends = []
    for d in (1.0, -1.0):
        p = ctr + [d * (a - n * l), 0.0]
        path = [p]
        for k in range(n):
            ang = (0.0 if d > 0 else np.pi) + np.radians(jitter_deg) * (1 if k % 2 == 0 else -1)
            p = p + l * np.array([np.cos(ang), np.sin(ang)])
            path.append(p)
        ends.append(np.array(path))
    pts = np.vstack([ends[1][::-1], ends[0]])
    return replace(P, cracks=[replace(P.cracks[0], points=pts)])


def _K(P, sol, radius=None):
    out = []
    for tip in find_tips(P):
        r = sif_radius(P, tip) if radius is None else radius
        out.append(interaction_integrals(P, sol.disc, np.arange(len(sol.disc.pieces)), sol.piece_u,
                                         tip.point, tip.direction, r))
    return out


@pytest.fixture(scope="module")
def straight():
    P = B.griffith(H, half_width=4.0)
    sol = solve(P)
    return [k.K_I for k in _K(P, sol)]


def test_tiny_steps_keep_the_ring_and_k(straight):
    """Steps of 0.05 h on a straight path: the ring is 4 h and K_I the one-segment crack's; the
    ring of the old rule (0.9 l) reads K_I more than half too low."""
    P = _grown(0.05 * H)
    sol = solve(P)
    assert [sif_radius(P, t) for t in find_tips(P)] == pytest.approx([SIF_RADIUS_H * H] * 2)
    for ii, ref in zip(_K(P, sol), straight):
        assert ii.K_I == pytest.approx(ref, rel=1e-6)
        assert abs(ii.K_I / K0 - 1.0) < 0.1              # h = a/5: -7.8 % (the tip triangle)
    for ii in _K(P, sol, 0.9 * 0.05 * H):
        assert ii.K_I < 0.5 * K0


def test_zigzag_steps_cross_the_kinks(straight):
    """Steps of 0.5 h turning +-3 degrees: twenty kinks in the ring. K_I stays within 1 % of
    the straight crack's, K_II is that of the last step's turn (0.012-0.036 K0 at h = a/10
    over steps of 0.05-5 h)."""
    P = _grown(0.5 * H, jitter_deg=3.0)
    sol = solve(P)
    for ii, ref in zip(_K(P, sol), straight):
        assert ii.K_I == pytest.approx(ref, rel=0.01)
        assert 0.01 * K0 < abs(ii.K_II) < 0.06 * K0


def test_the_branch_follows_a_kinked_crack():
    """theta is continuous across the ray behind the tip where no crack is, and jumps by
    2 pi across the crack, also behind a kink."""
    # tip at 0, crack back along -x1 to (-1, 0), then kinked down to (-2, -1)
    b = CrackBranch(np.array([[0.0, 0.0], [-1.0, 0.0], [-2.0, -1.0]]))
    eps = 1e-9
    up, down = b.theta(np.array([[-0.5, eps], [-0.5, -eps]]))
    assert up == pytest.approx(np.pi) and down == pytest.approx(-np.pi)
    # at radius 2 the crack lies at -155.7 deg (204.3 continued): the ray at 180 deg is
    # material, and theta runs on through it
    r = 2.0
    phi = float(b.crack_angle(np.array([r]))[0])
    t = 0.5 * (np.sqrt(7.0) - 1.0)                        # |(-1 - t, -t)| = 2
    assert phi == pytest.approx(2 * np.pi + np.arctan2(-t, -1.0 - t))
    pts = r * np.array([[np.cos(np.pi - 0.01), np.sin(np.pi - 0.01)],
                        [np.cos(np.pi + 0.01), np.sin(np.pi + 0.01)]])
    t1, t2 = b.theta(pts)
    assert t2 - t1 == pytest.approx(0.02, abs=1e-9)      # no jump at theta = pi
    across = np.array([[np.cos(phi - 1e-6), np.sin(phi - 1e-6)],
                       [np.cos(phi + 1e-6), np.sin(phi + 1e-6)]]) * r
    a1, a2 = b.theta(across)
    assert a1 - a2 == pytest.approx(2 * np.pi, abs=1e-5)  # the jump is on the crack
    assert b.reach == pytest.approx(np.hypot(2.0, 1.0))


def test_a_crack_turning_back_ends_the_reach():
    """A hook: the part that comes back towards the tip bounds the ring."""
    b = CrackBranch(np.array([[0.0, 0.0], [-2.0, 0.0], [-2.0, -1.0], [-0.5, -1.0]]))
    assert b.reach == pytest.approx(np.hypot(2.0, 1.0))
    P = B.griffith(H, half_width=4.0)
    hook = np.array([[-0.5, -1.0], [-2.0, -1.0], [-2.0, 0.0], [0.0, 0.0]]) + [0.0123, 0.0345]
    P = replace(P, cracks=[replace(P.cracks[0], points=hook)])
    tip = next(t for t in find_tips(P) if t.end == -1)
    lim = ring_limits(P, tip)
    assert lim["crack"] == pytest.approx(0.8 * np.hypot(0.5, 1.0))  # its return ends 1.12 away


def test_the_ring_stays_off_the_boundary_and_other_cracks():
    """A tip 0.6 m (3 h) from the plate's edge: ring 0.6; a second crack 0.5 m away: 0.5; a tip
    0.3 m from the edge: the floor 2 h, said in the warning."""
    P = B.griffith(H, half_width=4.0)
    a = np.array([[2.4, 0.0], [3.4, 0.0]])               # right tip 0.6 from x = 4
    P1 = replace(P, cracks=[CrackData(a)])
    tip = next(t for t in find_tips(P1) if t.point[0] > 3)
    assert sif_radius(P1, tip) == pytest.approx(0.6)
    assert short_ring_message(P1, tip, 0.6) is None       # 3 h >= 2.5 h
    other = CrackData(np.array([[3.2, 0.5], [3.2, 1.5]]), grow=False)
    P2 = replace(P, cracks=[CrackData(a), other])
    tip = next(t for t in find_tips(P2) if t.point[0] > 3)
    assert ring_limits(P2, tip)["other crack"] == pytest.approx(np.hypot(0.2, 0.5))
    assert sif_radius(P2, tip) == pytest.approx(np.hypot(0.2, 0.5))
    near = replace(P, cracks=[CrackData(a + [0.3, 0.0])])  # 0.3 m from the edge
    tip = next(t for t in find_tips(near) if t.point[0] > 3)
    r = sif_radius(near, tip)
    assert r == pytest.approx(SIF_FLOOR_H * H)
    msg = short_ring_message(near, tip, r)
    assert "0.3 m from the body's boundary, which the ring holds" in msg
    assert "a mesh.size of at most 0.12 m avoids it" in msg


def test_a_step_shorter_than_h_does_not_run_back_onto_its_crack():
    """Steps of 0.07 h: the new segment's end lies within h of the crack it grows from, which
    used to count as an obstacle to run out to (the crack turned back onto itself at the
    second event)."""
    from pmm.fracture.growth import apply_events, new_segment
    from pmm.fracture.tips import TipState

    P = B.griffith(H, half_width=4.0)
    l = 0.07 * H
    for _ in range(3):
        tip = next(t for t in find_tips(P) if t.end == -1)
        st = TipState(tip, 1.0, 0.0, 1.0, 0.0, 0.5, True)
        ev = new_segment(P, st, l)
        assert not ev.clipped and not ev.extended
        assert ev.end == pytest.approx(tip.point + [l, 0.0])
        P = apply_events(P, [ev])
