"""The open-close iteration settles where faces at near-zero normal traction flip for ever.

A dry vertical tension crack 4 m deep behind the crest of a steep face (the slope of
examples/slope.toml, cut to 26 m of ground, h = 0.35): near the surface the horizontal stress is
about zero, so the crack's upper faces touch with next to no compression, and the joint has
cohesion (3.59 kPa) but no tensile strength. A closed point carries shear up to c, an open one
none: the shear a point carries closed bends the faces open, the shear it sheds open closes
them, and no state keeps the law. The iteration wandered through states without repeating and
failed ("did not settle in 30 iterations"); a point that opens and closes again twice now has
its bond parted (friction only, as in the dynamic stage), and the states settle.
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.analysis import build
from pmm.contact import iteration
from pmm.contact.iteration import ContactError, _parting, scene_law, solve_with_contact
from pmm.contact.law import joint_law, law_excess
from pmm.scene import load_scene
from pmm.solvers.static import NoStaticEquilibrium

PETSc = pytest.importorskip("petsc4py.PETSc")

CRACK_NEAR_SURFACE = """
[scene]
name = "crack_near_surface"
plane = "strain"
gravity = 9.81
[mesh]
size = {h}
[material]
young = 71.82e6
poisson = 0.3
unit_weight = 23.6e3
[domain]
boundary = [[{left}, 0], [40, 0], [40, 5], [31.31, 5], [30, 20], [{left}, 20]]
[[cracks]]
points = [[27.0, 20.0], [27.0, 16.0]]
[joints]
friction_angle = 28.0
cohesion = 3.59e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "xy"
"""


def crack_near_surface(tmp_path, h: float = 0.35, left: float = 14.0):
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "scene.toml"
    path.write_text(CRACK_NEAR_SURFACE.format(h=h, left=left))
    scene = load_scene(path)
    problem, disc, _ = build(scene)
    return problem, disc, scene_law(scene, problem)


def test_crack_near_the_surface_settles_with_its_flipping_bonds_parted(tmp_path):
    problem, disc, law = crack_near_surface(tmp_path)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    assert r.iterations <= 30
    note = [w for w in r.solution.warnings if "their bond parted" in w]
    assert len(note) == 1 and "crack 0, x 27 to 27" in note[0]
    parted = np.asarray(r.point_law.cohesion) == 0.0
    assert 0 < parted.sum() < len(r.points)
    assert f"{int(parted.sum())} point(s) opened and closed again" in note[0]
    assert np.all(np.asarray(r.law.cohesion) == 3.59e3)      # the scene's law is kept
    # the settled state keeps the joint law (the parted points' friction-only one) exactly
    excess, scale = law_excess(r.points, r.state, r.slip_sign, r.jump, r.point_law)
    assert excess.max() <= 1e-6 * scale
    # the points that parted stand in the upper, barely compressed part of the crack
    assert r.points.xy[parted, 1].min() > 16.0


def test_without_parting_the_states_wander_and_the_error_claims_no_mechanism(tmp_path,
                                                                              monkeypatch):
    """The defect itself (the bonds never part): no cycle, no settled state in 30
    iterations; the error says the states still change and that slipping points prove no
    mechanism (it used to say the friction may not hold the bodies)."""
    monkeypatch.setattr(iteration, "PARTING_TURNS", 10**6)
    problem, disc, law = crack_near_surface(tmp_path)
    with pytest.raises(ContactError) as info:
        solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    err = info.value
    assert not isinstance(err, NoStaticEquilibrium)
    msg = str(err)
    assert "did not settle in 30 iterations" in msg
    assert "slipping points alone prove no mechanism" in msg
    assert "may not hold the bodies" not in msg


def test_an_iteration_that_settles_anyway_keeps_its_bonds(tmp_path):
    """Closer to the left rollers the faces are compressed: every point sticks at once, as
    before; nothing parts."""
    problem, disc, law = crack_near_surface(tmp_path, left=18.0)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    assert r.iterations == 1 and r.counts() == {"open": 0, "stick": len(r.points), "slip": 0}
    assert not any("parted" in w for w in r.solution.warnings)
    assert np.all(np.asarray(r.point_law.cohesion) == 3.59e3)


def test_a_bond_parts_after_two_openings_and_closings_only_where_there_is_one():
    law = joint_law(1e7, 0.5, 0.0, 30.0, 0.0, 0.0).at(
        np.full(4, -1), np.full(4, -1), np.zeros(4, int), np.zeros(4, int))
    turns = np.array([4, 3, 5, 4])
    weakened = np.array([False, False, False, True])
    assert not _parting(law, turns, weakened).any()           # no cohesion: nothing to part
    bonded = joint_law(1e7, 0.5, 0.0, 30.0, 1e3, 0.0).at(
        np.full(4, -1), np.full(4, -1), np.zeros(4, int), np.zeros(4, int))
    np.testing.assert_array_equal(_parting(bonded, turns, weakened), [True, False, True, False])
