"""The water-filled edge crack under gravity (BENCHMARKS 19): the interaction integral's
body-force term, and the reference of the suite's confined body.

Gravity alone loads the crack like the face load K0 gamma z, water alone like gamma_w z: both
must give the same error against their half-space references, whether the body-force term
carries the load (gravity) or the face term (water); and with the body-force term K must not
drift with the ring's radius.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from pmm.fracture.sif import interaction_integrals
from pmm.fracture.tips import find_tips
from pmm.verify import builders as B
from pmm.verify import exact
from pmm.verify.solve import solve

H = 0.1
RADII = (0.3, 0.4, 0.6)


def _half_space_K(gamma_w: float, gamma: float) -> float:
    """0.683 (gamma_w - K0 gamma) a sqrt(pi a) with either sign (gravity alone closes)."""
    Hy = B.HYDRO
    net = gamma_w - Hy["nu"] / (1 - Hy["nu"]) * gamma
    return 0.683 * net * Hy["a"] * np.sqrt(np.pi * Hy["a"])


@lru_cache(maxsize=2)
def _rings(load: str):
    """Interaction integrals at RADII of the crack under water alone or gravity alone."""
    if load == "water":
        p = B.hydro_edge_crack(H, gamma=0.0)
    else:
        p = dataclasses.replace(B.hydro_edge_crack(H), water_unit_weight=0.0)
    s = solve(p)
    (tip,) = find_tips(p)
    return [interaction_integrals(p, s.disc, np.arange(len(s.disc.pieces)), s.piece_u,
                                  tip.point, tip.direction, r) for r in RADII]


def test_gravity_K_is_path_independent_with_the_body_term():
    rings = _rings("gravity")
    K = np.array([ii.K_I for ii in rings])
    assert np.ptp(K) < 0.01 * abs(K.mean())
    # the domain and face parts alone drift by more than 10% over the same radii
    without = np.array([ii.K_I - 0.5 * ii.E_prime * ii.I_body[0] for ii in rings])
    assert np.ptp(without) > 0.1 * abs(without.mean())
    assert all(ii.I_body[0] < 0 for ii in rings)        # gravity along the crack closes it


def test_gravity_and_water_have_the_same_error():
    Hy = B.HYDRO
    err_w = np.array([ii.K_I for ii in _rings("water")]) / _half_space_K(Hy["gamma_w"], 0.0) - 1
    err_g = np.array([ii.K_I for ii in _rings("gravity")]) / _half_space_K(0.0, Hy["gamma"]) - 1
    assert np.all(np.abs(err_w - err_g) < 3e-3)
    # both sit below the half-space value by about the confined body's shielding
    assert np.all((err_w < -0.04) & (err_w > -0.09))


def test_benchmark_error_at_h_0_1():
    from pmm.verify.cases import hydro_K

    Hy = B.HYDRO
    ref = exact.hydro_edge_crack_K(Hy["gamma_w"], Hy["gamma"], Hy["nu"], Hy["a"],
                                   B.HYDRO_BODY_FACTOR)
    err = hydro_K(H) / ref - 1
    assert abs(err) < 0.025                               # -1.6% (half-space alone: -6.5%)


def test_confined_body_factor_by_body_fitted_elements():
    pytest.importorskip("skfem")
    from pmm.verify import fem_p1

    body = fem_p1.hydro_edge_crack_K(60, 1e-3)
    half_space = fem_p1.hydro_edge_crack_K(60, 1e-3, 80.0, 80.0)
    assert abs(half_space / _half_space_K(B.HYDRO["gamma_w"], 0.0) - 1) < 0.025
    assert abs(body / half_space - B.HYDRO_BODY_FACTOR) < 0.006
