"""K_I = 0 at closed tips (BENCHMARKS 12 and 19), the interaction integral's K_I at open ones.

Where the faces next to a tip touch (``tip_is_closed``: the crack's contact point nearest the
tip, within 2 h, is closed), contact keeps them from opening and the tip has no opening mode:
both criteria and the output take K_I = 0. The integral's value there is the near-cancellation
of its domain term and the springs' face term; it is kept as ``K_I_integral``. K_II stays the
integral's with the springs' tractions.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from pmm.contact.law import OPEN, SLIP, joint_law
from pmm.fracture.sif import interaction_integrals
from pmm.fracture.tips import evaluate_tip, find_tips, sif_radius
from pmm.verify import builders as B
from pmm.verify.solve import solve, solve_contact

F = B.FRICTION
METHODS = ("interaction_integral", "sampled_stress")


def integral(s, tip, contact):
    """The interaction integral at a tip as evaluate_tip takes it (same ring)."""
    return interaction_integrals(s.problem, s.disc, np.arange(len(s.disc.pieces)), s.piece_u,
                                 tip.point, tip.direction, sif_radius(s.problem, tip), contact)


@pytest.fixture(scope="module")
def sheared():
    """BENCHMARKS 12 at h = a/10: every contact point slips."""
    h = 0.1
    return solve_contact(B.sheared_crack(h), joint_law(F["E"], h, 0.0, F["phi_deg"],
                                                       F["cohesion"], 0.0))


@pytest.mark.parametrize("method", METHODS)
def test_friction_crack_K_I_is_zero_and_K_II_the_integral(sheared, method):
    """Both tips closed: K_I = 0 by both criteria, while the integral's own K_I is the small
    negative artefact measured (-97.6 and -85.8 Pa m^0.5, 1.5 % and 1.4 % of K_II); K_II is the
    integral's with the springs' tractions, within 1.1 % of (tau - mu sigma) sqrt(pi a)."""
    ref = B.friction_driving_shear() * np.sqrt(np.pi * F["a"])
    states = sheared.tips(method)
    assert len(states) == 2
    for st in states:
        ii = integral(sheared, st.tip, sheared.contact)
        assert st.closed
        assert st.K_I == 0.0
        assert st.K_I_integral == ii.K_I
        assert -0.03 * ref < st.K_I_integral < 0.0
        assert st.K_II == ii.K_II
        assert st.K_II == pytest.approx(ref, rel=0.015)
        assert st.record()["K_I"] == 0.0 and st.record()["K_I_integral"] == ii.K_I


def test_friction_crack_interaction_criterion_sees_shear_alone(sheared):
    """The closed tip's K_eq is the pure-shear MTS one: 2 / sqrt(3) |K_II| at -70.53 degrees."""
    for st in sheared.tips("interaction_integral"):
        assert np.degrees(st.kink) == pytest.approx(-70.53, abs=0.01)
        assert st.sigma_theta_max * np.sqrt(2 * np.pi * st.r0) == pytest.approx(
            2 / np.sqrt(3) * st.K_II, rel=1e-9)


def _with_states(contact, state):
    return replace(contact, state=state)


def test_partly_closed_tip_is_closed_where_its_nearest_springs_touch(sheared):
    """Partly closed: springs within 1 h of the tip closed and all further back open -> closed,
    K_I = 0; the reverse (open within 1 h, closed behind) -> open, K_I the integral's (with
    the closed springs' tractions further back in its face term)."""
    c = sheared.contact
    p = c.points
    h = sheared.problem.h
    for tip in find_tips(sheared.problem):
        near = np.hypot(*(p.xy - tip.point).T) <= 1.0 * h
        assert near.sum() >= 2
        shut_at_tip = _with_states(c, np.where(near, SLIP, OPEN))
        st = evaluate_tip(sheared.problem, sheared.disc, sheared.piece_u, tip,
                          "interaction_integral", 0.1, shut_at_tip)
        assert st.closed and st.K_I == 0.0
        open_at_tip = _with_states(c, np.where(near, OPEN, c.state))
        st = evaluate_tip(sheared.problem, sheared.disc, sheared.piece_u, tip,
                          "interaction_integral", 0.1, open_at_tip)
        assert not st.closed
        assert st.K_I == integral(sheared, tip, open_at_tip).K_I == st.K_I_integral
        assert st.K_I != 0.0


@pytest.mark.parametrize("method", METHODS)
def test_hydro_edge_crack_closed_has_K_I_zero(method):
    """BENCHMARKS 19 with K0 gamma > gamma_w (nu 0.3, gamma 30 kN/m^3 against 9.81: net face load
    negative): the faces close, K_I = 0 (the integral's: -2.7 Pa m^0.5 at h = a/10, -0.02 % of
    the water-only value) and the tip does not grow (strength 1 kPa)."""
    h = 0.1
    problem = B.hydro_edge_crack(h, B=12.0, H=8.0, gamma=3.0e4, nu=0.3)
    problem = replace(problem, materials=[replace(m, tensile_strength=1.0e3)
                                          for m in problem.materials])
    s = solve_contact(problem, joint_law(B.HYDRO["E"], h, 0.0, 30.0, 0.0, 0.0))
    (st,) = s.tips(method, r0=0.1)
    water_only = 0.683 * B.HYDRO["gamma_w"] * B.HYDRO["a"] * np.sqrt(np.pi * B.HYDRO["a"])
    assert st.closed and st.K_I == 0.0
    assert abs(st.K_I_integral) < 0.01 * water_only
    assert not st.grows


@pytest.fixture(scope="module")
def hydro_open():
    """BENCHMARKS 19 open (gamma_w > K0 gamma) at h = a/10, with contact and without."""
    h = 0.1
    problem = B.hydro_edge_crack(h)
    with_contact = solve_contact(problem, joint_law(B.HYDRO["E"], h, 0.0, 30.0, 0.0, 0.0))
    return with_contact, solve(problem)


def test_open_hydro_edge_crack_keeps_the_integral_K(hydro_open):
    """Every spring open: the tip is open and K_I, K_II are the integral's, equal to the run
    without contact to round-off (the same system once no spring acts)."""
    with_contact, free = hydro_open
    assert with_contact.contact.counts()["open"] == len(with_contact.contact.points)
    (st,) = with_contact.tips("interaction_integral")
    (st0,) = free.tips("interaction_integral")
    assert not st.closed
    assert st.K_I == st.K_I_integral == integral(with_contact, st.tip, with_contact.contact).K_I
    assert st.K_I > 0
    assert st.K_I == pytest.approx(st0.K_I, rel=1e-9)
    assert st.K_II == pytest.approx(st0.K_II, rel=1e-6, abs=1e-9 * st0.K_I)


@pytest.mark.parametrize("builder, h", [("griffith", 0.25), ("edge_crack", 0.05)])
def test_open_cracks_without_contact_keep_the_integral_K(builder, h):
    """Griffith and the edge crack (no contact): the K reported is the integral's exactly."""
    s = solve(getattr(B, builder)(h))
    for method in METHODS:
        for st in s.tips(method):
            ii = integral(s, st.tip, None)
            assert not st.closed
            assert (st.K_I, st.K_II) == (ii.K_I, ii.K_II)
            assert st.K_I_integral == ii.K_I > 0


def test_summary_reports_K_I_zero_at_closed_tips(tmp_path):
    """A compressed inclined crack whose faces slip (h = a/5) through the command line: the
    events and the tips in summary.json give K_I = 0 where closed, and the integral's value
    as K_I_integral (the K_I of every open tip)."""
    from runner import closed_crack_scene, run_cli

    scene = tmp_path / "closedtip.toml"
    scene.write_text(closed_crack_scene(10.0))
    r = run_cli([str(scene), "--out", str(tmp_path / "out")], tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["events"]
    for e in summary["events"]:
        assert e["closed"] is True and e["K_I"] == 0.0
    assert summary["tips"]
    for t in summary["tips"]:
        assert isinstance(t["K_I_integral"], float)
        assert t["K_I"] == (0.0 if t["closed"] else t["K_I_integral"])


def test_sliver_points_do_not_open_a_closed_tip(sheared):
    """A contact point of next to no length nearest the tip (a sliver edge across the crack's
    strip, where the crack passes through a grid node) reads open with a jump of about 0: it
    does not make the tip open; a real point there does."""
    c = sheared.contact
    p = c.points
    for tip in find_tips(sheared.problem):
        nearest = np.argmin(np.where(p.crack == tip.crack, np.hypot(*(p.xy - tip.point).T),
                                     np.inf))
        state = c.state.copy()
        state[nearest] = OPEN
        for weight, closed in ((1e-8 * sheared.problem.h, True), (p.weight[nearest], False)):
            w = p.weight.copy()
            w[nearest] = weight
            contact = replace(c, state=state, points=replace(p, weight=w))
            st = evaluate_tip(sheared.problem, sheared.disc, sheared.piece_u, tip,
                              "interaction_integral", 0.1, contact)
            assert st.closed == closed


def test_dry_slope_tip_is_closed(tmp_path):
    """examples/slope_dry.toml (h = 0.4, no water): the faces next to the tip touch (the crack
    passes through a grid node 0.28 m above it, where sliver points read open), so K_I = 0
    where the integral gives -376 Pa m^0.5 (-369 before the body-force term's tip-centred
    quadrature); the tip stays shut (sigma_theta 0.7 kPa against 12.0, the shear alone)."""
    from runner import ROOT, run_cli

    r = run_cli([str(ROOT / "examples" / "slope_dry.toml"), "--out", str(tmp_path / "out")],
                tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    (tip,) = summary["tips"]
    assert tip["closed"] and tip["K_I"] == 0.0
    assert tip["K_I_integral"] == pytest.approx(-376.3, abs=1.0)
    assert not tip["grows"] and not summary["events"]
    assert tip["sigma_theta_max"] == pytest.approx(
        2 / np.sqrt(3) * abs(tip["K_II"]) / np.sqrt(2 * np.pi * tip["r0"]), rel=1e-9)
