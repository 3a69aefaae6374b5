"""The sampled stress of Lin & Ku's criterion near a tip: the K field plus the regular stress
fitted with the next Williams terms (pmm.fracture.tips.regular_stress_fit).

Coarse meshes on plates 10 a wide loaded by the exact infinite-plate tractions (BENCHMARKS 8 and
20; pmm.verify runs the same problems 20 a wide)."""

import numpy as np
import pytest

from pmm.fracture.sif import williams_fields
from pmm.fracture.tips import evaluate_tip, find_tips, largest_sample, williams_stress
from pmm.verify import builders as B
from pmm.verify import exact
from pmm.verify.solve import solve

HALF_WIDTH = 5.0


@pytest.mark.parametrize("n", [-1, 1, 2, 3, 4, 5])
@pytest.mark.parametrize("mode", [1, 2])
def test_williams_terms_are_traction_free_equilibrated_fields(n, mode):
    """Each term has free faces (theta = +-pi: s22 = s12 = 0), no divergence and a harmonic
    trace (compatibility), by finite differences."""
    faces = 0.7 * np.array([[-1.0, 1e-13], [-1.0, -1e-13]])
    assert np.abs(williams_stress(faces, n, mode)[:, 1:]).max() < 1e-9
    p, e = np.array([[0.3, 0.4]]), 1e-5
    d1 = (williams_stress(p + [e, 0], n, mode) - williams_stress(p - [e, 0], n, mode)) / (2 * e)
    d2 = (williams_stress(p + [0, e], n, mode) - williams_stress(p - [0, e], n, mode)) / (2 * e)
    scale = max(np.abs(np.concatenate([d1, d2])).max(), 1.0)
    assert abs(d1[0, 0] + d2[0, 2]) < 1e-7 * scale and abs(d1[0, 2] + d2[0, 1]) < 1e-7 * scale
    tr = lambda q: williams_stress(q, n, mode)[:, :2].sum(axis=1)  # noqa: E731
    e = 1e-3
    lap = (tr(p + [e, 0]) + tr(p - [e, 0]) + tr(p + [0, e]) + tr(p - [0, e]) - 4 * tr(p)) / e**2
    assert abs(lap[0]) < 1e-3 * max(1.0, abs(tr(p)[0]))


def test_first_williams_terms_are_the_k_field_and_the_t_stress():
    xl = np.random.default_rng(3).normal(size=(6, 2))
    for mode, sign in ((1, 1.0), (2, -1.0)):
        s = williams_fields(xl, mode, 1.0, 1.0)[2] * np.sqrt(2 * np.pi)
        ref = np.stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1]], axis=1)
        assert np.allclose(williams_stress(xl, 1, mode), sign * ref)
    assert np.allclose(williams_stress(xl, 2, 1), [4.0, 0.0, 0.0])


def test_largest_sample_is_refined_between_samples():
    theta = np.radians(np.arange(-90.0, 90.5, 1.0))
    peak = np.radians(-44.3)
    angle, value, edge = largest_sample(theta, 2.0 - (theta - peak) ** 2)
    assert angle == pytest.approx(peak, abs=1e-9) and value == pytest.approx(2.0) and not edge
    angle, _, edge = largest_sample(theta, theta)
    assert edge and angle == pytest.approx(theta[-1])


@pytest.fixture(scope="module")
def griffith():
    return solve(B.griffith(0.1, half_width=HALF_WIDTH))


@pytest.mark.parametrize("r0", [0.1, 0.2])
def test_griffith_stress_ahead_of_the_tip(griffith, r0):
    """BENCHMARKS 20 at h = a/10: sigma_yy = p [x / sqrt(x^2 - a^2) - 1], x = a + r0 (1.40 p at
    0.1 a, 0.809 p at 0.2 a). Measured (both tips): -1.3 and -1.4 % at 0.1 a, -1.4 and -1.6 %
    at 0.2 a (the fit with 1, x1, x2 and sqrt(r) per component: -3.7 and -8.5 %); the
    interaction integral's K_I is -0.9 % here, which alone gives -1.4 % at 0.1 a and -1.8 % at
    0.2 a."""
    s, a, p = griffith, B.GRIFFITH["a"], B.GRIFFITH["p"]
    x = a + r0
    ref = p * (x / np.sqrt(x * x - a * a) - 1.0)
    for tip in find_tips(s.problem):
        st = evaluate_tip(s.problem, s.disc, s.piece_u, tip, "sampled_stress", r0)
        assert st.sigma_theta_max == pytest.approx(ref, rel=0.025)
        assert abs(np.degrees(st.kink)) < 0.5


@pytest.mark.parametrize("h", [0.4, 0.2])
def test_inclined_crack_sampled_kink_at_coarse_h(h):
    """BENCHMARKS 8, beta = 45 deg, r0 = 0.6 a: the direction of the largest sigma_tt of the
    exact (Westergaard) field is -44.46 deg. Measured (both tips): -44.89 and -45.30 deg at
    h = a/2.5, -45.01 and -45.03 at a/5 (the fit with 1, x1, x2 and sqrt(r) per component: -53
    and -51 deg); the largest sigma_tt -6.7 and -3.0 % at a/2.5, -0.8 and -2.5 % at a/5."""
    I = B.INCLINED
    beta, r0 = np.radians(I["beta_deg"]), 0.6 * I["a"]
    s = solve(B.inclined_crack(h, half_width=HALF_WIDTH))
    ref = np.degrees(exact.sampled_kink_exact(I["centre"], beta, I["a"], (0.0, I["s"], 0.0), 0.0,
                                              r0))
    tips = find_tips(s.problem)
    ang = tips[0].direction + np.radians(ref)
    pt = tips[0].point + r0 * np.array([np.cos(ang), np.sin(ang)])
    sig = exact.crack_plate_stress(pt[None], I["centre"], beta, I["a"], (0.0, I["s"], 0.0), 0.0)[0]
    c, sn = np.cos(ang), np.sin(ang)
    smax = sig[0] * sn * sn + sig[1] * c * c - 2.0 * sig[2] * sn * c
    for tip in tips:                       # the problem is point-symmetric: both tips alike
        st = evaluate_tip(s.problem, s.disc, s.piece_u, tip, "sampled_stress", r0)
        assert np.degrees(st.kink) == pytest.approx(ref, abs=1.0)
        assert st.sigma_theta_max == pytest.approx(smax, rel=0.03 if h < 0.3 else 0.09)
