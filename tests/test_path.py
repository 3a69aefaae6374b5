"""The growth path of a kinked crack: where its K are taken and which way a finite step goes.

A growth step of length l is straight; after it the tip sits at the end of a kinked crack.
Two things decide whether the next step is right:

- The interaction integral's ring may hold the kink when the auxiliary fields' cut follows the
  crack and the kinked faces carry their terms (sif.py). A 45-degree centre crack under
  tension (T = 0), kinked at both tips by l = 3 h at the MTS angle: Cotterell & Rice's first
  order gives k_II = 0 at the new tips. Measured (h = a/10, plate 10 a wide): |K_II| 0.006-0.009
  K0 on the ring of 0.9 l, 0.008-0.010 on the 4 h ring over the kink (the straight cut
  without the kink's terms gave 0.033-0.039 there).
- The kink of a finite step must see the T-stress: over l the stress along the crack loads the
  new segment (Cotterell & Rice: k_II gains -T sqrt(8 l / pi) sin(theta) cos(theta)). A 20-degree
  crack under s along y and -s along x (K_II / K_I = 0.84, T = -1.53 s), one step of 3 h at both
  tips: the MTS step (-50 degrees) leaves K_II = -0.40 K0 at the new tips (the slope's zigzag:
  the next step kinks back), the local-symmetry step (-29 degrees) +0.05-0.06 K0.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pmm.fracture.criterion import kink_angle, kinked_k_ii, local_symmetry_kink
from pmm.fracture.growth import apply_events, new_segment
from pmm.fracture.tips import SIF_RADIUS_H, crack_length, evaluate_tips
from pmm.fracture.sif import interaction_integrals
from pmm.verify import builders
from pmm.verify.solve import solve

H = 0.1                     # a / 10
S = 1.0e4
K0 = S * np.sqrt(np.pi)     # a = 1
CENTRE = (0.0123, 0.0071)   # off the grid's lines


@pytest.mark.parametrize("K_I, K_II", [(1.0, 0.0), (1.0, 0.3), (1.0, 1.0), (0.0, 1.0),
                                       (1.0, -0.5)])
def test_local_symmetry_kink_is_the_mts_kink_without_t_or_length(K_I, K_II):
    mts = float(kink_angle(K_I, K_II))
    assert local_symmetry_kink(K_I, K_II, 0.0, 1.0) == pytest.approx(mts, abs=1e-9)
    assert local_symmetry_kink(K_I, K_II, -5.0, 0.0) == pytest.approx(mts, abs=1e-9)
    # the K part of the kinked crack's k_II vanishes at the MTS angle
    assert kinked_k_ii(K_I, K_II, 0.0, 1.0, mts) == pytest.approx(0.0, abs=1e-12)


def test_local_symmetry_kink_with_t():
    """A compressive T shortens the kink, a tensile one lengthens it; k_II is zero there. The
    slope's first tip (K_I 14.9, K_II 8.8 kPa m^0.5, T -103 kPa, l = 1.2 m): -2.7 degrees, not
    the MTS -43.7."""
    mts = float(kink_angle(1.0, 1.0))
    short = local_symmetry_kink(1.0, 1.0, -1.0, 0.5)
    long = local_symmetry_kink(1.0, 1.0, 1.0, 0.5)
    assert mts < short < 0.0 and long < mts
    for th in (short, long):
        assert kinked_k_ii(1.0, 1.0, 1.0 if th == long else -1.0, 0.5, th) == pytest.approx(0.0, abs=1e-9)
    slope = np.degrees(local_symmetry_kink(14.9e3, 8.8e3, -102.7e3, 1.2))
    assert slope == pytest.approx(-2.7, abs=0.05)
    assert np.degrees(local_symmetry_kink(-0.0, 1.0, -1.0, 1.0)) > -70.5   # closed: shear side


def _kinked(beta_deg: float, remote, l: float, theta: float):
    """A centre crack at beta, kinked at both tips by l at theta (relative, point-symmetric)."""
    P = builders.cracked_plate(H, 1.0, beta_deg, remote, 0.0, 5.0, 2.0e7, 0.3, CENTRE)
    b = np.radians(beta_deg)
    t = np.array([np.cos(b), np.sin(b)])
    d = np.array([np.cos(b + theta), np.sin(b + theta)])
    a_end, b_end = np.asarray(CENTRE) - t, np.asarray(CENTRE) + t
    pts = np.array([a_end - l * d, a_end, b_end, b_end + l * d])
    return replace(P, cracks=[replace(P.cracks[0], points=pts)])


def test_the_ring_takes_the_kink():
    """The 4 h ring holds the kink 3 h behind the tip: with the auxiliary fields' cut along the
    crack and the kinked faces' terms it gives what the ring on the last segment gives (the
    straight cut alone gave |K_II| 0.033-0.039 K0 there)."""
    l = 3 * H
    theta = float(kink_angle(1.0, 1.0))                 # beta = 45: K_I = K_II
    P = _kinked(45.0, (0.0, S, 0.0), l, theta)
    sol = solve(P)
    states = evaluate_tips(P, sol.disc, sol.piece_u, "interaction_integral", None,
                           [crack_length(np.asarray(c.points)) for c in P.cracks])
    assert len(states) == 2
    for st in states:
        assert st.radius == pytest.approx(SIF_RADIUS_H * H)
        assert abs(st.K_II) < 0.015 * K0                 # measured 0.0077-0.0096
        assert st.K_I > 0.9 * K0
        seg = interaction_integrals(P, sol.disc, np.arange(len(sol.disc.pieces)), sol.piece_u,
                                    st.tip.point, st.tip.direction, 0.9 * l)
        assert abs(seg.K_II - st.K_II) < 0.005 * K0      # measured 0.0004-0.0040
        assert st.K_I == pytest.approx(seg.K_I, rel=0.03)  # measured 0.9-2.1 %


def test_a_local_symmetry_step_leaves_the_new_tip_in_mode_one():
    l = 3 * H
    P = builders.cracked_plate(H, 1.0, 20.0, (-S, S, 0.0), 0.0, 5.0, 2.0e7, 0.3, CENTRE)
    sol = solve(P)
    lengths = [crack_length(np.asarray(c.points)) for c in P.cracks]
    after = {}
    for rule, growth in (("mts", None), ("symmetry", l)):
        states = evaluate_tips(P, sol.disc, sol.piece_u, "interaction_integral", None, lengths,
                               None, growth)
        for st in states:
            assert st.K_II / st.K_I == pytest.approx(0.84, abs=0.03)
            assert st.T == pytest.approx(-1.53 * S, rel=0.03)
        kinks = np.degrees([st.kink for st in states])
        assert kinks == pytest.approx([-50.3] * 2 if rule == "mts" else [-29.0] * 2, abs=0.5)
        grown = apply_events(P, [new_segment(P, st, l) for st in states])
        s2 = solve(grown)
        after[rule] = evaluate_tips(grown, s2.disc, s2.piece_u, "interaction_integral", None,
                                    lengths, None, growth)
    for st in after["mts"]:
        assert st.K_II < -0.3 * K0                       # measured -0.40, -0.41
    for st in after["symmetry"]:
        assert abs(st.K_II) < 0.1 * K0                   # measured +0.047, +0.059
        assert st.K_I > 1.1 * K0


# -- the factor of safety of a separated mass: the rigid block -------------------------------

def _wall_and_base(B: float, Hb: float, c: float, phi: float):
    """A B x Hb block on a flat base, a water-filled tension crack along its left side
    (hydrostatic to the top) and Hoek & Bray's drained uplift on the base."""
    from pmm.stability import factor_of_safety

    mass = np.array([[0.0, 0.0], [B, 0.0], [B, Hb], [0.0, Hb]])
    surface = np.array([[0.0, Hb], [0.0, 0.0], [B, 0.0]])
    p0 = 9810.0 * Hb
    r = factor_of_safety(mass, surface, c, np.tan(np.radians(phi)), np.array([0.0, p0, 0.0]),
                         25e3, method="rigid")
    W, V, U = 25e3 * B * Hb, p0 * Hb / 2, p0 * B / 2
    return r, W, V, U


def test_rigid_block_slides_or_topples():
    """Sliding: FS = (c B + (W - U) tan phi) / V while the resultant stays on the base; a block
    whose water moment about the toe beats its weight's has no equilibrium at any strength
    (Hoek & Bray's planar form, the default on one plane, does not see toppling)."""
    r, W, V, U = _wall_and_base(4.0, 6.0, 10e3, 30.0)
    assert r.method == "rigid block"
    assert r.factor == pytest.approx((10e3 * 4.0 + (W - U) * np.tan(np.radians(30.0))) / V,
                                     rel=1e-6)          # 1.803
    tall, W, V, U = _wall_and_base(2.0, 12.0, 10e3, 30.0)
    assert V * 12.0 / 3 + U * 2.0 * 2 / 3 > W * 1.0      # overturning beats restoring
    assert tall.factor == 0.0


def test_rigid_block_on_a_plane_is_hoek_and_bray():
    import test_stability as ts
    from pmm.stability import factor_of_safety

    mass, surface, p = ts.priest()
    r = factor_of_safety(mass, surface, ts.C, np.tan(np.radians(ts.PHI)), p, ts.GAMMA,
                         method="rigid")
    assert r.method == "rigid block"
    assert r.factor == pytest.approx(1.049, abs=5e-4)


def test_a_block_in_a_seat_holds_until_the_water_lifts_it():
    """A path that runs down and back up to the face holds a rigid block at any strength when
    dry (FS_CAP); water in it to near the crest drives it out (the slope's path at 17.5 m)."""
    from pmm.stability import FS_CAP, factor_of_safety, hydrostatic, split_at_level

    path = np.array([[27.0, 20.0], [27.0, 16.0], [26.94, 14.8], [26.9, 13.6], [26.91, 12.4],
                     [27.02, 11.21], [27.21, 10.02], [27.51, 8.86], [27.92, 7.73],
                     [28.46, 6.66], [29.22, 5.73], [30.25, 5.11], [31.26, 5.53]])
    mass = np.vstack([path, [[30.0, 20.0]]])
    tp = np.tan(np.radians(28.0))
    fs = {}
    for level in (None, 17.5):
        s, c, t = split_at_level(path, level, 3.59e3, tp)
        fs[level] = factor_of_safety(mass, s, c, t, hydrostatic(s, level, 9810.0), 23.6e3)
    assert fs[None].factor == FS_CAP
    assert 0.3 < fs[17.5].factor < 0.7                  # measured 0.475
