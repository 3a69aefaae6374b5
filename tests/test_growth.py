"""Crack tips and growth: SIFs of an edge crack, kink angles of inclined cracks, growth through
the command line (events, tips, series), separation, no growth, and the same run on two ranks.

BENCHMARKS 7: an edge crack in a strip (W = 1, height 2 W, ends free: uniform tension on both
ends). The strip is symmetric about the crack line, and so is its solution: x is held at the
middle of both ends and y on a short stretch of the right edge at the crack line, which removes
the rigid motions and leaves the symmetric field alone (changing these supports moves K_I by
less than 0.1 %). The strip is pmm.verify.builders.edge_crack. K_I from the interaction
integral converges from below, roughly with h: with h = 0.005 (a/h = 60 and 100) it is 0.9 %
(a/W = 0.3) and 1.4 % (a/W = 0.5) below the Brown-Srawley F (0.4 % and 1.3 % below Tada's), on
the builders' grid origin; moving the tip within its triangle spreads this by about +-0.7 %
(with the grid at the origin: 1.4 % and 2.0 %). With the grid at the origin, at h = 0.01 it is
2.5 % and 3.6 % low, at h = 0.02 4.5 % and 6.2 %.

BENCHMARKS 8: the sampled-stress kink of an inclined centre crack (a = 1 in a 10 x 10 plate,
h = 0.1, r0 = 0.1 a = h) against the generalized MTS angle with T = -s cos(2 beta) at the same
r0. The tangential stress is flat near its maximum (5 degrees cost about 0.5 % of sigma_tt), so
the angle is sensitive: measured sampled - GMTS = -0.3 (beta = 30), +5.1 (45), +3.3 (60) degrees,
between -6.3 and +5.1 over h = 0.05-0.1 and two crack positions; bound 8 degrees. Against the
maximum of sigma_tt at r0 of the exact infinite-plate field (Westergaard), which keeps the
higher-order terms that the GMTS leaves out, the differences are +0.8, +1.2 and -2.5 degrees
(GMTS itself is 1.1, 3.9 and 5.9 degrees off that field at r0 = 0.1 a); bound 5 degrees.
"""

from __future__ import annotations

import json
import re
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import petsc4py

if "petsc4py.PETSc" not in sys.modules:
    petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.fracture import kink_angle, max_sigma_theta, stress_intensity  # noqa: E402
from pmm.fracture.tips import evaluate_tips, find_tips  # noqa: E402
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,  # noqa: E402
                         body_polygon)
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402
from pmm.verify import builders  # noqa: E402
from pmm.verify.exact import westergaard_stress  # noqa: E402
from runner import ROOT, run_cli  # noqa: E402

apply_solver_options({})



def _solve_all(problem: Problem):
    """Discretization and the cover values (npieces, 6) of every piece, on one rank."""
    disc = discretize(problem)
    sol = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    return disc, sol.all_piece_u(disc.covers.piece_covers)


def run_scene(tmp_path: Path, text: str, name: str, ranks: int = 1,
              status: int = 0) -> tuple[dict, Path, str]:
    """Write and run a scene; (summary, output directory, stdout + stderr). Asserts the exit
    status (0 unless told)."""
    scene = tmp_path / f"{name}.toml"
    scene.write_text(text)
    out = tmp_path / f"out_{name}"
    r = run_cli([str(scene), "--out", str(out)], tmp_path, ranks=ranks)
    assert r.returncode == status, r.stderr
    return json.loads((out / "summary.json").read_text()), out, r.stdout + r.stderr


def pvd_steps(path: Path) -> list[float]:
    return [float(d.get("timestep")) for d in ET.parse(path).getroot().findall(".//DataSet")]


# -- 1. edge crack in a strip: K_I by the interaction integral (BENCHMARKS 7) ------------------

def f_brown_srawley(r: float) -> float:
    return 1.122 - 0.231 * r + 10.55 * r**2 - 21.71 * r**3 + 30.382 * r**4


def f_tada(r: float) -> float:
    x = np.pi * r / 2
    return (np.sqrt(2 / (np.pi * r) * np.tan(x)) * (0.752 + 2.02 * r + 0.37 * (1 - np.sin(x))**3)
            / np.cos(x))


@pytest.mark.parametrize("ratio", [0.3, 0.5])
def test_edge_crack_in_a_strip(ratio):
    W, s, h = 1.0, 1.0e4, 0.005
    a = ratio * W
    problem = builders.edge_crack(h, ratio, W, s=s)
    disc, u = _solve_all(problem)
    tips = find_tips(problem)
    assert len(tips) == 1 and np.allclose(tips[0].point, [a, 0.0037])   # the mouth is no tip
    (state,) = evaluate_tips(problem, disc, u, "interaction_integral", None, [a])
    K_ref = s * np.sqrt(np.pi * a) * f_brown_srawley(ratio)
    err = state.K_I / K_ref - 1.0
    err_tada = state.K_I / (s * np.sqrt(np.pi * a) * f_tada(ratio)) - 1.0
    print(f"edge crack a/W = {ratio}: K_I error {100 * err:+.2f} % (Brown-Srawley), "
          f"{100 * err_tada:+.2f} % (Tada), K_II/K_I = {state.K_II / state.K_I:+.4f}")
    assert abs(err) < 0.03
    assert abs(err_tada) < 0.03
    assert abs(state.K_II) < 0.01 * state.K_I              # mode I by symmetry
    assert abs(state.kink) < np.radians(1.0)
    # a larger domain gives the same K_I
    k1, _ = stress_intensity(problem, disc, np.arange(len(disc.pieces)), u, tips[0].point,
                             tips[0].direction, 10 * h)
    assert k1 == pytest.approx(state.K_I, rel=0.01)


# -- 2. sampled-stress kink vs the generalized MTS (BENCHMARKS 8) --------------------------------

def exact_sampled_max(beta: float, a: float, s: float, r0: float) -> tuple[float, float]:
    """Direction (radians, from the crack direction) and value of the largest sigma_tt at r0
    from the tip of the exact infinite-plate field."""
    s11, s22, s12 = s * np.sin(beta)**2, s * np.cos(beta)**2, s * np.sin(beta) * np.cos(beta)
    th = np.linspace(-np.pi + 1e-3, np.pi - 1e-3, 100001)
    sxx, syy, sxy = westergaard_stress(a + r0 * np.exp(1j * th), a, s11, s22, s12).T
    stt = sxx * np.sin(th)**2 + syy * np.cos(th)**2 - 2 * sxy * np.sin(th) * np.cos(th)
    k = int(np.argmax(stt))
    return float(th[k]), float(stt[k])


def exact_sampled_kink(beta: float, a: float, s: float, r0: float) -> float:
    """Direction of the largest sigma_tt at r0 of the exact field (see exact_sampled_max)."""
    return exact_sampled_max(beta, a, s, r0)[0]


def test_westergaard_field_has_the_closed_form_intensities():
    """The reference field itself: K from sigma near the tip, and MTS/GMTS limits."""
    a, s, beta = 1.0, 1.0, np.radians(30.0)
    s11, s22, s12 = s * np.sin(beta)**2, s * np.cos(beta)**2, s * np.sin(beta) * np.cos(beta)
    r = 1e-6
    sxx, syy, sxy = westergaard_stress(np.array([a + r + 0j]), a, s11, s22, s12).T
    assert syy[0] * np.sqrt(2 * np.pi * r) == pytest.approx(s * np.sqrt(np.pi * a) * np.cos(beta)**2,
                                                            rel=1e-4)
    assert sxy[0] * np.sqrt(2 * np.pi * r) == pytest.approx(
        s * np.sqrt(np.pi * a) * np.sin(beta) * np.cos(beta), rel=1e-4)
    # close to the tip the direction of the largest sigma_tt is the generalized MTS angle
    # (the terms it leaves out vanish with r0), and at r0 -> 0 the MTS angle
    K0 = s * np.sqrt(np.pi * a)
    KI, KII, T = K0 * np.cos(beta)**2, K0 * np.sin(beta) * np.cos(beta), -s * np.cos(2 * beta)
    for r0 in (1e-3, 1e-4):
        assert np.degrees(exact_sampled_kink(beta, a, s, r0)) == pytest.approx(
            np.degrees(max_sigma_theta(KI, KII, T, r0)[0]), abs=0.02)
    assert np.degrees(exact_sampled_kink(beta, a, s, 1e-8)) == pytest.approx(
        np.degrees(kink_angle(KI, KII)), abs=0.01)


def inclined_plate(beta: float, h: float, a: float = 1.0, s: float = 1.0e5, half: float = 5.0,
                   strength: float = 1.0e3) -> Problem:
    t = np.array([np.cos(beta), np.sin(beta)])
    L = half
    body = body_polygon([(-L, -L), (L, -L), (L, L), (-L, L)])
    supports = [Dirichlet(np.array([[0, 0, -0.2, -L, 0.2, -L]]), "xy"),
                Dirichlet(np.array([[0, 0, 0.2, L, -0.2, L]]), "x")]
    loads = [Neumann(np.array([[0, 0, L, L, -L, L]]), traction=(0.0, s)),
             Neumann(np.array([[0, 0, -L, -L, L, -L]]), traction=(0.0, -s))]
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1.0e7, 0.3, tensile_strength=strength)],
                   cracks=[CrackData(np.array([-a * t, a * t]))], dirichlet=supports,
                   neumann=loads)


KINK_BOUND_EXACT_DEG = 5.0     # measured at most 2.5
SIGMA_BOUND_EXACT = 0.08       # sampled sigma_theta_max against the exact field at h = r0 = a/10


@pytest.mark.parametrize("beta_deg", [30.0, 45.0, 60.0])
def test_sampled_kink_against_generalized_mts(beta_deg):
    a, s, h = 1.0, 1.0e5, 0.1
    beta = np.radians(beta_deg)
    problem = inclined_plate(beta, h, a, s)
    disc, u = _solve_all(problem)
    states = evaluate_tips(problem, disc, u, "sampled_stress", None, [2 * a])
    assert len(states) == 2
    # the default r0 is 0.1 x half the length: sampled there (the singular field plus the
    # regular stress fitted farther out)
    r0 = 0.1 * a
    K0 = s * np.sqrt(np.pi * a)
    KI, KII, T = K0 * np.cos(beta)**2, K0 * np.sin(beta) * np.cos(beta), -s * np.cos(2 * beta)
    th_gmts, s_gmts = max_sigma_theta(KI, KII, T, r0)
    th_mts = float(kink_angle(KI, KII))
    th_exact, s_exact = exact_sampled_max(beta, a, s, r0)
    for st in states:
        assert st.grows
        d_gmts = np.degrees(st.kink - th_gmts)
        d_exact = np.degrees(st.kink - th_exact)
        print(f"beta = {beta_deg}: sampled kink {np.degrees(st.kink):.2f}, GMTS "
              f"{np.degrees(th_gmts):.2f} (diff {d_gmts:+.2f}), MTS {np.degrees(th_mts):.2f}, "
              f"exact field {np.degrees(th_exact):.2f} (diff {d_exact:+.2f}); sigma_theta_max "
              f"{st.sigma_theta_max:.4g} vs GMTS {s_gmts:.4g}, exact field {s_exact:.4g}")
        # at r0/a = 0.1 the two-term generalized MTS is itself several degrees off the exact
        # field, so the sampled kink is held to the exact field, and to GMTS within that gap
        assert abs(d_exact) <= KINK_BOUND_EXACT_DEG
        assert abs(d_gmts) <= KINK_BOUND_EXACT_DEG + abs(np.degrees(th_exact - th_gmts))
        assert st.sigma_theta_max == pytest.approx(s_exact, rel=SIGMA_BOUND_EXACT)
        # the T-stress moves the angle the way the generalized criterion says
        if T < -1e-6 * s:
            assert abs(st.kink) < abs(th_mts) - np.radians(5.0)
        elif T > 1e-6 * s:
            assert abs(st.kink) >= abs(th_mts) - np.radians(1.0)
    # the two tips are point-symmetric: the same kink in their own frames (the largest sample
    # refined between the 1-degree samples: within the grid's asymmetry, 1e-5 rad here)
    assert states[0].kink == pytest.approx(states[1].kink, abs=1e-4)


# -- the sampled stress behind the tip ----------------------------------------------------------

def edge_crack_pulled(a: float, h: float = 0.1) -> Problem:
    """Strip [0, 2] x [0, 4], base fixed, top pulled up, edge crack of depth a at y = 2.03."""
    body = body_polygon([(0, 0), (2, 0), (2, 4), (0, 4)])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1.0e7, 0.3, tensile_strength=1.0e3)],
                   cracks=[CrackData(np.array([[0.0, 2.03], [a, 2.03]]))],
                   dirichlet=[Dirichlet(np.array([[0, 0, 0, 0, 2, 0]]), "xy")],
                   neumann=[Neumann(np.array([[0, 0, 2, 4, 0, 4]]), traction=(0.0, 1.0e5))])


@pytest.mark.parametrize("a, r0", [(0.5, 0.2), (0.5, 0.15), (1.3, 0.2)])
def test_sampled_kink_of_an_edge_crack_in_mode_one(a, r0):
    """With r0 well above h the sampled stress finds the straight-ahead direction."""
    problem = edge_crack_pulled(a)
    disc, u = _solve_all(problem)
    (ii,) = evaluate_tips(problem, disc, u, "interaction_integral", r0, [a])
    (ss,) = evaluate_tips(problem, disc, u, "sampled_stress", r0, [a])
    assert abs(ii.K_II) < 0.02 * ii.K_I and abs(ii.kink) < np.radians(2.0)
    assert abs(np.degrees(ss.kink)) <= 5.0


@pytest.mark.parametrize("a, r0", [(0.5, None), (0.5, 0.05), (1.0, 0.1)])
def test_sampled_kink_of_a_mode_one_crack_does_not_point_backwards(a, r0):
    """h = 0.1; r0 = None is the default 0.1 x half the length = 0.025. Sampling behind +-90
    degrees, or closer than the tip triangle, once found +170 degrees here (the smoothed sigma_yy
    next to the free face keeps the stress from ahead of the tip) and the crack grew back along
    its own face; the sampling window and radius now keep it ahead."""
    problem = edge_crack_pulled(a)
    disc, u = _solve_all(problem)
    (ii,) = evaluate_tips(problem, disc, u, "interaction_integral", r0, [a])
    assert abs(ii.K_II) < 0.01 * ii.K_I                      # mode I: kink about 0
    (ss,) = evaluate_tips(problem, disc, u, "sampled_stress", r0, [a])
    assert abs(np.degrees(ss.kink)) < 30.0                   # once +170 degrees


# -- 3. growth through the command line ---------------------------------------------------------

INCLINED = """
[scene]
name = "incl"
gravity = 0.0
[mesh]
size = 0.1
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = STRENGTH
[domain]
boundary = [[-5, -5], [5, -5], [5, 5], [-5, 5]]
[[cracks]]
points = [[-0.7071, -0.7071], [0.7071, 0.7071]]
[[supports]]
segment = [[-0.2, -5], [0.2, -5]]
fix = "xy"
[[supports]]
segment = [[-0.2, 5], [0.2, 5]]
fix = "x"
[[loads]]
side = "top"
traction = [0.0, 1.0e5]
[[loads]]
side = "bottom"
traction = [0.0, -1.0e5]
[fracture]
method = "METHOD"
growth_length = 0.3
max_events = MAXEV
"""


def inclined_scene(method: str, max_events: int = 8, strength: str = "1.0e3",
                   size: str = "0.1") -> str:
    return (INCLINED.replace("METHOD", method).replace("MAXEV", str(max_events))
            .replace("STRENGTH", strength).replace("size = 0.1", f"size = {size}"))


def off_perpendicular_deg(angle_deg: float) -> float:
    """How far a direction is from the x axis (perpendicular to the load along y), degrees."""
    a = abs(angle_deg) % 180.0
    return min(a, 180.0 - a)


def replay_events(initial: list, events: list) -> list[np.ndarray]:
    """The crack points after the events, each event's 'from' matched to an end of its crack."""
    cracks = [np.asarray(c, float) for c in initial]
    for ev in events:
        pts = cracks[ev["crack"]]
        start, end = np.asarray(ev["from"]), np.asarray(ev["to"])
        if np.allclose(pts[-1], start, atol=1e-12):
            cracks[ev["crack"]] = np.vstack([pts, end])
        elif np.allclose(pts[0], start, atol=1e-12):
            cracks[ev["crack"]] = np.vstack([end, pts])
        else:
            raise AssertionError(f"event {ev} starts at no end of crack {ev['crack']}")
    return cracks


@pytest.mark.parametrize("method", ["interaction_integral", "sampled_stress"])
def test_inclined_crack_grows_perpendicular_to_the_load(tmp_path, method):
    summary, out, _ = run_scene(tmp_path, inclined_scene(method), "incl")
    assert summary["status"] == "completed" and summary["error"] is None
    events, tips = summary["events"], summary["tips"]
    assert len(events) == 8 and summary["static"]["events"] == 8
    assert summary["static"]["separated"] is False and summary["bodies"] == 1

    # the fields of SCENE.md
    for ev in events:
        assert set(ev) >= {"step", "crack", "from", "to", "angle_deg", "K_I", "K_II",
                           "sigma_theta_max"}
        d = np.subtract(ev["to"], ev["from"])
        assert np.hypot(*d) == pytest.approx(0.3, rel=1e-9)           # growth_length
        assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(ev["angle_deg"], abs=1e-9)
        assert -180.0 < ev["angle_deg"] <= 180.0
        assert ev["sigma_theta_max"] >= 1.0e3
        assert ev["K_I"] > 0                  # both criteria start from the interaction integral
    assert len(tips) == 2
    for tp in tips:
        assert set(tp) >= {"crack", "point", "direction_deg", "K_I", "K_II", "sigma_theta_max",
                           "kink_deg"}
        assert tp["crack"] == 0 and abs(tp["kink_deg"]) < 10.0 and tp["sigma_theta_max"] > 1.0e3
        assert tp["K_I"] > 0 and {"T", "r0", "closed"} <= set(tp)

    # a step holds the events of every tip that grew: two per step here, one series step per
    # solved state
    steps = [ev["step"] for ev in events]
    assert steps == [1, 1, 2, 2, 3, 3, 4, 4]
    n_solved = len(set(steps)) + 1
    assert summary["static"]["steps"] == n_solved == 5
    assert pvd_steps(out / "incl.pvd") == [float(k) for k in range(n_solved)]
    assert pvd_steps(out / "incl_cracks.pvd") == [float(k) for k in range(n_solved)]
    for k in range(n_solved):
        assert (out / "incl" / f"incl_{k:06d}.vtu").exists()

    # the events chain onto the crack points, and the tips are the crack's ends, pointing along
    # the segments that the last events added
    initial = [[[-0.7071, -0.7071], [0.7071, 0.7071]]]
    final = replay_events(initial, events)
    assert np.allclose(final[0], summary["cracks"][0]["points"], rtol=0, atol=1e-12)
    ends = np.array(summary["cracks"][0]["points"])[[0, -1]]
    last = {tuple(np.round(ev["to"], 12)): ev for ev in events}
    for tp in tips:
        assert np.min(np.hypot(*(ends - tp["point"]).T)) < 1e-12
        ev = last[tuple(np.round(tp["point"], 12))]
        assert tp["direction_deg"] == pytest.approx(ev["angle_deg"], abs=1e-9)

    # the first kink: the MTS angle of K_II/K_I = 1 (-53.13 degrees), within the bound of the
    # sampled stress (test above); both tips alike
    first = [ev for ev in events if ev["step"] == 1]
    kinks = sorted(((ev["angle_deg"] - 45.0 + 180.0) % 360.0 - 180.0) if ev["from"][0] > 0 else
                   ((ev["angle_deg"] - 225.0 + 180.0) % 360.0 - 180.0) for ev in first)
    tol = 1.0 if method == "interaction_integral" else 8.0   # sampled: -48 to -50 measured
    assert kinks == pytest.approx([-53.13, -53.13], abs=tol)
    # then the path turns perpendicular to the load: the newest segment of each tip within 10
    # degrees of the x axis, and so is every segment after the first
    newest = [ev for ev in events if ev["step"] == 4]
    for ev in newest:
        assert off_perpendicular_deg(ev["angle_deg"]) < 10.0
    for ev in events:
        if ev["step"] > 1:
            assert off_perpendicular_deg(ev["angle_deg"]) < 10.0
    print(f"{method}: first kinks {kinks}, segment angles off the x axis by "
          f"{[round(off_perpendicular_deg(ev['angle_deg']), 2) for ev in events]}")
    # point symmetry of the growth: the two branches mirror each other through the centre
    pts = np.array(summary["cracks"][0]["points"])
    assert np.allclose(pts, -pts[::-1], atol=1e-3)


# -- 4. a crack that reaches the boundary splits the body ---------------------------------------

STRIP = """
[scene]
name = "strip"
gravity = 0.0
[mesh]
size = 0.1
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.0e3
[domain]
boundary = [[0, 0], [2, 0], [2, 4], [0, 4]]
[[cracks]]
points = [[0.0, 2.03], [0.5, 2.03]]
[[supports]]
side = "bottom"
fix = "xy"
[[loads]]
side = "top"
traction = [0.0, 1.0e5]
[fracture]
FRACTURE
growth_length = 0.8
max_events = 10
[analysis]
dynamic = "off"
"""


@pytest.mark.parametrize("fracture", ['method = "interaction_integral"',
                                      'method = "sampled_stress"\nr0 = 0.2'])
def test_crack_through_the_strip_separates_it(tmp_path, fracture):
    # the part cut off is pulled away, and with dynamic "off" no dynamic stage takes it over:
    # the static solve of the cut geometry finds no static equilibrium (exit 1)
    summary, out, _ = run_scene(tmp_path, STRIP.replace("FRACTURE", fracture), "strip", status=1)
    assert summary["status"] == "failed" and "no static equilibrium" in summary["error"]
    assert summary["static"]["separated"] is True
    assert summary["bodies"] == 2
    events = summary["events"]
    # 0.5 + 0.8 = 1.3, then clipped at the right edge x = 2
    assert len(events) == 2 and summary["static"]["events"] == 2
    assert events[0]["to"][0] == pytest.approx(1.3, abs=0.01)
    assert events[-1]["to"][0] == pytest.approx(2.0, abs=1e-9)
    assert events[-1]["reached"] is not None and events[0]["reached"] is None
    assert np.hypot(*np.subtract(events[-1]["to"], events[-1]["from"])) < 0.8
    pts = np.array(summary["cracks"][0]["points"])
    assert np.abs(pts[:, 1] - 2.03).max() < 0.15             # straight across (mode I)
    assert summary["tips"] == []                             # no tip is left
    # the separated state is written but not solved (it has none): three states in the series
    assert summary["static"]["steps"] == 3
    assert pvd_steps(out / "strip.pvd") == [0.0, 1.0, 2.0]


# -- 5. no growth -------------------------------------------------------------------------------

def test_no_growth_below_the_strength(tmp_path):
    summary, out, _ = run_scene(tmp_path, inclined_scene("interaction_integral",
                                                         strength="1.0e9", size="0.2"), "incl")
    assert summary["status"] == "completed"
    assert summary["events"] == [] and summary["static"]["events"] == 0
    assert summary["static"]["steps"] == 1 and pvd_steps(out / "incl.pvd") == [0.0]
    assert len(summary["tips"]) == 2
    for tp in summary["tips"]:
        assert 0 < tp["sigma_theta_max"] < 1.0e9
        assert tp["grows"] is False
    assert summary["cracks"][0]["points"] == [[-0.7071, -0.7071], [0.7071, 0.7071]]


def test_max_events_is_respected(tmp_path):
    summary, _, log = run_scene(tmp_path, inclined_scene("sampled_stress", max_events=3,
                                                         size="0.2"), "incl")
    assert summary["status"] == "completed"
    # two tips grow per step: 2 events in step 1, then only one is left for step 2
    assert [ev["step"] for ev in summary["events"]] == [1, 1, 2]
    assert summary["static"]["events"] == 3 and summary["static"]["steps"] == 3
    assert len(summary["cracks"][0]["points"]) == 2 + 3
    assert "max_events" in log


def slope_scene(wet: bool) -> str:
    text = (ROOT / "examples" / "slope_60.toml").read_text()     # the paper's 60 degree slope
    if not wet:
        text, n = re.subn(r"\[water\][^\[]*", "", text)
        assert n == 1
    assert "[fracture]" in text and 'method = "sampled_stress"' in text   # the example grows
    return text


@pytest.mark.parametrize("wet", [False, True], ids=["dry", "wet"])
def test_slope_with_fracture(tmp_path, wet):
    summary, _, log = run_scene(tmp_path, slope_scene(wet), "slope")
    assert summary["status"] == "completed"
    (tip,) = summary["tips"]
    assert tip["point"] == pytest.approx([27.0, 18.0])
    assert tip["direction_deg"] == pytest.approx(-90.0)
    print(f"slope ({'wet' if wet else 'dry'}): {len(summary['events'])} event(s), tip "
          f"sigma_theta_max {tip['sigma_theta_max']:.4g} Pa of {tip['strength']:.4g}, "
          f"kink {tip['kink_deg']:.1f} deg")
    if not wet:
        # BENCHMARKS 15: the dry slope stays put
        assert summary["events"] == [] and summary["static"]["steps"] == 1
        assert tip["sigma_theta_max"] < 11.97e3 and tip["grows"] is False


# -- 6. the same growth on two ranks ------------------------------------------------------------

def _close(a, b, scale: float, rel: float = 1e-8) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.all(np.abs(np.asarray(a, float) - np.asarray(b, float)) <= rel * scale))


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
@pytest.mark.parametrize("method", ["interaction_integral", "sampled_stress"])
def test_two_ranks_grow_the_same_crack(tmp_path, method):
    text = inclined_scene(method, max_events=3)
    s1, _, _ = run_scene(tmp_path, text, "one")
    s2, out2, _ = run_scene(tmp_path, text, "two", ranks=2)
    assert s1["ranks"] == 1 and s2["ranks"] == 2
    assert s1["static"] == s2["static"] and s1["mesh"] == s2["mesh"]
    assert len(s1["events"]) == len(s2["events"]) == 3
    assert len(s1["tips"]) == len(s2["tips"]) == 2
    assert (out2 / "incl" / "incl_000002.pvtu").exists()
    for key in ("events", "tips"):
        k_scale = max(abs(r["K_I"] or 0.0) for r in s1[key]) or 1.0
        for a, b in zip(s1[key], s2[key]):
            assert set(a) == set(b)
            for f in a:
                if f in ("step", "crack", "reached", "grows"):
                    assert a[f] == b[f], f
                elif f in ("from", "to", "point"):
                    assert _close(a[f], b[f], 5.0), f
                elif f in ("K_I", "K_II"):
                    assert _close(a[f], b[f], k_scale), f
                elif f in ("angle_deg", "direction_deg", "kink_deg"):
                    assert _close(a[f], b[f], 180.0), f
                else:
                    assert _close(a[f], b[f], abs(a[f])), f
    for c1, c2 in zip(s1["cracks"], s2["cracks"]):
        assert _close(c1["points"], c2["points"], 5.0)


def test_closed_crack_kinks_in_shear_not_backwards():
    """Under compression the faces press together (K_I < 0, no contact here): the criterion
    takes K_I as 0, so the kink is the pure-shear one, -+70.5 degrees, never beyond."""
    problem = inclined_plate(np.radians(30.0), 0.1, s=-1.0e5)
    disc, u = _solve_all(problem)
    states = evaluate_tips(problem, disc, u, "interaction_integral", None, [2.0])
    assert len(states) == 2
    for st in states:
        assert st.K_I < 0
        assert abs(np.degrees(st.kink)) == pytest.approx(70.53, abs=0.05)
        assert np.sign(st.kink) == -np.sign(st.K_II)


# -- 6. a crack runs out; a symmetric mode-I crack grows straight -------------------------------

RUN_OUT = STRIP.replace("growth_length = 0.8", "growth_length = 0.35")


@pytest.mark.parametrize("method", ["interaction_integral", "sampled_stress"])
def test_crack_runs_out_across_the_strip(tmp_path, method):
    """0.5 + 3 x 0.35 = 1.55; the next segment would end 0.1 m (< 0.35 / 2) short of the far
    edge, so it is extended to meet it and the strip separates (it once stopped 1.2e-4 m short
    with sampled stress). Two ranks give the same events."""
    text = RUN_OUT.replace("FRACTURE", f'method = "{method}"')
    summary, _, log = run_scene(tmp_path, text, "one", status=1)   # pulled away: no equilibrium
    assert summary["static"]["separated"] is True and summary["bodies"] == 2
    events = summary["events"]
    assert len(events) == 4
    assert events[-1]["to"][0] == pytest.approx(2.0, abs=1e-9)
    assert events[-1]["extended"] is True and events[-1]["reached"] is not None
    assert not any(e["extended"] for e in events[:-1])
    assert all(abs(e["angle_deg"]) < 5.0 for e in events)
    assert "extended to meet" in log
    for e in events:
        assert set(e) >= {"K_I", "K_II", "T", "closed"}
    if method == "sampled_stress":
        s2, _, _ = run_scene(tmp_path, text, "two", ranks=2, status=1)
        assert len(s2["events"]) == len(events)
        for a, b in zip(events, s2["events"]):
            np.testing.assert_allclose(a["to"], b["to"], atol=1e-9)
            assert a["K_I"] == pytest.approx(b["K_I"], rel=1e-8)


WATER_CRACK = """
[scene]
name = "wet"
gravity = 0.0
[mesh]
size = 0.1
origin = ORIGIN
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.0e3
[domain]
boundary = [[0, 0], [4, 0], [4, 4], [0, 4]]
[[cracks]]
points = [[2.013, 4.0], [2.013, 3.0]]
[water]
level = 4.0
[[supports]]
side = "bottom"
fix = "xy"
[fracture]
method = "METHOD"
growth_length = 0.3
max_events = 2
"""


@pytest.mark.parametrize("origin", ["[0.0, 0.0]", "[0.037, 0.061]"])
@pytest.mark.parametrize("method", ["interaction_integral", "sampled_stress"])
def test_water_filled_crack_grows_straight_down(tmp_path, method, origin):
    """Pure mode I by symmetry: every segment within 2 degrees of -90 (sampled stress once
    turned to -104 and -144 degrees here, and zigzagged by +-90 with growth_length = h)."""
    text = WATER_CRACK.replace("METHOD", method).replace("ORIGIN", origin)
    summary, _, _ = run_scene(tmp_path, text, "wet")
    events = summary["events"]
    assert len(events) == 2
    for e in events:
        assert e["angle_deg"] == pytest.approx(-90.0, abs=2.0)


@pytest.mark.parametrize("beta_deg", [30.0, 60.0])
def test_the_criteria_agree_where_the_singular_field_dominates(beta_deg):
    """At r0 = 0.005 a the singular field dominates sigma_theta: both criteria grow the tips
    and kink within 5 degrees of each other (measured 3.0 and 2.1), sampled stress within 2
    degrees of the exact field's direction (measured 0.4 and 0.5)."""
    a, s, h, r0 = 1.0, 1.0e5, 0.1, 0.005
    beta = np.radians(beta_deg)
    problem = inclined_plate(beta, h, a, s)
    disc, u = _solve_all(problem)
    ii = evaluate_tips(problem, disc, u, "interaction_integral", r0, [2 * a])
    ss = evaluate_tips(problem, disc, u, "sampled_stress", r0, [2 * a])
    th_exact = exact_sampled_kink(beta, a, s, r0)
    for i, j in zip(ii, ss):
        assert i.grows and j.grows
        assert abs(np.degrees(i.kink - j.kink)) <= 5.0
        assert abs(np.degrees(j.kink - th_exact)) <= 2.0


PULLED_ALONG = """
[scene]
name = "pull"
gravity = 0.0
[mesh]
size = 0.25
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.0e9
[domain]
boundary = [[0, 0], [4, 0], [4, 2], [0, 2]]
[[cracks]]
points = [[1.5, 1.013], [2.5, 1.013]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "right"
traction = [1.0e5, 0.0]
[fracture]
method = "sampled_stress"
r0 = 0.1
"""


def test_kink_at_the_edge_of_the_search_range_is_warned(tmp_path):
    """A crack pulled along its own line: no K, so sigma_theta = sigma_xx sin^2(theta) is
    largest at +-90 degrees, the edge of the search range; both tips say so in the log and in
    the summary's warnings (measured: sigma_theta_max 1e5 Pa = sigma_xx, kinks +90 and -90)."""
    summary, _, log = run_scene(tmp_path, PULLED_ALONG, "pull")
    assert summary["events"] == []
    kinks = sorted(t["kink_deg"] for t in summary["tips"])
    assert kinks == pytest.approx([-90.0, 90.0])
    for t in summary["tips"]:
        assert t["sigma_theta_max"] == pytest.approx(1.0e5, rel=0.02)
    edge = [w for w in summary["warnings"] if "edge of the search range" in w]
    assert len(edge) == 2 and any("(90 deg)" in w for w in edge) and any("(-90 deg)" in w for w in edge)
    assert "the kink is limited to it" in log
