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


def test_kinked_friction_crack_k_ii():
    """BENCHMARKS 12's closed crack with friction, kinked: an arm 1.7 a long at 70 degrees
    (it sticks: tau cos(140 deg) is below mu sigma) and a last segment of 0.3 a (3 h) along the
    benchmark's angle, whose slip drives the tip. K_II / (tau - mu sigma) sqrt(pi a) at its tip:
    0.293, 0.350, 0.374 at h = a/10, a/20, a/40 (the line fit across the kink and the slope of
    a short run gave +5.78, -3.85, +0.374); over rings of 2-6 h at a/10 0.265-0.336."""
    from dataclasses import replace

    from pmm.contact.law import joint_law
    from pmm.fracture.sif import interaction_integrals
    from pmm.verify import builders as B
    from pmm.verify.solve import solve_contact

    F, h, Ls = B.FRICTION, 0.1, 0.3
    P = B.sheared_crack(h)
    p2 = np.asarray(F["centre"], float) + [Ls / 2 + 0.65, 0.0]
    p1 = p2 - [Ls, 0.0]
    p0 = p1 - 1.7 * np.array([np.cos(np.radians(70.0)), np.sin(np.radians(70.0))])
    P = replace(P, cracks=[replace(P.cracks[0], points=np.array([p0, p1, p2]))])
    s = solve_contact(P, joint_law(F["E"], h, 0.0, F["phi_deg"], F["cohesion"], 0.0))
    ref = B.friction_driving_shear() * np.sqrt(np.pi * F["a"])
    (st,) = [t for t in s.tips("interaction_integral") if t.tip.end == -1]
    assert st.closed and st.K_I == 0.0
    assert 0.2 < st.K_II / ref < 0.45
    rings = [interaction_integrals(P, s.disc, np.arange(len(s.disc.pieces)), s.piece_u,
                                   st.tip.point, st.tip.direction, k * h, s.contact).K_II / ref
             for k in (2, 3, 6)]
    assert max(rings) - min(rings) < 0.1
