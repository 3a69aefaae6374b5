"""The closed crack with Coulomb friction (BENCHMARKS 12) and the spring tractions on its faces.

Two faults made its K_II wander (-3.9 %, +7.5 %, +7.3 %, -4.9 % at h = a/5 ... a/40) and its slip
look converged by luck: the benchmark's held base segment was clamped at zero displacement under
a 1e-2 strain (the faces carried 0.5 % less than sigma, the slip 5 % more), and the springs'
tractions were averaged along the crack over a flat window, whose count of up/down-triangle
edges set the value next to each tip (K_II +12.8 % and -6.3 % at the two tips, h = a/20).
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.contact.law import joint_law
from pmm.fracture.faces import ContactTractions, spring_tractions
from pmm.verify import builders as B
from pmm.verify.solve import solve, solve_contact

F = B.FRICTION


def _alternating_edges(h: float, n: int, trend, start: float) -> ContactTractions:
    """Contact points (2 Gauss points an edge) of n face edges of lengths 0.54 h and 0.46 h in
    turn, those from ``start`` on; their traction trend(s) times 1.15 on one kind of edge and
    1 - 0.15 x 0.54 / 0.46 on the other (the penalty springs' alternation a few h from a tip;
    the length-weighted mean is the trend)."""
    lengths = np.where(np.arange(n) % 2 == 0, 0.54 * h, 0.46 * h)
    ends = np.concatenate([[0.0], np.cumsum(lengths)])
    g = 0.5 + np.array([-0.5, 0.5]) / np.sqrt(3.0)
    s = (ends[:-1, None] + g[None, :] * lengths[:, None]).ravel()
    swing = np.repeat(np.where(np.arange(n) % 2 == 0, 1.15, 1 - 0.15 * 0.54 / 0.46), 2)
    keep = s > start
    return ContactTractions(s[keep], (trend(s) * swing[:, None])[keep], np.ones(keep.sum(), bool),
                            np.repeat(lengths / 2, 2)[keep], 2.0 * h)


@pytest.mark.parametrize("gradient", [0.0, 0.3])
@pytest.mark.parametrize("start", [0.0, 0.13, 0.27, 0.41])
def test_face_traction_ignores_the_edge_alternation_and_follows_a_gradient(gradient, start):
    """Next to the ends (where the interaction integral weighs the faces most) the fitted
    traction is the trend to 0.5 %, wherever the points start: the flat mean over a window
    that held one edge more of one kind was 2.3 % off, and held flat it missed the gradient."""
    h = 0.1
    trend = lambda s: np.stack([0.364 * (1 + gradient * s), 1 + gradient * s], 1)  # noqa: E731
    t = _alternating_edges(h, 40, trend, start * h)
    q = np.concatenate([np.linspace(0.0, 0.3, 7), [t.s[-1] + 0.3]])
    assert t.at(q) == pytest.approx(trend(q), rel=0.005)


def test_face_traction_is_not_extended_through_an_open_stretch():
    """Closed near the mouth, open in the middle, closed again over less than a window
    before the tip's skipped end (the dry slope's crack): the end is held, not extended along
    a line through the gap (which would put several times the traction at the tip)."""
    h = 0.5
    s = np.linspace(0.05, 2.45, 25)
    closed = (s < 0.2) | (s > 1.75)
    left = np.where(closed[:, None], np.array([[500.0, 4000.0]]), 0.0)
    left[s < 0.2] = [6000.0, 7000.0]
    t = ContactTractions(s, left, closed, np.full(len(s), 0.1), 2.0 * h)
    at_tip = t.at(np.array([4.0]))[0]
    assert np.all(np.abs(at_tip) <= np.abs(left).max(axis=0))
    assert at_tip == pytest.approx(t.at(np.array([s[-1]]))[0])


@pytest.fixture(scope="module")
def sheared():
    """The closed crack at h = a/10 (all 78 points slip), and the open crack under the same
    driving shear with traction-free faces and no contact: the same discretization."""
    h = 0.1
    law = joint_law(F["E"], h, 0.0, F["phi_deg"], F["cohesion"], 0.0)
    closed = solve_contact(B.sheared_crack(h), law)
    t_eff = B.friction_driving_shear()
    free = solve(B.cracked_plate(h, F["a"], 0.0, (0.0, 0.0, t_eff), 0.0, F["half_width"],
                                 F["E"], F["nu"], F["centre"]))
    return closed, free


def test_closed_crack_carries_sigma_and_slips_as_the_free_crack(sheared):
    """The faces carry sigma (0.02 % short: the penalty), every point slips, and the slip at the
    centre is the traction-free crack's under tau - mu sigma (the friction adds nothing of its
    own; both are 6 % short of the exact slip at h = a/10: the jump dies in the tip's triangle)."""
    closed, free = sheared
    assert closed.contact.counts() == {"open": 0, "stick": 0, "slip": len(closed.contact.points)}
    sigma, _ = spring_tractions(closed.contact)
    p = closed.contact.points
    mid = np.abs(p.xy[:, 0] - F["centre"][0]) < 0.5 * F["a"]
    assert np.sum(p.weight[mid] * sigma[mid]) / np.sum(p.weight[mid]) == pytest.approx(
        F["sigma"], rel=1e-3)
    slip = closed.jump(F["centre"], (0.0, 1.0))[0]
    assert slip == pytest.approx(free.jump(F["centre"], (0.0, 1.0))[0], rel=0.01)


def test_closed_crack_K_II_at_both_tips(sheared):
    """K_II = (tau - mu sigma) sqrt(pi a) at each tip within 2 % at h = a/10 (measured -1.0 %,
    -1.1 %; the free crack's -1.5 %), and K_I = 0 (the springs' normal traction cancels the
    compression's) to 3 % of it."""
    closed, _ = sheared
    ref = B.friction_driving_shear() * np.sqrt(np.pi * F["a"])
    tips = closed.tips("interaction_integral")
    assert [t.K_II for t in tips] == pytest.approx([ref, ref], rel=0.02)
    assert all(abs(t.K_I) < 0.03 * ref for t in tips)
    assert all(t.closed for t in tips)
