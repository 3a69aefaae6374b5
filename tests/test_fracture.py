"""Crack-tip criteria and stress intensity factors (BENCHMARKS 6 and 8).

Plates are square, 20 a wide, so finite-width effects stay below about 1 % (Feddersen's
sqrt(sec(pi a / W)) = 1.006 for a centre crack with 2a/W = 0.1). Remaining differences come
from the mesh: the displacement jump ends at the edge of the tip's triangle, so the effective
crack is shorter by a fraction of h, which shifts K by up to about 1 % at h = a/20 and
1.5-3 % at h = a/10 depending on where the tip lies in its triangle.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import petsc4py

if "petsc4py.PETSc" not in sys.modules:
    petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.fem.elasticity import elastic_matrix  # noqa: E402
from pmm.fracture import (equivalent_sif, interaction_integrals, kink_angle,  # noqa: E402
                          max_sigma_theta, sigma_theta, stress_intensity, williams_fields)
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,  # noqa: E402
                         body_polygon)
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

apply_solver_options({})


# -- criterion ------------------------------------------------------------------------------

@pytest.mark.parametrize("ratio, expected", [(0.25, -25.33), (0.5, -40.21), (1.0, -53.13)])
def test_kink_angle_table(ratio, expected):
    assert np.degrees(kink_angle(1.0, ratio)) == pytest.approx(expected, abs=0.01)
    assert np.degrees(kink_angle(2.0, -2.0 * ratio)) == pytest.approx(-expected, abs=0.01)


def test_kink_angle_limits():
    assert np.degrees(kink_angle(0.0, 1.0)) == pytest.approx(-70.53, abs=0.01)
    assert kink_angle(3.0, 0.0) == 0.0
    th = kink_angle(np.array([1.0, 1.0, 0.0]), np.array([0.0, 0.5, 1.0]))
    assert th.shape == (3,) and th[0] == 0.0


def test_equivalent_sif_and_stationarity():
    assert equivalent_sif(2.0, 0.0, 0.0) == pytest.approx(2.0)
    KI, KII = 1.0, np.array([0.1, 0.5, 2.0])
    th = kink_angle(KI, KII)
    d = 1e-6                       # d sigma_tt / d theta = 0 at theta_c
    slope = (equivalent_sif(KI, KII, th + d) - equivalent_sif(KI, KII, th - d)) / (2 * d)
    assert np.all(np.abs(slope) < 1e-6)
    # the direction of the largest sigma_tt without T is the closed-form angle
    th_num, smax = max_sigma_theta(KI, KII, 0.0, 0.01)
    assert np.allclose(th_num, th, atol=1e-7)
    assert np.allclose(smax, equivalent_sif(KI, KII, th) / np.sqrt(2 * np.pi * 0.01))


def test_generalized_mts_with_t_stress():
    KI, KII, r0 = 1.0, 0.5, 0.05
    grid = np.linspace(-np.pi, np.pi, 200001)
    for T in (-2.0, 0.0, 1.0):
        th, smax = max_sigma_theta(KI, KII, T, r0)
        brute = grid[np.argmax(sigma_theta(KI, KII, T, r0, grid))]
        assert th == pytest.approx(brute, abs=1e-4)
        assert smax == pytest.approx(sigma_theta(KI, KII, T, r0, th))
    # T sin^2(theta): a positive T-stress enlarges the kink angle, a negative one reduces it
    th_neg = max_sigma_theta(KI, KII, -2.0, r0)[0]
    th_pos = max_sigma_theta(KI, KII, 1.0, r0)[0]
    assert abs(th_pos) > abs(kink_angle(KI, KII)) > abs(th_neg)


def test_williams_fields_are_consistent():
    """The auxiliary gradients are the derivatives of the displacements, stress = D eps."""
    E, nu = 3.0, 0.25
    mu, kappa = E / (2 * (1 + nu)), 3 - 4 * nu
    D = elastic_matrix(E, nu, "strain")
    x = np.random.default_rng(1).uniform(-1, 1, (25, 2))
    for mode in (1, 2):
        u, g, s = williams_fields(x, mode, mu, kappa)
        for j in range(2):
            dx = np.zeros(2)
            dx[j] = 1e-6
            fd = (williams_fields(x + dx, mode, mu, kappa)[0]
                  - williams_fields(x - dx, mode, mu, kappa)[0]) / 2e-6
            assert np.abs(fd - g[:, :, j]).max() < 1e-7 * np.abs(g).max()
        eps = np.stack([g[:, 0, 0], g[:, 1, 1], g[:, 0, 1] + g[:, 1, 0]], -1)
        assert np.allclose(eps @ D.T, np.stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1]], -1))
    # mode I: sigma_22 ahead of the tip is K / sqrt(2 pi r); mode II: sigma_12
    r = np.array([[0.3, 0.0]])
    assert williams_fields(r, 1, mu, kappa)[2][0, 1, 1] == pytest.approx(1 / np.sqrt(2 * np.pi * 0.3))
    assert williams_fields(r, 2, mu, kappa)[2][0, 0, 1] == pytest.approx(1 / np.sqrt(2 * np.pi * 0.3))


# -- stress intensity factors ----------------------------------------------------------------

def _plate(half: float, h: float, crack: np.ndarray, pressure: float = 0.0,
           tension: float = 0.0) -> Problem:
    """A square plate [-half, half]^2 with one crack; a pin at the bottom and a roller on top."""
    L = half
    body = body_polygon([(-L, -L), (L, -L), (L, L), (-L, L)])
    supports = [Dirichlet(np.array([[0, 0, -h, -L, h, -L]], float), "xy"),
                Dirichlet(np.array([[0, 0, h, L, -h, L]], float), "x")]
    loads = []
    if tension:
        loads = [Neumann(np.array([[0, 0, L, L, -L, L]], float), traction=(0.0, tension)),
                 Neumann(np.array([[0, 0, -L, -L, L, -L]], float), traction=(0.0, -tension))]
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(2.0e7, 0.3)], plane="strain",
                   cracks=[CrackData(crack, pressure)], dirichlet=supports, neumann=loads)


def _solve(problem: Problem):
    disc = discretize(problem)
    sol = solve_static(problem, disc, PETSc.COMM_SELF)
    return disc, sol.layout.pieces, sol.piece_u()


@pytest.fixture(scope="module")
def griffith(shared_solve):
    """The pressurized Griffith crack of tests/test_cracks.py (a = 1, p = 1, on a free plate
    20 a wide, h = a/20, the grid off the crack's lines), solved once for both modules."""
    from test_cracks import A, P, griffith_a20

    solved = griffith_a20(shared_solve)
    problem = solved.problem
    return (problem, problem.cracks[0].points, P * np.sqrt(np.pi * A),
            (solved.disc, solved.solution.layout.pieces, solved.piece_u))


def test_pressurized_griffith_crack(griffith):
    problem, crack, K0, (disc, pieces, u) = griffith
    for tip, direction in ((crack[1], (1.0, 0.0)), (crack[0], (-1.0, 0.0))):
        res = [interaction_integrals(problem, disc, pieces, u, tip, direction, rad)
               for rad in (0.3, 0.5)]
        for r in res:
            assert r.K_I == pytest.approx(K0, rel=0.03)
            assert abs(r.K_II) < 0.01 * K0
            assert r.J == pytest.approx(r.J_from_K, rel=0.05)
            assert r.I_faces[0] > 0 and r.I_faces[1] == pytest.approx(0.0, abs=1e-12)
        # domain independence of the integral
        assert res[0].K_I == pytest.approx(res[1].K_I, rel=0.01)


def test_face_pressure_term_is_needed(griffith):
    """Without its face term the pressurized crack's K_I is far off: the term carries weight."""
    problem, crack, K0, (disc, pieces, u) = griffith
    r = interaction_integrals(problem, disc, pieces, u, crack[1], (1.0, 0.0), 0.5)
    K_domain_only = 0.5 * r.E_prime * r.I_domain[0]
    assert abs(K_domain_only - K0) > 0.1 * K0


@pytest.mark.parametrize("beta_deg", [30.0, 45.0])
def test_inclined_centre_crack(beta_deg):
    a, s = 1.0, 1.0e4
    beta = np.radians(beta_deg)
    t = np.array([np.cos(beta), np.sin(beta)])
    centre = np.array([0.0123, 0.0071])
    crack = np.array([centre - a * t, centre + a * t])
    problem = _plate(10.0 * a, a / 10, crack, tension=s)
    disc, pieces, u = _solve(problem)
    K0 = s * np.sqrt(np.pi * a)
    KI, KII = K0 * np.cos(beta) ** 2, K0 * np.sin(beta) * np.cos(beta)
    theta_c = np.degrees(kink_angle(KI, KII))
    # both tips see the same K_I, K_II in their own frames (the problem is point-symmetric)
    for tip, direction in ((crack[1], t), (crack[0], -t)):
        k1, k2 = stress_intensity(problem, disc, pieces, u, tip, direction, 0.5)
        assert k1 == pytest.approx(KI, rel=0.05)
        assert k2 == pytest.approx(KII, rel=0.05)
        assert np.degrees(kink_angle(k1, k2)) == pytest.approx(theta_c, abs=3.0)
        # the direction can also be given as an angle
        angle = np.arctan2(direction[1], direction[0])
        assert stress_intensity(problem, disc, pieces, u, tip, angle, 0.5)[0] == pytest.approx(k1)
        # T = -s cos(2 beta) by the point-force field: measured within 0.9 % of s
        T = interaction_integrals(problem, disc, pieces, u, tip, direction, 0.5).T
        assert T == pytest.approx(-s * np.cos(2 * beta), abs=0.03 * s)


def _all_pieces(disc, pieces, u) -> np.ndarray:
    full = np.zeros((len(disc.pieces), 6))
    full[pieces] = u
    return full


def test_t_stress_of_the_pressurised_crack(griffith):
    """T = -p (the constant sigma_11 at the tip), whatever the radius; measured -1.009 p and
    -1.015 p."""
    problem, crack, K0, (disc, pieces, u) = griffith
    p = K0 / np.sqrt(np.pi)
    for radius in (0.2, 0.3):
        r = interaction_integrals(problem, disc, pieces, u, crack[1], (1.0, 0.0), radius)
        assert r.T == pytest.approx(-p, rel=0.04)
        assert r.face_sigma_22 == pytest.approx(-p)


def test_sampled_stress_of_the_pressurised_crack(griffith):
    """BENCHMARKS 20: sigma_theta at r0 = 0.1 a, h = a/20, against p [x / sqrt(x^2 - a^2) - 1]:
    measured 0.985-0.993 over tip positions (the K field alone gives 1.60 of it); both tips,
    straight ahead. At h = a/40 (300k pieces: too slow here): 0.974."""
    from pmm.fracture.tips import evaluate_tip, find_tips

    problem, crack, K0, (disc, pieces, u) = griffith
    p, a, r0 = K0 / np.sqrt(np.pi), 1.0, 0.1
    x = a + r0
    exact = p * (x / np.sqrt(x * x - a * a) - 1.0)
    full = _all_pieces(disc, pieces, u)
    for tip in find_tips(problem):
        st = evaluate_tip(problem, disc, full, tip, "sampled_stress", r0)
        assert st.sigma_theta_max == pytest.approx(exact, rel=0.03)
        assert abs(np.degrees(st.kink)) <= 1.0
