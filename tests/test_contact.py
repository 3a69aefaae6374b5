"""Contact on crack faces and between touching bodies: the penalty patch, a closed crack in
compression, a block on an incline, a closed crack in compression and shear (Coulomb friction
with cohesion), the open-close iteration and extreme penalties; the command line on an incline
without static equilibrium and on a closed joint.

Sign conventions (pmm.contact.law): g = u_b - u_a, n from a to b, t = (-n_y, n_x);
g_n < 0 is interpenetration, sigma_n = -k_n g_n the compression a closed point carries, and the
shear traction on face b is -k_s g_t at a stick point, -s (c + tan(phi) sigma_n) at a slip point.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pmm.contact.iteration import ContactError, solve_with_contact
from pmm.contact.law import OPEN, SLIP, STICK, joint_law
from pmm.discretize import discretize
from pmm.fields import displacement_at, piece_at, piece_stress
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,
                         body_polygon)
from pmm.verify import builders
from runner import run_cli  # noqa: E402

PETSc = pytest.importorskip("petsc4py.PETSc")

E, NU = 1.0e7, 0.3
LATERAL = NU / (1 - NU)           # sigma_xx / sigma_yy under lateral confinement (plane strain)


# ----------------------------------------------------------------------------------- helpers

def seg(body: int, p, q) -> list[float]:
    """One boundary segment row [body, ring 0, x0, y0, x1, y1]."""
    return [float(body), 0.0, float(p[0]), float(p[1]), float(q[0]), float(q[1])]


def segs(*rows) -> np.ndarray:
    return np.array(rows, float)


def contact(problem: Problem, law, max_iterations: int = 30, log=None):
    """Discretize and run the open-close iteration serially."""
    disc = discretize(problem)
    result = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, max_iterations, log=log)
    return disc, result


def gaps(result) -> tuple[np.ndarray, np.ndarray]:
    """g_n, g_t at the contact points."""
    p = result.points
    return (np.einsum("mk,mk->m", result.jump, p.normal),
            np.einsum("mk,mk->m", result.jump, p.tangent))


def wmean(values: np.ndarray, result) -> float:
    """Mean over the interface, weighted by the length each contact point stands for."""
    w = result.points.weight
    return float(np.sum(w * values) / np.sum(w))


def all_piece_u(disc, result) -> np.ndarray:
    return result.solution.all_piece_u(disc.covers.piece_covers)


def stresses(problem: Problem, disc, piece_u: np.ndarray) -> np.ndarray:
    return piece_stress(disc, problem.D(), np.arange(len(disc.pieces)), piece_u)


def solve_plain(problem: Problem):
    """A static solve without contact (one body, no cracks): (disc, piece_u)."""
    from pmm.solvers.static import solve_static

    disc = discretize(problem)
    sol = solve_static(problem, disc, PETSc.COMM_SELF)
    return disc, sol.piece_u()


def u_at(disc, piece_u: np.ndarray, point) -> np.ndarray:
    point = np.asarray(point, float)
    k = piece_at(disc, point)
    assert k >= 0
    return displacement_at(disc, np.array([k]), piece_u[[k]], point[None])[0]


def tractions_on_b(result) -> tuple[np.ndarray, np.ndarray]:
    """Normal compression sigma_n (m,) and shear traction on face b along t (m,) carried by the
    springs and the friction, as the law defines them."""
    law, state = result.law, result.state
    g_n, g_t = gaps(result)
    sigma = np.where(state != OPEN, -law.k_n * g_n, 0.0)
    tau_b = np.where(state == STICK, -law.k_s * g_t,
                     np.where(state == SLIP, -result.slip_sign
                              * (law.cohesion + law.tan_phi * np.maximum(sigma, 0.0)), 0.0))
    return sigma, tau_b


def check_history(result) -> None:
    """The history has one entry per iteration, ends settled, and counts every point."""
    h = result.history
    assert len(h) == result.iterations >= 1
    assert [e["iteration"] for e in h] == list(range(1, result.iterations + 1))
    assert h[-1]["changed"] == 0
    assert all(e["changed"] > 0 for e in h[:-1])
    assert all(e["open"] + e["stick"] + e["slip"] == len(result.points) for e in h)
    assert {k: h[-1][k] for k in ("open", "stick", "slip")} == result.counts()
    assert np.array_equal(np.bincount(result.state, minlength=3),
                          [h[-1]["open"], h[-1]["stick"], h[-1]["slip"]])


# --------------------------------------------------------------- 1. the penalty patch (13)

X0, X1, Y0, YM, Y1 = 0.011, 2.011, 0.017, 1.013, 2.017
P_PATCH, H_PATCH = 1.0e5, 0.2


def patch_problem(two_bodies: bool = True) -> Problem:
    """Two bodies stacked along y = YM (or the uncut body): base fixed in y, all four sides
    fixed in x, pressure on top: uniform sigma_yy = -p, sigma_xx = -nu/(1-nu) p."""
    if two_bodies:
        bodies = [body_polygon([(X0, Y0), (X1, Y0), (X1, YM), (X0, YM)]),
                  body_polygon([(X0, YM), (X1, YM), (X1, Y1), (X0, Y1)])]
        sides = segs(seg(0, (X0, Y0), (X0, YM)), seg(0, (X1, Y0), (X1, YM)),
                     seg(1, (X0, YM), (X0, Y1)), seg(1, (X1, YM), (X1, Y1)))
        top = 1
    else:
        bodies = [body_polygon([(X0, Y0), (X1, Y0), (X1, Y1), (X0, Y1)])]
        sides = segs(seg(0, (X0, Y0), (X0, Y1)), seg(0, (X1, Y0), (X1, Y1)))
        top = 0
    return Problem(h=H_PATCH, bodies=bodies, body_material=np.zeros(len(bodies), int),
                   materials=[MaterialData(E, NU, 0.0)],
                   dirichlet=[Dirichlet(segs(seg(0, (X0, Y0), (X1, Y0))), "y"),
                              Dirichlet(sides, "x")],
                   neumann=[Neumann(segs(seg(top, (X0, Y1), (X1, Y1))), pressure=P_PATCH)])


@pytest.fixture(scope="module")
def uncut_patch():
    problem = patch_problem(two_bodies=False)
    disc, pu = solve_plain(problem)
    return problem, disc, pu


@pytest.mark.parametrize("penalty", [0.0, 3.7e8, 2.0e11], ids=["automatic", "user-low", "user-high"])
def test_penalty_patch(penalty, uncut_patch):
    """Uniform pressure crosses the interface unchanged; the penetration is p / k_n."""
    problem = patch_problem()
    law = joint_law(E, H_PATCH, penalty, 30.0, 0.0, 0.0)
    k_n = penalty if penalty > 0 else 100.0 * E / H_PATCH
    assert law.k_n == pytest.approx(k_n, rel=1e-15)
    assert law.k_s == pytest.approx(0.4 * k_n, rel=1e-15)
    disc, r = contact(problem, law)
    assert r.iterations == 1
    assert r.counts() == {"open": 0, "stick": len(r.points), "slip": 0}
    assert len(r.points) > 20
    np.testing.assert_allclose(r.points.normal, np.tile([0.0, 1.0], (len(r.points), 1)), atol=1e-12)
    assert np.sum(r.points.weight) == pytest.approx(X1 - X0, rel=1e-9)   # the whole interface
    g_n, g_t = gaps(r)
    np.testing.assert_allclose(g_n, -P_PATCH / k_n, rtol=1e-4)
    assert np.max(np.abs(g_t)) < 1e-3 * P_PATCH / k_n
    assert r.solution.residual < 1e-10

    s = stresses(problem, disc, all_piece_u(disc, r))
    uproblem, udisc, upu = uncut_patch
    s_uncut = stresses(uproblem, udisc, upu)
    exact = np.array([-LATERAL * P_PATCH, -P_PATCH, 0.0])
    assert np.max(np.abs(s_uncut - exact)) < 1e-8 * P_PATCH
    assert np.max(np.abs(s - s_uncut.mean(axis=0))) < 1e-4 * P_PATCH
    # the top settles by the uncut body's settlement plus the penetration
    top = ((X0 + X1) / 2 + 0.0123, Y1)
    u2 = u_at(disc, all_piece_u(disc, r), top)
    u1 = u_at(udisc, upu, top)
    assert u2[1] - u1[1] == pytest.approx(-P_PATCH / k_n, rel=1e-4, abs=1e-8 * abs(u1[1]))
    check_history(r)


# ----------------------------------------------- 2. a closed crack inside a block, compressed

W_BOX, H_BOX, P_BOX = 4.0, 0.2, 1.0e5
O_BOX = np.array([0.0123, 0.0345])
CENTRE = O_BOX + W_BOX / 2
BETA = np.radians(30.0)
T30 = np.array([np.cos(BETA), np.sin(BETA)])
N30 = np.array([-np.sin(BETA), np.cos(BETA)])
INCLINED = np.array([CENTRE - T30, CENTRE + T30])       # half length 1 = 5 h
SIGMA_BOX = np.array([[-LATERAL * P_BOX, 0.0], [0.0, -P_BOX]])
SN_30 = float(-(N30 @ SIGMA_BOX @ N30))                   # 85.7 kPa compression on the crack
TAU_30 = float(abs(np.array([-N30[1], N30[0]]) @ SIGMA_BOX @ N30))   # 24.7 kPa
PHI_STAR = np.degrees(np.arctan(TAU_30 / SN_30))          # 16.10 deg: below it the crack slips


def box_problem(cracks=(), W: float = W_BOX) -> Problem:
    """A laterally confined block (rollers at the base and both sides), pressure on top."""
    o = O_BOX
    c = [o, o + [W, 0], o + [W, W], o + [0, W]]
    return Problem(h=H_BOX, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(E, NU, 0.0)], cracks=list(cracks),
                   dirichlet=[Dirichlet(segs(seg(0, c[0], c[1])), "y"),
                              Dirichlet(segs(seg(0, c[3], c[0]), seg(0, c[1], c[2])), "x")],
                   neumann=[Neumann(segs(seg(0, c[2], c[3])), pressure=P_BOX)])


def far_from_tips(disc, crack: np.ndarray, distance: float) -> np.ndarray:
    cen = disc.pieces.centroid
    d = np.minimum(np.linalg.norm(cen - crack[0], axis=1), np.linalg.norm(cen - crack[-1], axis=1))
    return d > distance


@pytest.fixture(scope="module")
def uncracked_box_stress():
    problem = box_problem()
    disc, pu = solve_plain(problem)
    s = stresses(problem, disc, pu)
    exact = np.array([SIGMA_BOX[0, 0], SIGMA_BOX[1, 1], 0.0])
    assert np.max(np.abs(s - exact)) < 1e-8 * P_BOX
    return s.mean(axis=0)


@pytest.fixture(scope="module")
def closed_crack():
    problem = box_problem([CrackData(INCLINED)])
    law = joint_law(E, H_BOX, 0.0, 30.0, 0.0, 0.0)
    disc, r = contact(problem, law)
    return problem, disc, r


def test_closed_crack_stays_closed_and_sticks(closed_crack, uncracked_box_stress):
    problem, disc, r = closed_crack
    assert r.iterations == 1
    assert r.counts() == {"open": 0, "stick": len(r.points), "slip": 0}
    np.testing.assert_allclose(r.points.normal, np.tile(N30, (len(r.points), 1)), atol=1e-9)
    # a node on each tip: the points cover the whole crack
    assert np.sum(r.points.weight) == pytest.approx(2.0, rel=1e-6)
    g_n, g_t = gaps(r)
    k_n, k_s = r.law.k_n, r.law.k_s
    assert np.all(g_n < 0)                                    # touching, no gap
    assert np.max(-g_n) <= 2.0 * SN_30 / k_n                  # no penetration beyond the springs'
    assert wmean(-g_n, r) * k_n / SN_30 == pytest.approx(1.0, abs=0.06)      # measured 0.96
    assert abs(wmean(g_t, r)) * k_s / TAU_30 == pytest.approx(1.0, abs=0.06)  # measured 0.96
    sigma, tau_b = tractions_on_b(r)
    assert np.all(np.abs(tau_b) <= r.law.tan_phi * sigma)    # Coulomb holds at every point
    # stresses: those of the uncracked body away from the tips (the jump stops in their
    # triangles); measured 0.60% beyond 3 h, 1.04% beyond 2 h, 6.3% at the worst tip piece
    s = stresses(problem, disc, all_piece_u(disc, r))
    err = np.max(np.abs(s - uncracked_box_stress), axis=1) / P_BOX
    assert np.all(np.isfinite(s))
    assert np.max(err[far_from_tips(disc, INCLINED, 3 * H_BOX)]) < 0.01
    assert np.max(err) < 0.10
    check_history(r)


@pytest.mark.parametrize("phi, sticks", [(PHI_STAR + 1.0, True), (PHI_STAR - 1.0, False)],
                         ids=["above", "below"])
def test_closed_crack_friction_threshold(phi, sticks):
    """The compressed inclined crack sticks when tan(phi) > tau / sigma_n, else it slips."""
    problem = box_problem([CrackData(INCLINED)])
    disc, r = contact(problem, joint_law(E, H_BOX, 0.0, phi, 0.0, 0.0))
    counts = r.counts()
    assert counts["open"] == 0
    if sticks:
        assert counts["stick"] == len(r.points)
    else:
        assert counts["slip"] == len(r.points)           # measured: every point slips
        g_n, g_t = gaps(r)
        assert np.all(np.sign(g_t) == r.slip_sign)
        assert abs(wmean(g_t, r)) > 20 * TAU_30 / r.law.k_s   # it slides, far beyond the offset
    assert r.iterations <= 4
    check_history(r)


def test_closed_crack_face_pressure_is_effective_stress(closed_crack):
    """A uniform pressure in the closed crack: the springs carry sigma_n - p, the bulk the same
    total stress."""
    _, _, dry = closed_crack
    pc = 0.4 * SN_30
    problem = box_problem([CrackData(INCLINED, pressure=pc)])
    disc, r = contact(problem, joint_law(E, H_BOX, 0.0, 30.0, 0.0, 0.0))
    assert r.counts()["stick"] == len(r.points)
    assert len(r.points) == len(dry.points)
    ratio = wmean(gaps(r)[0], r) / wmean(gaps(dry)[0], dry)
    assert ratio == pytest.approx((SN_30 - pc) / SN_30, rel=1e-3)      # measured 3e-5
    s = stresses(problem, disc, all_piece_u(disc, r))
    far = far_from_tips(disc, INCLINED, 3 * H_BOX)
    exact = np.array([SIGMA_BOX[0, 0], SIGMA_BOX[1, 1], 0.0])
    assert np.max(np.abs(s[far] - exact)) < 0.01 * P_BOX


# ----------------------------------------------------------------- 3. block on an incline (10)

ALPHA = np.radians(30.0)
GAMMA = 2.0e4                     # unit weight, N/m^3
H_INC = 0.2
O_INC = np.array([0.013, 0.021])
S_UP = np.array([np.cos(ALPHA), np.sin(ALPHA)])          # up the slope
N_UP = np.array([-np.sin(ALPHA), np.cos(ALPHA)])         # out of the slope


def slab_problem(length: float = 4.0, thickness: float = 0.6, base: float = 0.6) -> Problem:
    """A block lying on an inclined base of the same length (their ends flush, so that the
    interface has no corner of the block pressing into the base), the base held at its bottom."""
    a, b = O_INC, O_INC + length * S_UP
    lower = body_polygon([a - base * N_UP, b - base * N_UP, b, a])
    block = body_polygon([a, b, b + thickness * N_UP, a + thickness * N_UP])
    return Problem(h=H_INC, bodies=[lower, block], body_material=np.array([0, 0]),
                   materials=[MaterialData(E, NU, GAMMA)],
                   dirichlet=[Dirichlet(segs(seg(0, a - base * N_UP, b - base * N_UP)), "xy")])


def block_corners(h_scale: float = 1.0, shift=O_INC):
    """A block on the middle 40% of the inclined top of a base with a horizontal bottom."""
    L, b, T = 4.0, 0.5, 0.8
    o = np.asarray(shift, float)
    A, B = o + [0.0, b], o + [L, b + L * np.tan(ALPHA)]
    P0, P1 = A + 0.3 * (B - A), A + 0.7 * (B - A)
    return [o, o + [L, 0.0], B, A], [P0, P1, P1 + T * N_UP, P0 + T * N_UP]


def block_problem(h: float = H_INC, shift=O_INC) -> Problem:
    base, block = block_corners(shift=shift)
    return Problem(h=h, bodies=[body_polygon(base), body_polygon(block)],
                   body_material=np.array([0, 0]), materials=[MaterialData(E, NU, GAMMA)],
                   dirichlet=[Dirichlet(segs(seg(0, base[0], base[1])), "xy")])


def test_block_on_incline_sticks():
    """phi = 40 > alpha = 30: every point sticks; the contact holds the block's weight exactly
    and its mean tangential offset is the mean shear stress over k_s."""
    problem = slab_problem()
    law = joint_law(E, H_INC, 0.0, 40.0, 0.0, 0.0)
    disc, r = contact(problem, law)
    assert r.iterations == 1
    assert r.counts() == {"open": 0, "stick": len(r.points), "slip": 0}
    np.testing.assert_allclose(r.points.normal, np.tile(N_UP, (len(r.points), 1)), atol=1e-9)
    length = 4.0
    assert np.sum(r.points.weight) == pytest.approx(length, rel=1e-9)
    weight = GAMMA * problem.bodies[1].area
    sigma, tau_b = tractions_on_b(r)
    w = r.points.weight
    force = np.sum(w[:, None] * (sigma[:, None] * r.points.normal
                                 + tau_b[:, None] * r.points.tangent), axis=0)
    np.testing.assert_allclose(force, [0.0, weight], atol=1e-8 * weight)   # the block's weight
    g_n, g_t = gaps(r)
    tau_mean = weight * np.sin(ALPHA) / length
    sigma_mean = weight * np.cos(ALPHA) / length
    assert wmean(g_t, r) == pytest.approx(tau_mean / law.k_s, rel=1e-8)       # 3.0e-6 m
    assert wmean(-g_n, r) == pytest.approx(sigma_mean / law.k_n, rel=1e-8)     # 2.1e-6 m
    assert np.all(g_t > 0)                                # the block creeps down the slope ...
    assert np.max(g_t) < 2.0 * tau_mean / law.k_s          # ... by an elastic offset only
    assert np.all(g_n < 0)
    assert np.all(np.abs(tau_b) <= law.tan_phi * sigma)
    # the block's weight pulls it down the slope: its points move down relative to the base
    pu = all_piece_u(disc, r)
    top = O_INC + 2.0 * S_UP + 0.3 * N_UP
    assert u_at(disc, pu, top) @ S_UP < 0
    check_history(r)


def test_block_on_incline_no_equilibrium():
    """phi = 20 < alpha = 30: the static problem has no solution; it says so, naming it."""
    problem = block_problem()
    with pytest.raises(ContactError, match="no static equilibrium") as info:
        contact(problem, joint_law(E, H_INC, 0.0, 20.0, 0.0, 0.0))
    assert "dynamic" in str(info.value)


@pytest.mark.parametrize("phi", [0.0, 10.0, 20.0, 25.0])
@pytest.mark.parametrize("geometry", ["block", "block-shifted", "slab"])
def test_incline_below_friction_angle_never_answers(geometry, phi):
    """Whatever the geometry and the grid, phi < alpha never gives a settled static answer: a
    settled state would hold the block with at most tan(phi) N < W sin(alpha) along the slope."""
    problem = {"block": lambda: block_problem(),
               "block-shifted": lambda: block_problem(h=0.25, shift=(0.1, 0.05)),
               "slab": lambda: slab_problem()}[geometry]()
    with pytest.raises(ContactError) as info:
        contact(problem, joint_law(E, problem.h, 0.0, phi, 0.0, 0.0))
    msg = str(info.value)
    assert "no static equilibrium" in msg or "did not settle" in msg


def test_slab_on_incline_reports_no_equilibrium():
    problem = slab_problem()
    with pytest.raises(ContactError, match="no static equilibrium"):
        contact(problem, joint_law(E, H_INC, 0.0, 20.0, 0.0, 0.0))


# ---------------------------------------------- 4. closed crack in compression and shear (12)

SIG, TAU = 1.0e5, 4.0e4           # sigma_xx = sigma_yy = -SIG, sigma_xy = TAU
W_SH, H_SH, A_SH = 8.0, 0.2, 1.0


def shear_problem(cracks=()) -> Problem:
    """A square under uniform sigma_xx = sigma_yy = -SIG, sigma_xy = TAU (exact tractions on
    its four sides), held by a short fixed segment at the middle of its base (no reaction)."""
    o = O_BOX - W_SH / 2
    c = [o, o + [W_SH, 0], o + [W_SH, W_SH], o + [0, W_SH]]
    fix = segs(seg(0, o + [W_SH / 2 - 0.25, 0], o + [W_SH / 2 + 0.25, 0]))
    return Problem(h=H_SH, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(E, NU, 0.0)], cracks=list(cracks),
                   dirichlet=[Dirichlet(fix, "xy")],
                   neumann=[Neumann(segs(seg(0, c[2], c[3])), traction=(TAU, -SIG)),
                            Neumann(segs(seg(0, c[0], c[1])), traction=(-TAU, SIG)),
                            Neumann(segs(seg(0, c[1], c[2])), traction=(-SIG, TAU)),
                            Neumann(segs(seg(0, c[3], c[0])), traction=(SIG, -TAU))])


HORIZONTAL = np.array([O_BOX - [A_SH, 0.0], O_BOX + [A_SH, 0.0]])


def capacity(phi: float, c: float) -> float:
    return c + SIG * np.tan(np.radians(phi))


SHEAR_CASES = [  # (phi, cohesion): c + mu sigma_n against tau = 40 kPa
    (30.0, 0.0),      # 57.7 kPa: sticks
    (20.0, 0.0),      # 36.4 kPa: slips
    (20.0, 5.0e3),    # 41.4 kPa: sticks
    (20.0, 3.0e3),    # 39.4 kPa: slips
]


@pytest.fixture(scope="module")
def sheared():
    out = {}
    for phi, c in SHEAR_CASES:
        law = joint_law(E, H_SH, 0.0, phi, c, 0.0)
        problem = shear_problem([CrackData(HORIZONTAL)])
        out[phi, c] = (problem,) + contact(problem, law)
    return out


@pytest.mark.parametrize("phi, cohesion", SHEAR_CASES)
def test_closed_crack_compression_and_shear(sheared, phi, cohesion):
    problem, disc, r = sheared[phi, cohesion]
    law = r.law
    cap = capacity(phi, cohesion)
    counts = r.counts()
    assert counts["open"] == 0
    g_n, g_t = gaps(r)
    assert np.all(g_n < 0)
    # b is the upper face: the jump, upper minus lower, along x
    upper_minus_lower = r.jump[:, 0] * np.sign(r.points.normal[:, 1])
    if cap > TAU:
        assert counts["stick"] == len(r.points)
        assert abs(wmean(g_t, r)) * law.k_s / TAU == pytest.approx(1.0, abs=0.1)
        assert wmean(-g_n, r) * law.k_n / SIG == pytest.approx(1.0, abs=0.1)
        assert np.max(np.abs(upper_minus_lower)) < 3 * TAU / law.k_s
    else:
        assert counts["slip"] == len(r.points)
        assert len(np.unique(r.slip_sign)) == 1
        assert np.all(upper_minus_lower > 0)             # the upper face slides along +x
        # sliding of a crack in an (8a wide) plate under the shear left over by the friction:
        # 4 (1 - nu^2) (tau - c - mu sigma_n) sqrt(a^2 - x^2) / E; measured 0.89 to 0.93
        x = r.points.xy[:, 0] - O_BOX[0]
        mid = np.abs(x) < 0.5 * A_SH
        expect = 4 * (1 - NU**2) * (TAU - cap) * np.sqrt(A_SH**2 - x[mid] ** 2) / E
        ratio = np.abs(upper_minus_lower[mid]) / expect
        assert np.all((ratio > 0.75) & (ratio < 1.15)), ratio
    assert r.iterations <= 4
    check_history(r)


def test_sliding_grows_with_the_shear_left_over(sheared):
    """Less friction capacity, more sliding: roughly in proportion to tau - c - mu sigma_n."""
    _, _, weak = sheared[20.0, 0.0]
    _, _, strong = sheared[20.0, 3.0e3]
    slide = [abs(wmean(gaps(r)[1], r)) for r in (weak, strong)]
    left = [TAU - capacity(20.0, 0.0), TAU - capacity(20.0, 3.0e3)]
    assert slide[0] > slide[1] > 0
    assert slide[0] / slide[1] == pytest.approx(left[0] / left[1], rel=0.15)


# ----------------------------------------------------- 5. the open-close iteration settles

def test_iteration_log_matches_history():
    calls = []
    problem = box_problem([CrackData(INCLINED)])
    _, r = contact(problem, joint_law(E, H_BOX, 0.0, PHI_STAR - 1.0, 0.0, 0.0),
                   log=lambda it, changed, counts: calls.append((it, changed, dict(counts))))
    assert r.iterations >= 2                      # all stick first, then the points slip
    assert calls == [(e["iteration"], e["changed"],
                      {k: e[k] for k in ("open", "stick", "slip")}) for e in r.history]
    assert r.history[0]["changed"] == len(r.points)
    check_history(r)


def test_incline_with_partial_slip_settles():
    """phi = 35 on the slab: the middle of the interface slips, the ends stick, the block
    holds (measured 5 iterations, 17 of 92 points slipping)."""
    problem = slab_problem()
    _, r = contact(problem, joint_law(E, H_INC, 0.0, 35.0, 0.0, 0.0))
    counts = r.counts()
    assert counts["slip"] > 0 and counts["stick"] > 0
    assert 2 <= r.iterations <= 10
    sigma, tau_b = tractions_on_b(r)
    weight = GAMMA * problem.bodies[1].area
    force = np.sum(r.points.weight[:, None] * (sigma[:, None] * r.points.normal
                                               + tau_b[:, None] * r.points.tangent), axis=0)
    np.testing.assert_allclose(force, [0.0, weight], atol=1e-8 * weight)
    g_n, g_t = gaps(r)
    slip = r.state == SLIP
    assert np.all(np.sign(g_t[slip]) == r.slip_sign[slip])
    stick = r.state == STICK
    assert np.all(np.abs(tau_b[stick]) <= r.law.tan_phi * sigma[stick] * (1 + 1e-12))
    check_history(r)


def test_iteration_limit_is_an_error():
    """Too few iterations for a problem that needs several: a ContactError that says so."""
    problem = slab_problem()
    with pytest.raises(ContactError, match="did not settle in 2 iterations"):
        contact(problem, joint_law(E, H_INC, 0.0, 35.0, 0.0, 0.0), max_iterations=2)


# ------------------------------------------------------------------ 6. extreme penalties

FACTORS = [1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3, 1e4]     # k_n = factor * E / h


@pytest.mark.parametrize("factor", FACTORS)
def test_patch_extreme_penalty(factor):
    """The patch is exact for any k_n: penetration p/k_n, uniform stress; the linear solve
    stays accurate (measured relative residual 2e-13 at 1e-2 E/h, 1e-11 at 1e4 E/h)."""
    problem = patch_problem()
    law = joint_law(E, H_PATCH, factor * E / H_PATCH, 30.0, 0.0, 0.0)
    disc, r = contact(problem, law)
    assert r.iterations == 1 and r.counts()["stick"] == len(r.points)
    g_n, _ = gaps(r)
    np.testing.assert_allclose(g_n, -P_PATCH / law.k_n, rtol=1e-4)
    s = stresses(problem, disc, all_piece_u(disc, r))
    assert np.all(np.isfinite(s))
    np.testing.assert_allclose(s, np.tile([-LATERAL * P_PATCH, -P_PATCH, 0.0], (len(s), 1)),
                               atol=1e-5 * P_PATCH)
    assert r.solution.residual < 1e-9


@pytest.fixture(scope="module")
def crack_penalty_sweep():
    out = {}
    problem = box_problem([CrackData(INCLINED)])
    disc = discretize(problem)
    for phi in (30.0, 10.0):
        for f in FACTORS:
            law = joint_law(E, H_BOX, f * E / H_BOX, phi, 0.0, 0.0)
            try:
                out[phi, f] = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
            except ContactError as err:
                out[phi, f] = err
    return problem, disc, out


@pytest.mark.parametrize("phi", [30.0, 10.0])
def test_closed_crack_extreme_penalties(crack_penalty_sweep, phi):
    """Finite answers from 1e-2 to 1e4 E/h; penetration ~ 1/k_n; stiffer springs, smaller
    stress error (measured beyond 3 h of the tips: 7.4e-2 at 1 E/h, 6.0e-3 at 100, 3.1e-4 at
    1e4 with phi = 30); the iteration settles in a few steps (measured <= 3; sliding, phi =
    10, on springs of 1e3 and 1e4 E/h: 4 and 6)."""
    problem, disc, out = crack_penalty_sweep
    far = far_from_tips(disc, INCLINED, 3 * H_BOX)
    exact = np.array([SIGMA_BOX[0, 0], SIGMA_BOX[1, 1], 0.0])
    offsets, errors = {}, {}
    for f in FACTORS:
        r = out[phi, f]
        if isinstance(r, ContactError):   # allowed, with a message that says what happened
            assert "did not settle" in str(r) or "no static equilibrium" in str(r)
            continue
        sliding_stiff = phi == 10.0 and f >= 1e3
        assert r.iterations <= (6 if sliding_stiff else 5)
        check_history(r)
        assert r.solution.residual < 1e-9
        s = stresses(problem, disc, all_piece_u(disc, r))
        g_n, g_t = gaps(r)
        assert np.all(np.isfinite(s)) and np.all(np.isfinite(r.jump))
        # sliding on springs of 1e3, 1e4 E/h some points read open (8, 15 of 44, in pairs
        # along the crack: the faces' mismatch across the cut triangles as they slide)
        assert r.counts()["open"] <= (0.35 if sliding_stiff else 0.1) * len(r.points)
        offsets[f] = -wmean(g_n, r) * r.law.k_n / SN_30
        errors[f] = np.max(np.abs(s[far] - exact)) / P_BOX
    assert set(offsets) == set(FACTORS)                 # measured: every penalty settles
    for f in FACTORS:
        if phi == 10.0 and f == 1e4:    # sliding on the stiffest springs the faces part
            assert offsets[f] < 0.0, (f, offsets[f])            # (mean gap open; measured -8.9)
        elif phi == 10.0 and f == 1e3:  # sliding, 8 points open: less on the whole (0.43)
            assert 0.3 < offsets[f] < 1.05, (f, offsets[f])
        elif f >= 10:   # stiff springs: the penetration is sigma_n / k_n (0.91 to 0.97 of it)
            assert 0.85 < offsets[f] < 1.05, (f, offsets[f])
        else:         # soft springs: the faces close less than the rigid estimate
            assert 0.0 < offsets[f] < 1.0, (f, offsets[f])
    if phi == 30.0:
        assert errors[1e4] < 1e-3 and errors[100.0] < 1e-2
        big = [f for f in FACTORS if f >= 1.0]
        assert all(errors[a] > errors[b] for a, b in zip(big, big[1:]))


# -------------------------------------------------------------------------- the command line

def _xy(p) -> str:
    return f"[{float(p[0])!r}, {float(p[1])!r}]"


def test_cli_incline_without_equilibrium(tmp_path):
    """phi = 20 below the incline's 30 degrees with the dynamic stage off: exit 1, saying so."""
    (tmp_path / "incline.toml").write_text(
        builders.incline_scene(20.0, 'static = true\ndynamic = "off"'))
    res = run_cli(["incline.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 1, res.stderr
    assert "no static equilibrium" in res.stderr
    assert "Traceback" not in res.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "no static equilibrium" in summary["error"]


JOINT_SCENE = f"""
[scene]
name = "joint"
gravity = 0.0
[mesh]
size = 0.2
origin = [0.0123, 0.0345]
[material]
young = 1.0e7
poisson = 0.3
[domain]
boundary = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
[[cracks]]
points = [{_xy(np.array([2.0, 2.0]) - T30)}, {_xy(np.array([2.0, 2.0]) + T30)}]
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[loads]]
side = "top"
pressure = 1.0e5
[joints]
friction_angle = 30.0
"""

def read_cell_data(path: Path) -> dict[str, np.ndarray]:
    """The cell data arrays of a .vtu of line segments, read with meshio."""
    import meshio
    mesh = meshio.read(path)
    return {name: np.concatenate([np.asarray(b).ravel() for b in blocks])
            for name, blocks in mesh.cell_data.items()}


def test_cli_closed_joint_outputs(tmp_path):
    """The compressed inclined joint through the command line: summary counts, and the crack
    series with one cell per contact point, all stick, sigma_n = -k_n g_n ~ sigma_n on the plane."""
    (tmp_path / "joint.toml").write_text(JOINT_SCENE)
    res = run_cli(["joint.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "completed"
    c = summary["contact"]
    assert c["iterations"] == 1 and c["open"] == 0 and c["slip"] == 0 and c["stick"] > 20
    pvd = ET.parse(tmp_path / "out" / "joint_cracks.pvd").getroot()
    files = [d.get("file") for d in pvd.iter("DataSet")]
    assert len(files) == 1
    data = read_cell_data(tmp_path / "out" / files[0])
    assert len(data["state"]) == c["stick"]
    assert np.all(data["state"] == 1)
    np.testing.assert_array_equal(data["water_pressure"], 0.0)
    k_n = 100.0 * E / 0.2
    np.testing.assert_allclose(data["sigma_n"], -k_n * data["gap_normal"], rtol=1e-12)
    assert np.mean(data["sigma_n"]) == pytest.approx(SN_30, rel=0.1)
    assert np.all(np.abs(data["tau"]) <= np.tan(np.radians(30.0)) * data["sigma_n"])


# ------------------------------------------------------------------------ output of the faces

def test_face_output_shear_sign_is_continuous():
    from pmm.snapshot import crack_faces

    problem = box_problem([CrackData(INCLINED)])
    phi = PHI_STAR - 0.1     # measured: 2 points stick, 42 slip, g_t > 0 at all of them
    _, r = contact(problem, joint_law(E, H_BOX, 0.0, phi, 0.0, 0.0))
    data = crack_faces(problem, r, 0).cell_data
    _, g_t = gaps(r)
    closed = data["state"] != 0
    assert np.all(data["tau"][closed] * g_t[closed] > 0)


FRICTIONLESS_BLOCK = """
[scene]
name = "two"
[mesh]
size = 0.25
[materials.rock]
young = 1e7
poisson = 0.3
unit_weight = 2e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[0.01, 0.02], [4.01, 0.02], [4.01, 1.02], [0.01, 1.02]]
[[bodies]]
name = "block"
material = "rock"
boundary = [[1.01, 1.02], [3.01, 1.02], [3.01, 2.02], [1.01, 2.02]]
[[supports]]
body = "base"
[[supports]]
segment = [[1.01, 1.02], [1.01, 2.02]]
fix = "x"
"""


def test_frictionless_block_on_a_base_settles_slipping(tmp_path):
    """No friction, no cohesion: every interface point slips (closing points must not stick
    first, or a corner point flips between stick and open forever); the block sits on the base
    with its weight carried by the contact, and the interface is in the faces' output."""
    scene = tmp_path / "two.toml"
    scene.write_text(FRICTIONLESS_BLOCK)
    r = run_cli([str(scene), "--out", str(tmp_path / "o"), "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    c = summary["contact"]
    assert c["slip"] > 0 and c["stick"] == 0 and c["iterations"] <= 5
    vtu = (tmp_path / "o" / "two_cracks" / "two_cracks_000000.vtu").read_bytes()
    assert f'NumberOfCells="{c["open"] + c["slip"]}"'.encode() in vtu
