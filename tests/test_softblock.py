"""A soft block (E = 2e7) at rest on a stiff incline (E = 5e9, 35 degrees, phi = 40: it must
stay, BENCHMARKS 10) stays when the dynamic stage starts from its static equilibrium.

Three things kicked it off (0.178 m in 0.5 s, +569 J in the first step): the static stage
sampled the interface on the incline's edges only, so the block's corner over a longer edge
of the incline was held by no point and sank 4e-6 m into it, which the dynamic stage's
springs (both faces sampled) pushed back at once (out of balance 6.93 x the loads); the
automatic penalty, 100 x the stiffer body's E / h, 25 000 x the block's, left the start out
of balance by 1 % on second-order geometry alone; and the start's settling judged the
rotation correction against 1e-10 of the loads, below the solves' round-off under that
stiffness contrast (it stalled at 1.1e-10 for 30 iterations and gave up with a warning).
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from test_outside2 import history, incline, run, slid

pytest.importorskip("petsc4py")

E_BASE, E_BLOCK, H = 5.0e9, 2.0e7, 0.25


def soft_block(penalty: float = 0.0) -> str:
    """The block at rest on the incline, static stage then 0.5 s of dynamics."""
    text = incline(35.0, 40.0).replace("static = false\n", "")
    return text + (f"\n[contact]\npenalty = {penalty!r}\n" if penalty else "")


def built(text: str):
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.scene import parse_scene

    scene = parse_scene(tomllib.loads(text), "soft.toml")
    problem = problem_from_scene(scene)
    return scene, problem, discretize(problem, contact=True)


# -- the law ---------------------------------------------------------------------------------

def test_the_automatic_penalty_of_a_pair_of_faces_is_the_softer_bodys():
    from pmm.contact.law import joint_law

    law = joint_law(E_BASE, H, 0.0, 40.0, 0.0, 0.0, bodies=2, body_young=[E_BASE, E_BLOCK])
    assert law.k_n == pytest.approx(100 * E_BASE / H)         # the stiffest body's, as before
    k = law.penalty(np.array([0, 0, 1]), np.array([0, 1, 1]))
    np.testing.assert_allclose(k, 100 * np.array([E_BASE, E_BLOCK, E_BLOCK]) / H, rtol=1e-15)
    at = law.at(np.array([-1, 0]), np.array([-1, 0]), np.array([0, 0]), np.array([1, 0]))
    np.testing.assert_allclose(at.k_n, 100 * np.array([E_BLOCK, E_BASE]) / H, rtol=1e-15)
    np.testing.assert_allclose(at.k_s, 0.4 * at.k_n, rtol=1e-15)
    given = joint_law(E_BASE, H, 3.0e10, 40.0, 0.0, 0.0, bodies=2,
                      body_young=[E_BASE, E_BLOCK])        # a penalty the scene gives: everywhere
    np.testing.assert_array_equal(given.penalty(np.array([0, 1]), np.array([1, 1])), 3.0e10)


def test_both_stages_give_the_soft_blocks_springs_its_own_penalty():
    from pmm.contact.iteration import contact_points, scene_law
    from pmm.contact.motion import MovingContact

    scene, problem, disc = built(soft_block())
    points = contact_points(problem, disc)
    law = scene_law(scene, problem).at_points(points, disc.pieces.body)
    np.testing.assert_allclose(law.k_n, 100 * E_BLOCK / H, rtol=1e-15)
    moving = MovingContact(scene, problem, disc)
    zero = np.zeros(disc.n_dofs)
    moving.search(zero, zero)
    assert len(moving.active.k_n) > 0
    np.testing.assert_allclose(moving.active.k_n, 100 * E_BLOCK / H, rtol=1e-15)
    np.testing.assert_allclose(moving.active.k_s, 40 * E_BLOCK / H, rtol=1e-15)


# -- the static stage's points -----------------------------------------------------------------

def test_the_static_interface_is_sampled_on_both_faces_and_oriented_from_the_incline():
    """Every point between the bodies goes from the incline (body 0) to the block along the
    incline's outward normal; the block's own samples reach its corners (the incline's edge
    under the lower corner reaches past it, and its outer Gauss point finds no block), and the
    two faces' halves add up to about the block's length."""
    from pmm.contact.points import body_contact_points

    _, problem, disc = built(soft_block())
    p = body_contact_points(problem, disc)
    body = disc.pieces.body
    assert np.all(body[p.piece_a] == 0) and np.all(body[p.piece_b] == 1)
    a = np.radians(35.0)
    np.testing.assert_allclose(p.normal, np.tile([-np.sin(a), np.cos(a)], (len(p), 1)),
                               atol=1e-12)
    corner = np.asarray(tomllib.loads(soft_block())["bodies"][1]["boundary"][0])
    along = (p.xy - corner) @ [np.cos(a), np.sin(a)]
    assert along.min() < 0.02 * 0.8                     # the block's first Gauss point: 0.014 m
    assert np.sum(p.weight) == pytest.approx(0.8, rel=0.1)


# -- the run ---------------------------------------------------------------------------------

def test_the_soft_block_starts_in_balance_and_stays(tmp_path):
    """The start is out of balance by 1.2e-4 of the loads (was 6.93), settled in a few
    pseudo-steps, without a warning; the block moves by round-off (measured 9e-15 m; the
    static stage's elastic offset is 1.3e-4 m)."""
    s = run(tmp_path, soft_block(), "soft")
    assert s["static"]["outcome"] == "stands"
    start = s["dynamic"]["start"]
    assert start["out_of_balance_static"] < 1e-3
    assert start["settled"] and start["out_of_balance"] < 1e-9
    assert s["warnings"] == []
    d = slid(history(s, "c"), 35.0)
    assert np.abs(d - d[0]).max() < 1e-8


@pytest.mark.parametrize("factor", [10.0, 25000.0], ids=["10-E-soft", "the-stiff-bodys"])
def test_the_start_settles_on_round_off_with_a_stiffer_or_softer_penalty(tmp_path, factor):
    """With k_n = 10 x the block's E / h, or 25 000 x (the old automatic value, 100 x the
    incline's), the start settles too: the rotation correction's change stands at 1.1e-10 of
    the loads, round-off, which the settling no longer waits on for 30 iterations."""
    s = run(tmp_path, soft_block(factor * E_BLOCK / H), "pen")
    start = s["dynamic"]["start"]
    assert start["settled"], s["warnings"]
    assert start["out_of_balance"] < 1e-8
    assert s["warnings"] == []
    d = slid(history(s, "c"), 35.0)
    assert np.abs(d - d[0]).max() < 1e-8
