"""The open-close iteration decided by mechanics (pmm.contact.iteration): a slab on a 30
degree incline with phi = 25 used to cycle and end in a plain ContactError; now the state in
which the load drives the slab's slide against the full friction of every point it slides is
no static equilibrium (a SlipMechanism, so analysis.dynamic = "auto" takes over); a cycle with
an admissible state is answered with it and a warning; else the error names the points that
flip.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmm.contact import iteration
from pmm.contact.iteration import ContactError, SlipMechanism, Tried, solve_with_contact
from pmm.contact.law import (OPEN, SLIP, STICK, against_motion, friction_resists, joint_law,
                             law_excess)
from pmm.contact.points import ContactPoints
from pmm.discretize import discretize
from pmm.solvers.static import NoStaticEquilibrium
from runner import run_pmm  # noqa: E402
from test_contact import E, slab_problem  # noqa: E402

PETSc = pytest.importorskip("petsc4py.PETSc")

ALPHA = np.radians(30.0)
S = np.array([np.cos(ALPHA), np.sin(ALPHA)])
N = np.array([-np.sin(ALPHA), np.cos(ALPHA)])


def slab(phi: float):
    problem = slab_problem()
    disc = discretize(problem)
    law = joint_law(E, problem.h, 0.0, phi, 0.0, 0.0)
    return problem, disc, law


@pytest.mark.parametrize("phi", [20.0, 25.0, 29.0])
def test_cycling_slab_below_the_friction_angle_is_a_mechanism(phi):
    """phi < alpha: the iteration cycled (a plain ContactError, so "auto" never took over);
    now no static equilibrium, naming the slide down the slope."""
    problem, disc, law = slab(phi)
    with pytest.raises(SlipMechanism) as info:
        solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    err = info.value
    assert isinstance(err, NoStaticEquilibrium)
    assert "against the full friction of every point it slides" in str(err)
    assert err.motions == ["body 'body1' slides along (-0.866, -0.5)"]


def three_points() -> ContactPoints:
    """Three points on a horizontal joint (n = +y, t = -x), for the laws alone."""
    z = np.zeros(3)
    return ContactPoints(np.zeros((3, 2)), z.astype(int), z.astype(int), np.zeros((3, 3)),
                         np.zeros((3, 3)), np.tile([0.0, 1.0], (3, 1)), np.ones(3),
                         -np.ones(3, dtype=int))


def test_a_motion_meets_the_full_friction_only_if_every_joint_resists_it():
    """A motion sliding face b by g_t = +1: met in full when both slipping points' friction is
    set against +t and it presses into no open point; a point slipping the other way sticks
    again, an open point it presses into closes."""
    points, law = three_points(), joint_law(E, 0.2, 0.0, 20.0, 0.0, 0.0)
    state = np.array([SLIP, SLIP, OPEN], dtype=np.int8)
    slide = np.tile([-1.0, 0.0], (3, 1))                       # g_t = +1, g_n = 0
    assert friction_resists(points, state, np.array([1.0, 1.0, 0.0]), slide)
    assert not friction_resists(points, state, np.array([1.0, -1.0, 0.0]), slide)
    new, _ = against_motion(points, state, np.array([1.0, -1.0, 0.0]), slide, law)
    np.testing.assert_array_equal(new, [SLIP, STICK, OPEN])
    press = slide + [0.0, -0.5]                                # and g_n = -0.5: closing
    assert not friction_resists(points, state, np.array([1.0, 1.0, 0.0]), press)
    new, _ = against_motion(points, state, np.array([1.0, 1.0, 0.0]), press, law)
    np.testing.assert_array_equal(new, [SLIP, SLIP, STICK])


def test_settled_answer_keeps_the_joint_law_and_a_trial_state_breaks_it():
    """law_excess is zero (to round-off) for a settled answer (phi = 35 > alpha) and large for
    the all-stick first trial below the friction angle (its shear is W sin(alpha) / L at
    tan(phi) of the compression W cos(alpha) / L)."""
    problem, disc, law = slab(35.0)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    excess, scale = law_excess(r.points, r.state, r.slip_sign, r.jump, law)
    assert excess.max() <= 1e-9 * scale
    assert scale == pytest.approx(2.0e4 * 0.6 * np.cos(ALPHA), rel=0.05)   # gamma T cos(alpha)
    problem, disc, law = slab(20.0)
    state = np.full(len(r.points), STICK, dtype=np.int8)
    bulk = _bulk(problem, disc, r)
    try:
        sol = iteration._solve_states(problem, disc, PETSc.COMM_SELF, law, bulk, r.points, state,
                                      np.zeros(len(r.points)),
                                      iteration.face_pressure(problem, r.points), 1)
    finally:
        bulk.destroy()
    g = iteration.jumps(r.points, sol.all_cover_u, disc.covers.piece_covers)
    excess, scale = law_excess(r.points, state, np.zeros(len(r.points)), g, law)
    # the mean shear tan(30) sigma exceeds tan(20) sigma by (0.577 - 0.364) sigma
    assert excess.max() / scale > np.tan(ALPHA) - np.tan(np.radians(20.0))


def _bulk(problem, disc, r):
    from pmm.static_assembly import assemble_static
    return assemble_static(problem, disc, PETSc.COMM_SELF, face_loads=False,
                           couplings=iteration.couplings(r.points, disc))


def _cycle(problem, disc, law, r, excess_of_settled: float):
    """Two states: the settled answer (excess as given) and one with every point slipping."""
    slip = np.full(len(r.points), SLIP, dtype=np.int8)
    return [Tried(4, slip, np.ones(len(r.points)), [], False, 3.0),
            Tried(5, r.state, r.slip_sign, [], False, excess_of_settled)]


def test_cycle_with_an_admissible_state_is_answered_with_it():
    """(b): the cycle's admissible state is solved again and answered, with a warning."""
    problem, disc, law = slab(35.0)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    bulk = _bulk(problem, disc, r)
    try:
        out = iteration._settle_cycle(problem, disc, PETSc.COMM_SELF, law, bulk, r.points,
                                      iteration.face_pressure(problem, r.points),
                                      _cycle(problem, disc, law, r, 0.0), 4, 5, [],
                                      {"assemble": 0.0, "solve": 0.0}, None)
    finally:
        bulk.destroy()
    np.testing.assert_array_equal(out.state, r.state)
    np.testing.assert_allclose(out.jump, r.jump, rtol=1e-9, atol=1e-12)
    note = out.solution.warnings[-1]
    assert "cycles" in note and "iteration 5 are taken" in note
    assert "the joint between 'body0' and 'body1'" in note


def test_cycle_without_an_admissible_state_names_the_flipping_points():
    """(c): no state of the cycle keeps the law: a ContactError (not a mechanism) naming the
    joint and where its points flip, and what to try."""
    problem, disc, law = slab(35.0)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    bulk = _bulk(problem, disc, r)
    try:
        with pytest.raises(ContactError) as info:
            iteration._settle_cycle(problem, disc, PETSc.COMM_SELF, law, bulk, r.points,
                                    iteration.face_pressure(problem, r.points),
                                    _cycle(problem, disc, law, r, 0.5), 4, 5, [],
                                    {"assemble": 0.0, "solve": 0.0}, None)
    finally:
        bulk.destroy()
    err = info.value
    assert not isinstance(err, NoStaticEquilibrium)
    flips = int(np.sum((r.state != SLIP) | (np.sign(r.slip_sign) != 1)))
    msg = str(err)
    assert f"{flips} point(s) flip (the joint between 'body0' and 'body1', x " in msg
    assert "least break of the joint law is 0.5" in msg and "penalty" in msg


def slab_scene(phi: float, dynamic: str) -> str:
    o, L, T, B = np.array([0.013, 0.021]), 4.0, 0.6, 0.6
    a, b = o, o + L * S
    xy = lambda p: f"[{float(p[0])!r}, {float(p[1])!r}]"  # noqa: E731
    base, block = [a - B * N, b - B * N, b, a], [a, b, b + T * N, a + T * N]
    return f"""
[scene]
name = "slab"
[mesh]
size = 0.2
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "default"
boundary = [{", ".join(xy(p) for p in base)}]
[[bodies]]
name = "slab"
material = "default"
boundary = [{", ".join(xy(p) for p in block)}]
[[supports]]
segment = [{xy(base[0])}, {xy(base[1])}]
[joints]
friction_angle = {phi!r}
[analysis]
dynamic = "{dynamic}"
[dynamic]
duration = 0.02
time_step = 0.005
"""


def test_cli_cycling_slab_fails_without_dynamics_and_auto_runs_the_dynamic_stage(tmp_path):
    (tmp_path / "off.toml").write_text(slab_scene(25.0, "off"))
    res = run_pmm(["off.toml", "--out", "off", "--quiet"], tmp_path)
    assert res.returncode == 1, res.stderr
    assert "no static equilibrium: body 'slab' slides along (-0.866, -0.5)" in res.stderr
    assert "Traceback" not in res.stderr
    summary = json.loads((tmp_path / "off" / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "against the full friction" in summary["error"]

    (tmp_path / "auto.toml").write_text(slab_scene(25.0, "auto"))
    res = run_pmm(["auto.toml", "--out", "auto", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "auto" / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["static"]["equilibrium"] is False
    assert summary["dynamic"]["steps"] == 4
    assert any("no static equilibrium" in w and "the dynamic stage takes over" in w
               for w in summary["warnings"])
    # the slab slides down the slope: its kinetic energy grows from rest
    kinetic = [e["kinetic"] for e in summary["dynamic"]["energy"]]
    assert kinetic[0] == 0.0 and all(b > a for a, b in zip(kinetic, kinetic[1:]))


@pytest.fixture
def direct_solver():
    """The command line's solver with contact (LU), for the library calls of one test."""
    opts = PETSc.Options()
    before = {k: opts.getString(k) if opts.hasName(k) else None for k in ("ksp_type", "pc_type")}
    opts.setValue("ksp_type", "preonly")
    opts.setValue("pc_type", "lu")
    yield
    for key, value in before.items():
        if value is None:
            opts.delValue(key)
        else:
            opts.setValue(key, value)


@pytest.mark.parametrize("phi", [29.9, 30.1])
def test_the_friction_angle_of_the_slope_is_the_threshold(direct_solver, phi):
    """A slab on a 30 degree incline: 0.1 degree below, no static equilibrium (before, this
    cycle ended in a plain ContactError); 0.1 degree above, an answer that keeps the joint law
    at every point and whose contact carries the slab's weight."""
    problem, disc, law = slab(phi)
    if phi < 30.0:
        with pytest.raises(SlipMechanism, match="against the full friction"):
            solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
        return
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    excess, scale = law_excess(r.points, r.state, r.slip_sign, r.jump, law)
    assert excess.max() <= 1e-9 * scale
    assert not r.solution.driven
    g = r.jump
    sigma = -law.k_n * np.einsum("mk,mk->m", g, r.points.normal)
    weight = 2.0e4 * problem.bodies[1].area
    normal = np.sum(r.points.weight * sigma)
    assert normal == pytest.approx(weight * np.cos(ALPHA), rel=1e-6)
