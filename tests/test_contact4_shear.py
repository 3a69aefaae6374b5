"""A slipping point's reported shear is the one the system carries: c + tan(phi) sigma_n with the
signed sigma_n (pmm.contact.law.contact_terms), in spring_tractions (the criteria's face
tractions) and in the crack-face output (pmm.snapshot) alike; they took max(sigma_n, 0), which
differs at points in tension within a joint's tensile strength."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from pmm.contact.law import SLIP, STICK, JointLaw, contact_terms
from pmm.contact.points import ContactPoints
from pmm.fracture.faces import spring_tractions
from pmm.snapshot import crack_faces


def points(xy, normal, weight) -> ContactPoints:
    m = len(xy)
    rng = np.random.default_rng(7)
    return ContactPoints(xy=np.asarray(xy, float), piece_a=np.arange(m), piece_b=np.arange(m),
                         phi_a=rng.dirichlet(np.ones(3), m), phi_b=rng.dirichlet(np.ones(3), m),
                         normal=np.asarray(normal, float), weight=np.asarray(weight, float),
                         crack=np.full(m, -1))


def test_reported_shear_of_a_slipping_point_is_the_systems_under_tension_too():
    """Slipping points under tension (within the tensile strength), under compression, and a
    sticking one: the tractions that spring_tractions and the crack-face output report are the
    forces of the system's elements (contact_terms, K u - f) on the covers. With
    max(sigma_n, 0) the points in tension reported c where the system carries
    c + tan(phi) sigma_n."""
    c = np.sqrt(0.5)
    p = points([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]],
               [[0.0, 1.0], [c, c], [0.0, 1.0], [0.0, -1.0]], [0.3, 0.5, 0.2, 0.4])
    m = len(p)
    k_n = np.full(m, 2e9)
    law = JointLaw(k_n, 0.4 * k_n, np.full(m, np.tan(np.radians(30.0))), np.full(m, 4e3),
                   np.full(m, 6e3))
    state = np.array([SLIP, SLIP, SLIP, STICK], dtype=np.int8)
    sign = np.array([1.0, -1.0, -1.0, 0.0])
    # normal gaps: open by 1.5 um and 2 um (tension 3 and 4 kPa, below the 6 kPa strength),
    # closed by 3 um (compression 6 kPa); tangential gaps any
    g_n = np.array([1.5e-6, 2e-6, -3e-6, -1e-6])
    g_t = np.array([4e-5, -2e-5, -1e-5, 3e-6])
    jump = g_n[:, None] * p.normal + g_t[:, None] * p.tangent
    # cover displacements (m, 12) that make these jumps: a's covers still, b's moved by
    # jump / |phi_b|^2 along phi_b
    u = np.zeros((m, 12))
    scale = jump / np.sum(p.phi_b**2, axis=1)[:, None]
    for k in range(3):
        u[:, 6 + 2 * k:8 + 2 * k] = p.phi_b[:, k, None] * scale
    np.testing.assert_allclose(np.einsum("mak,mk->ma", p.jump_operator(), u), jump, atol=1e-18)

    K, f = contact_terms(p, state, sign, law, np.zeros(m))
    force = np.einsum("mij,mj->mi", K, u) - f     # the elements carry -w (sigma Gn + tau Gt)
    G = p.jump_operator()
    Gn = np.einsum("mak,ma->mk", G, p.normal)
    Gt = np.einsum("mak,ma->mk", G, p.tangent)
    sigma_sys = -np.einsum("mk,mk->m", force, Gn) / (p.weight * np.einsum("mk,mk->m", Gn, Gn))
    tau_sys = -np.einsum("mk,mk->m", force, Gt) / (p.weight * np.einsum("mk,mk->m", Gt, Gt))

    contact = SimpleNamespace(points=p, jump=jump, state=state, slip_sign=sign, point_law=law,
                              solution=None)
    sigma, tau_b = spring_tractions(contact)
    np.testing.assert_allclose(sigma, sigma_sys, rtol=1e-12)
    np.testing.assert_allclose(sigma[:2], [-3e3, -4e3], rtol=1e-12)       # in tension
    np.testing.assert_allclose(tau_b, tau_sys, rtol=1e-10)
    # the slipping points in tension: c + tan(phi) sigma_n, below c
    expected = -sign[:2] * (4e3 + np.tan(np.radians(30.0)) * np.array([-3e3, -4e3]))
    np.testing.assert_allclose(tau_b[:2], expected, rtol=1e-12)

    out = crack_faces(SimpleNamespace(cracks=[], water_level=None), contact, 0)
    np.testing.assert_allclose(out.cell_data["sigma_n"], sigma_sys, rtol=1e-12)
    np.testing.assert_allclose(out.cell_data["tau"], -tau_sys, rtol=1e-10)   # signed like g_t
