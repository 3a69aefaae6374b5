"""The crack-tip criterion under gravity, water and closed faces (BENCHMARKS 12, 19, 20).

The interaction integral carries the body force and every face traction (pressure, water and
the springs of the converged contact state) and gives the T-stress with the point-force
auxiliary field; sampled stress adds the regular stress fitted around the tip to the singular
field of K_I and K_II.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pmm.contact.iteration import solve_with_contact
from pmm.contact.law import joint_law
from pmm.discretize import discretize
from pmm.fem.elasticity import elastic_matrix
from pmm.fracture.sif import interaction_integrals, point_force_fields
from pmm.fracture.tips import evaluate_tip, find_tips
from pmm.problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon
from pmm.solvers.options import apply_solver_options
from pmm.solvers.static import solve_static
from pmm.verify import builders

PETSc = pytest.importorskip("petsc4py.PETSc")
apply_solver_options({})

E, NU, GAMMA_W = 1.0e7, 0.3, 9810.0
K0_LATERAL = NU / (1 - NU)


def seg(p, q) -> list[float]:
    return [0.0, 0.0, float(p[0]), float(p[1]), float(q[0]), float(q[1])]


def all_u(disc, sol) -> np.ndarray:
    return sol.all_piece_u(disc.covers.piece_covers)


def integrals(problem, disc, u, tip, direction, radius, contact=None):
    return interaction_integrals(problem, disc, np.arange(len(disc.pieces)), u, tip, direction,
                                 radius, contact)


# -- the point-force field --------------------------------------------------------------------

def test_point_force_field_is_an_elastic_field_free_on_the_faces():
    mu, kappa = E / (2 * (1 + NU)), 3 - 4 * NU
    D = elastic_matrix(E, NU, "strain")
    x = np.random.default_rng(3).uniform(-1, 1, (30, 2))
    u, g, s = point_force_fields(x, mu, kappa)
    div = np.zeros((len(x), 2))
    for j in range(2):
        dx = np.zeros(2)
        dx[j] = 1e-6
        plus, minus = point_force_fields(x + dx, mu, kappa), point_force_fields(x - dx, mu, kappa)
        assert np.abs((plus[0] - minus[0]) / 2e-6 - g[:, :, j]).max() < 1e-7 * np.abs(g).max()
        div += ((plus[2] - minus[2]) / 2e-6)[:, :, j]
    assert np.abs(div).max() < 1e-6 * np.abs(s).max()                  # equilibrium
    eps = np.stack([g[:, 0, 0], g[:, 1, 1], g[:, 0, 1] + g[:, 1, 0]], -1)
    assert np.allclose(eps @ D.T, np.stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1]], -1))
    faces = np.array([[-0.7, 0.0], [-0.2, 0.0]])
    for th in (np.pi, -np.pi):
        sf = point_force_fields(faces, mu, kappa, np.full(2, th))[2]
        assert np.abs(sf[:, :, 1]).max() < 1e-12                       # traction free
    # the tractions on a circle balance a unit force along x1
    th = np.linspace(-np.pi, np.pi, 4001)[:-1] + np.pi / 4000
    circle = 0.3 * np.stack([np.cos(th), np.sin(th)], 1)
    t = np.einsum("mij,mj->mi", point_force_fields(circle, mu, kappa)[2], circle / 0.3)
    assert np.sum(t, axis=0) * 0.3 * (2 * np.pi / len(th)) == pytest.approx([-1.0, 0.0], abs=1e-9)


def solve(problem: Problem):
    disc = discretize(problem)
    return disc, all_u(disc, solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True))


# -- gravity and water in a vertical edge crack (BENCHMARKS 19) --------------------------------

def confined_block(gamma: float, h: float, half: float, depth: float, a: float = 1.0):
    """Rollers on both sides, base fixed, gravity gamma, water to the top in a vertical edge
    crack of depth a from the top, in the middle (builders.hydro_edge_crack with this file's
    nu and no tensile strength); the problem and its crack."""
    problem = builders.hydro_edge_crack(h, a, B=2 * half, H=depth, gamma=gamma, nu=NU)
    problem = replace(problem, materials=[replace(m, tensile_strength=None)
                                          for m in problem.materials])
    return problem, problem.cracks[0].points


def tada_linear(load_at_tip: float, a: float = 1.0) -> float:
    """K_I of an edge crack in a half-space under a face load rising linearly to the tip."""
    return 0.683 * load_at_tip * np.sqrt(np.pi * a)


def test_gravity_and_water_open_crack():
    """gamma_w > K0 gamma: the crack opens. K_I = 0.683 (gamma_w - K0 gamma) a sqrt(pi a).

    The rollers make the block a row of cracks 2 half apart on a fixed base: measured 0.887
    (half 3 m, depth 4 m), 0.960 (6, 8), 0.975 (10, 12) of the half-space value at h = a/20.
    Here 20 m x 12 m at h = a/15 (0.972; a/40 takes 300k pieces). The gravity part is checked on
    its own by superposition against the water-only run (measured to 0.05 %)."""
    h, half, depth = 1.0 / 15, 10.0, 12.0
    gamma = 1.0e4
    K = {}
    disc = None
    for g in (0.0, gamma):
        problem, crack = confined_block(g, h, half, depth)
        disc = discretize(problem) if disc is None else disc    # gravity leaves the pieces alone
        u = all_u(disc, solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True))
        K[g] = integrals(problem, disc, u, crack[1], (0.0, -1.0), 4 * h)
        assert abs(K[g].K_II) < 0.005 * K[g].K_I
    net = GAMMA_W - K0_LATERAL * gamma
    assert K[gamma].K_I == pytest.approx(tada_linear(net), rel=0.03)
    assert K[gamma].K_I / K[0.0].K_I == pytest.approx(net / GAMMA_W, rel=0.005)
    assert np.any(K[gamma].I_body != 0.0)


def test_gravity_and_water_closed_crack():
    """K0 gamma > gamma_w: the faces close and K_I = 0. Measured |K_I| = 3.2 % of the water-only
    value with the contact springs in the face term (20 % without), at h = a/10; T is the
    vertical stress -gamma a at the tip (measured -29.3 kPa against -30)."""
    h, half, depth, gamma = 0.1, 10.0, 12.0, 3.0e4
    problem, crack = confined_block(gamma, h, half, depth)
    disc = discretize(problem)
    result = solve_with_contact(problem, disc, PETSc.COMM_SELF, joint_law(E, h, 0.0, 30.0, 0.0, 0.0), 30)
    assert result.counts()["open"] <= 2
    u = all_u(disc, result.solution)
    with_springs = integrals(problem, disc, u, crack[1], (0.0, -1.0), 4 * h, result)
    without = integrals(problem, disc, u, crack[1], (0.0, -1.0), 4 * h)
    water_only = tada_linear(GAMMA_W)
    assert abs(with_springs.K_I) < 0.05 * water_only
    assert abs(without.K_I) > 0.05 * water_only             # the springs' term carries weight
    assert with_springs.T == pytest.approx(-gamma * 1.0, rel=0.05)
    (tip,) = find_tips(problem)
    st = evaluate_tip(problem, disc, u, tip, "interaction_integral", 0.1, result)
    assert st.closed and not st.grows


# -- a closed inclined crack under biaxial compression (BENCHMARKS 12) ------------------------

A_CL, P_CL, W_CL, H_CL = 0.5, 1.0e5, 4.0, 0.025
BETA_CL = np.radians(30.0)
T_CL = np.array([np.cos(BETA_CL), np.sin(BETA_CL)])
N_CL = np.array([-T_CL[1], T_CL[0]])
S_CL = np.array([[-K0_LATERAL * P_CL, 0.0], [0.0, -P_CL]])
SIGMA_N = float(-(N_CL @ S_CL @ N_CL))          # 85.7 kPa
TAU = float(abs(T_CL @ S_CL @ N_CL))            # 24.7 kPa


@pytest.fixture(scope="module")
def compressed_block():
    o = np.array([0.0123, 0.0345])
    c = [o, o + [W_CL, 0], o + [W_CL, W_CL], o + [0, W_CL]]
    centre = o + W_CL / 2
    crack = np.array([centre - A_CL * T_CL, centre + A_CL * T_CL])
    problem = Problem(h=H_CL, bodies=[body_polygon(c)], body_material=np.array([0]),
                      materials=[MaterialData(E, NU, 0.0, tensile_strength=9.0e3)],
                      cracks=[CrackData(crack)],
                      dirichlet=[Dirichlet(np.array([seg(c[0], c[1])]), "y"),
                                 Dirichlet(np.array([seg(c[3], c[0]), seg(c[1], c[2])]), "x")],
                      neumann=[Neumann(np.array([seg(c[2], c[3])]), pressure=P_CL)])
    return problem, crack, discretize(problem)


@pytest.mark.parametrize("phi", [10.0, 40.0], ids=["slipping", "sticking"])
def test_closed_inclined_crack_with_friction(compressed_block, phi):
    """Slipping (phi = 10 < 16.1 deg): |K_II| = (tau - sigma_n tan phi) sqrt(pi a), measured
    0.98-0.99 of it; sticking: measured |K_II| < 0.5 % of tau sqrt(pi a); |K_I| below 3.3 % of
    tau sqrt(pi a) (h = a/20; at a/10 the slipping K_I reaches 17 %)."""
    problem, crack, disc = compressed_block
    result = solve_with_contact(problem, disc, PETSc.COMM_SELF,
                                joint_law(E, H_CL, 0.0, phi, 0.0, 0.0), 30)
    u = all_u(disc, result.solution)
    K_tau = TAU * np.sqrt(np.pi * A_CL)
    slips = phi < np.degrees(np.arctan(TAU / SIGMA_N))
    assert result.counts()["slip" if slips else "stick"] >= 0.95 * len(result.points)
    for tip, d in ((crack[1], T_CL), (crack[0], -T_CL)):
        r = integrals(problem, disc, u, tip, d, 4 * H_CL, result)
        assert abs(r.K_I) < 0.05 * K_tau
        if slips:
            expected = (TAU - SIGMA_N * np.tan(np.radians(phi))) * np.sqrt(np.pi * A_CL)
            assert abs(r.K_II) == pytest.approx(expected, rel=0.10)
        else:
            assert abs(r.K_II) < 0.10 * K_tau
    # closed tips: they grow only by shear, and only when K_II after friction reaches K_IC
    for tip in find_tips(problem):
        st = evaluate_tip(problem, disc, u, tip, "interaction_integral", 0.05, result)
        assert st.closed
        assert st.K_I < 0.05 * K_tau
        if slips:
            assert abs(np.degrees(st.kink)) == pytest.approx(70.5, abs=3.0)
        # K_IC = 9 kPa sqrt(2 pi 0.05) = 5.0 kPa m^0.5: the slipping tips' K_II (11.8) reaches
        # it in shear, the sticking ones' (below 0.2) do not
        assert st.grows == slips


@pytest.mark.parametrize("friction, grows", [("40.0", False), ("10.0", True)])
def test_cli_says_the_tip_is_closed_and_grows_in_shear(tmp_path, friction, grows):
    """The compressed inclined crack of the test above through the command line (h = a/5):
    the log and the summary say the tips are closed; sticking faces hold (no event), slipping
    faces let the tips kink in shear (about 70 degrees from the crack)."""
    import json

    from runner import closed_crack_scene, run_cli

    scene = tmp_path / "closed.toml"
    scene.write_text(closed_crack_scene(float(friction)))
    r = run_cli([str(scene), "--out", str(tmp_path / "out")], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "(closed: the faces touch)" in r.stdout + r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    events = summary["events"]
    assert bool(events) == grows
    if grows:
        assert events[0]["closed"] is True
        crack_deg = 30.0 if events[0]["from"][0] > 2 else -150.0
        turn = (events[0]["angle_deg"] - crack_deg + 180) % 360 - 180
        assert abs(turn) == pytest.approx(70.5, abs=8.0)
    else:
        assert all(t["closed"] and not t["grows"] for t in summary["tips"])
