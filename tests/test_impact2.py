"""The dynamic stage's contact under average acceleration is energy-consistent at an
open-close: a pair that opens or closes in a step takes the discrete gradient of its penalty
spring's energy (pmm.contact.motion.consistent_normal), so a landing gains no energy, and a
block whose base chatters on an incline still slides near the closed form."""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene as run
from test_outside4_dynamics import DROP_WEIGHT, G, down_slope, drop, history, slab_incline

pytest.importorskip("petsc4py")

H0 = 0.2                            # m: the drop; the block lands at 0.2 s
IMPACT = DROP_WEIGHT * H0           # J per m


def test_discrete_gradient_is_the_springs_energy_change_and_the_spring_in_steady_contact():
    from pmm.contact.motion import consistent_normal
    k = np.full(4, 3.0e8)
    g0 = np.array([-2e-4, 1e-3, -1e-4, 2e-3])
    g = np.array([3e-4, -5e-4, -3e-4, 1e-3])
    V = lambda x: 0.5 * k * np.minimum(x, 0.0) ** 2
    for gamma in (0.5, 0.6, 1.0):
        F, kt, cross = consistent_normal(k, g0, g, gamma)
        assert cross.tolist() == [True, True, False, False]
        F0 = k * np.maximum(-g0, 0.0)
        mean = (1 - gamma) * F0 + gamma * F
        # the mean force times the gap's change is the energy the spring gave back
        assert np.allclose((mean * (g - g0))[:2], -(V(g) - V(g0))[:2], rtol=1e-12)
        assert F[2] == pytest.approx(-k[2] * g[2]) and F[3] == 0.0
        eps = 1e-9
        Fe = consistent_normal(k, g0, g + eps, gamma)[0]
        assert np.allclose(kt[:2], -(Fe - F)[:2] / eps, rtol=1e-5)


@pytest.mark.parametrize("dt", [0.005, 0.004])
def test_a_landing_under_average_acceleration_never_raises_the_energy(tmp_path, dt):
    """A 0.6 x 0.4 m block dropped 0.2 m on a stiff ground under beta 1/4, gamma 1/2 (the
    default), every step recorded to 0.26 s (the landing at 0.2 s and what follows): the
    total energy (kinetic + strain + gravity + penalty + friction work) never rises above its
    start by more than 1e-3 of the impact's energy, and the block never rises above where it
    was let go. Before: the landing gained most of the impact's energy back."""
    s = run(tmp_path, drop(H0, 0.26, beta=0.25, gamma=0.5, dt=dt, every=1), "drop")
    e = s["dynamic"]["energy"]
    assert len(e) == s["dynamic"]["steps"] + 1
    assert max(x["total"] for x in e) < 1e-3 * IMPACT
    assert max(x["penalty"] for x in e) > 0.01 * IMPACT          # it did land
    assert history(s, "c")[:, 2].max() <= 1e-6


def test_a_block_with_a_chattering_base_slides_near_the_closed_form(tmp_path):
    """test_outside4_dynamics' 0.8 x 0.5 m block on a 30 degree slab, phi = 20, under average
    acceleration at dt = 0.01 (its base chatters: pairs open and close every step) for 0.6 s:
    the slide d = g (sin a - cos a tan phi) t^2 / 2 to 10 % (measured 7 % short; at 1 s 3.9 %
    short, where the springs alone were 1.8 % short; the one-sided velocity take-back tried
    before braked this block to a third of its slide), and the block's speed to 10 %."""
    T = 0.6
    s = run(tmp_path, slab_incline(30.0, 20.0, T, beta=0.25, gamma=0.5, dt=0.01, every=60),
            "slide")
    a, mu = np.radians(30.0), np.tan(np.radians(20.0))
    d = down_slope(history(s, "c"), 30.0)[-1]
    acc = G * (np.sin(a) - np.cos(a) * mu)
    assert d == pytest.approx(acc * T ** 2 / 2, rel=0.10)
    mass = 0.8 * 0.5 * 1.8e4 / G
    kinetic = s["dynamic"]["energy"][-1]["kinetic"]
    assert np.sqrt(2 * kinetic / mass) == pytest.approx(acc * T, rel=0.10)
