"""A joint law per crack ([[cracks]] joints) and per pair of bodies ([[interfaces]]): the keys,
their refusals, and the law reaching the static contact and the factor of safety."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from pmm.scene import Joints, SceneError, crack_joints, parse_scene, scene_to_toml
from pmm.verify import builders as B

from runner import run_cli


def scene(text: str, path: str = "joints.toml"):
    return parse_scene(tomllib.loads(text), path)


# ------------------------------------------------------------------------------------ the keys

def test_a_crack_and_an_interface_take_their_own_law_the_rest_the_default():
    s = scene(B.train_scene(25.0, 15.0) + TWO_BODY_COHESION)
    assert s.joints == Joints(25.0, 0.0, 0.0)
    upper, between = s.interfaces[0], s.interfaces[1]
    assert upper.bodies == ("base", "block1") and upper.joints == Joints(15.0, 0.0, 0.0)
    assert between.bodies == ("block0", "block1") and between.joints.friction_angle == 0.0
    assert s.interfaces[2].joints == Joints(25.0, 7.0, 0.0)     # unset keys: [joints]'s
    c = scene(B.two_cracks_scene(10.0, 40.0))
    assert c.cracks[0].joints == Joints(10.0, 0.0, 0.0) and c.cracks[1].joints is None
    assert crack_joints(c, 0) == Joints(10.0, 0.0, 0.0)
    assert crack_joints(c, 1) == c.joints == Joints(40.0, 0.0, 0.0)


TWO_BODY_COHESION = """
[[interfaces]]
bodies = ["block0", "base"]
cohesion = 7.0
"""


def test_the_resolved_scene_reads_back_equal_and_old_scenes_unchanged():
    for text in (B.train_scene(25.0, 15.0), B.two_cracks_scene(10.0, 40.0)):
        s = scene(text)
        assert parse_scene(tomllib.loads(scene_to_toml(s)), "again.toml") == s
    plain = scene(B.incline_scene(20.0))
    assert plain.interfaces == () and "interfaces" not in scene_to_toml(plain)
    assert "[cracks.joints]" not in scene_to_toml(
        scene(B.two_cracks_scene(10.0, 40.0).replace(
            "joints = { friction_angle = 10.0 }\n", "")))


@pytest.mark.parametrize("extra, key, what", [
    ('[[interfaces]]\nbodies = ["base", "blok1"]\n', "interfaces[0].bodies",
     'unknown body "blok1" (the bodies are: base, block0, block1)'),
    ('[[interfaces]]\nbodies = ["block1", "base"]\n', "interfaces[1].bodies",
     'duplicate pair ["block1", "base"] (also interfaces[0])'),
    ('[[interfaces]]\nbodies = ["base", "base"]\n', "interfaces[0].bodies", "must differ"),
    ('[[interfaces]]\nbodies = "base"\n', "interfaces[0].bodies", "must be two body names"),
    ('[[interfaces]]\nfriction_angle = 10.0\n', "interfaces[0].bodies", "required key"),
    ('[[interfaces]]\nbodies = ["base", "block0"]\nfriction_angle = 90\n',
     "interfaces[0].friction_angle", ">= 0 and < 90"),
    ('[[interfaces]]\nbodies = ["base", "block0"]\ncohesion = -1\n', "interfaces[0].cohesion",
     ">= 0"),
    ('[[interfaces]]\nbodies = ["base", "block0"]\nfriction = 10\n', "interfaces[0].friction",
     "unknown key"),
])
def test_bad_interfaces_are_refused(extra, key, what):
    text = B.incline_scene(20.0, blocks=2)
    if "duplicate" in what:
        text += '[[interfaces]]\nbodies = ["base", "block1"]\n'
    with pytest.raises(SceneError) as err:
        scene(text + extra)
    assert err.value.key == key and what in err.value.message, str(err.value)


@pytest.mark.parametrize("law, key, what", [
    ("{ friction_angle = -1.0 }", "cracks[0].joints.friction_angle", ">= 0 and < 90"),
    ("{ tensile_strength = -5.0 }", "cracks[0].joints.tensile_strength", ">= 0"),
    ("{ friction = 10.0 }", "cracks[0].joints.friction", "unknown key"),
    ("10.0", "cracks[0].joints", "must be a table"),
])
def test_bad_crack_laws_are_refused(law, key, what):
    text = B.two_cracks_scene(10.0, 40.0).replace(
        "{ friction_angle = 10.0 }", law)
    with pytest.raises(SceneError) as err:
        scene(text)
    assert err.value.key == key and what in err.value.message, str(err.value)


def test_an_interface_in_a_scene_of_one_body_is_refused_on_the_command_line(tmp_path):
    from runner import BOX_SCENE
    (tmp_path / "box.toml").write_text(BOX_SCENE + '[[interfaces]]\nbodies = ["a", "b"]\n')
    res = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert lines[0].endswith("box.toml: interfaces: an interface lies between two bodies "
                             "([[bodies]]), and the scene has one")


# -------------------------------------------------------------------------- the static contact

def crack_slips(phi0: float, phi1: float):
    """(largest slip on crack 0, on crack 1, the result) of B.two_cracks_scene's static contact solve."""
    import petsc4py
    petsc4py.init([])
    from petsc4py import PETSc

    from pmm.contact.iteration import scene_law, solve_with_contact
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.solvers.options import apply_solver_options

    apply_solver_options({})
    s = scene(B.two_cracks_scene(phi0, phi1))
    problem = problem_from_scene(s)
    r = solve_with_contact(problem, discretize(problem), PETSc.COMM_SELF, scene_law(s, problem),
                           30)
    g_t = np.abs(np.einsum("mk,mk->m", r.jump, r.points.tangent))
    return [float(g_t[r.points.crack == k].max()) for k in (0, 1)], r


@pytest.mark.parametrize("phi0, phi1", [(10.0, 40.0), (40.0, 10.0)])
def test_two_cracks_with_different_laws_slip_differently(phi0, phi1):
    """tau / sigma = 0.5: the crack with phi = 10 slips (measured 1.24e-4 m at the centre;
    4 (1 - nu^2) (tau - sigma tan phi) a / E = 1.34e-4 in an infinite plate), the one with
    phi = 40 sticks (its shear springs' 3.9e-7 m), whichever law is the crack's own."""
    (s0, s1), r = crack_slips(phi0, phi1)
    weak, strong = (0, 1) if phi0 < phi1 else (1, 0)
    slips = (s0, s1)
    assert slips[weak] > 1e-4 and slips[strong] < 1e-6
    on_weak, on_strong = r.points.crack == weak, r.points.crack == strong
    assert np.all(r.state[on_strong] == 1)                       # every point sticks
    assert np.sum(r.state[on_weak] == 2) > 0.8 * np.sum(on_weak)  # slips but at the tips
    tan = np.tan(np.radians([phi0, phi1]))
    np.testing.assert_allclose(r.point_law.tan_phi[on_weak], tan[weak], rtol=1e-15)
    np.testing.assert_allclose(r.point_law.tan_phi[on_strong], tan[strong], rtol=1e-15)
    assert r.law.tan_phi == pytest.approx(np.tan(np.radians(phi1)))   # the scene's default


def test_an_interface_law_holds_a_block_that_the_default_lets_slide():
    """The block on the 30 degree incline: [joints] phi = 20 has no static equilibrium; the
    interface base-block0 at phi = 40 holds it."""
    import petsc4py
    petsc4py.init([])
    from petsc4py import PETSc

    from pmm.contact.iteration import scene_law, solve_with_contact
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.solvers.options import apply_solver_options
    from pmm.solvers.static import NoStaticEquilibrium

    apply_solver_options({})
    text = B.incline_scene(20.0, 'static = true\ndynamic = "off"')
    held = text + '[[interfaces]]\nbodies = ["base", "block0"]\nfriction_angle = 40.0\n'
    s = scene(held)
    problem = problem_from_scene(s)
    disc = discretize(problem)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, scene_law(s, problem), 30)
    assert r.counts()["slip"] < r.counts()["stick"]
    np.testing.assert_allclose(r.point_law.tan_phi, np.tan(np.radians(40.0)), rtol=1e-15)
    s = scene(text)
    with pytest.raises(NoStaticEquilibrium):
        solve_with_contact(problem, disc, PETSc.COMM_SELF, scene_law(s, problem), 30)


def test_the_pair_law_takes_the_lesser_of_its_two_faces():
    from pmm.contact.law import joint_law
    law = joint_law(1e7, 0.1, 0.0, 30.0, 1e3, 2e3, cracks=[None, Joints(10.0, 5e3, 0.0)],
                    interfaces=[(0, 2, Joints(20.0, 0.0, 4e3))], bodies=3)
    crack_a = np.array([1, 1, -1, -1, 0, 1])
    crack_b = np.array([1, -1, -1, -1, 0, 0])
    body_a = np.array([0, 0, 0, 1, 0, 2])
    body_b = np.array([0, 2, 2, 2, 0, 2])
    s = law.strength(crack_a, crack_b, body_a, body_b)
    t = np.tan(np.radians([10.0, 20.0, 30.0]))
    np.testing.assert_allclose(s, [[t[0], 5e3, 0.0],        # two faces of crack 1
                                   [t[0], 0.0, 0.0],        # crack 1 against bodies 0-2
                                   [t[1], 0.0, 4e3],        # the interface 0-2
                                   [t[2], 1e3, 2e3],        # bodies 1-2: [joints]
                                   [t[2], 1e3, 2e3],        # crack 0: [joints]
                                   [t[0], 1e3, 0.0]])       # crack 1 against crack 0


# ------------------------------------------------------------------------- the factor of safety

def factor(text: str) -> float:
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.static_stage import separated_safety
    s = scene(text)
    problem = problem_from_scene(s)
    return separated_safety(s, problem, discretize(problem), 0)[0].factor


def test_the_factor_of_safety_takes_the_law_of_the_crack_it_follows():
    """A column on a plane dipping 34 degrees out of the face: FS 0.644 at phi = 20; the
    crack's own phi = 45 gives the factor of a scene whose [joints] is 45 (1.588)."""
    low = factor(B.seat_scene(B.SEAT_ON_PLANE, 20.0))
    own = factor(B.seat_scene(B.SEAT_ON_PLANE, 20.0,
                              crack_law="joints = { friction_angle = 45.0 }"))
    default = factor(B.seat_scene(B.SEAT_ON_PLANE, 45.0))
    assert 0.0 < low < 1.0 < own
    assert own == pytest.approx(default, rel=1e-12)
