"""The static stage's contact points and the dynamic stage's search sample body boundaries the
same way (pmm.contact.points.body_edges: the edges cut at the ends of the contacts, Gauss
points on every part), so the pairs the search finds at the start are the static points
themselves, with their weights, also at a block's corners, and a static equilibrium is
handed to the dynamic stage in balance up to the two models' difference (co-rotated strain,
contact at the current positions: second order, 5e-5 of the loads here, settled away in
three pseudo-steps), not out of balance at the corners by what an edge reaching past a corner
kept or lost (2.2e-2 of the loads when the search sampled whole edges).

Measured: outside7's block held by friction (phi 32 on 30 degrees): out of balance 5.5e-5 of
the loads at the hand-over, settled to 1.1e-10 moving a point 4.7e-8 m; the first step moves
the block's probe by 4e-16 m. The block held by cohesion (3 kPa, FS 1.34): out of balance
3.8e-4 at the hand-over (1.3e-2 when the two points whose bond the static stage parted had
it again in the dynamic stage; what remains: a static point slipping with its shear spring
below its limit, 9874 against 9568 Pa, that the dynamic start takes as sticking, 2 N on each
face), settled moving a point 3.2e-8 m; it then stands to 1e-15 m over 0.5 s.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import test_outside5_equilibrium as eq
from runner import run_scene
from test_outside7_incline import incline, with_cohesion

pytest.importorskip("petsc4py")


def built(text: str):
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.scene import parse_scene

    scene = parse_scene(tomllib.loads(text), "inc.toml")
    problem = problem_from_scene(scene)
    return scene, problem, discretize(problem, contact=True)


def test_the_search_finds_the_static_points_with_their_weights():
    """At the reference positions the pairs the search finds are the static points: the same
    positions and weights (both faces, half each), adding up to the 0.8 m base; and the parts
    of the body edges it samples add up to the bodies' perimeters."""
    from pmm.contact.motion import MovingContact
    from pmm.contact.points import body_contact_points

    scene, problem, disc = built(eq.incline(25.0, 35.0, 0.8, 0.4, 0.6))
    static = body_contact_points(problem, disc)
    moving = MovingContact(scene, problem, disc)
    zero = np.zeros(disc.n_dofs)
    moving.search(zero, zero)
    A = moving.active
    assert np.all(A.pairs.gap <= 1e-12)
    found = np.column_stack([moving.bnd.X[A.pairs.sample], A.points.weight])
    mine = np.column_stack([static.xy, static.weight])
    found = found[np.lexsort(found.T[::-1])]
    mine = mine[np.lexsort(mine.T[::-1])]
    assert found.shape == mine.shape
    np.testing.assert_allclose(found, mine, rtol=0, atol=1e-14)
    assert A.points.weight.sum() == pytest.approx(0.8, rel=1e-12)
    b = moving.bnd
    outer = b.edge_crack[b.edge] < 0
    perimeter = sum(body.exterior.length for body in problem.bodies)
    assert b.weight[outer].sum() == pytest.approx(perimeter, rel=1e-12)


def test_an_edge_is_cut_where_another_body_begins_and_ends_on_it():
    """split_where_touched: the parts in the edge's own order and orientation, exact ends, the
    touching ones on the other body's segments only (its own body's boundary is not
    another's), an edge shorter than tol whole (and not judged: a sliver)."""
    from pmm.fem.edges import Edges, split_where_touched

    xy = np.array([[[0.0, 0.0], [2.0, 0.0]], [[2.0, 1.0], [0.0, 1.0]],
                   [[0.0, 2.0], [2.0, 2.0]], [[5.0, 0.0], [5.0 + 1e-12, 0.0]]])
    edges = Edges(np.arange(4), xy)
    body = np.zeros(4, np.int64)
    segs = np.array([[1, 0, 0.5, 0.0, 1.5, 0.0],            # under edge 0
                     [1, 0, 0.5, 1.0, 1.0, 1.0], [1, 0, 1.0, 1.0, 1.5, 1.0],   # edge 1
                     [0, 0, 0.0, 2.0, 2.0, 2.0],            # edge 2's own body
                     [1, 0, 4.0, 0.0, 6.0, 0.0]])           # under the short edge
    parts, touching = split_where_touched(edges, body, segs, 1e-9)
    expect = [([0, 0], [0.5, 0], False), ([0.5, 0], [1.5, 0], True), ([1.5, 0], [2, 0], False),
              ([2, 1], [1.5, 1], False), ([1.5, 1], [1, 1], True), ([1, 1], [0.5, 1], True),
              ([0.5, 1], [0, 1], False), ([0, 2], [2, 2], False),
              ([5, 0], [5 + 1e-12, 0], False)]
    assert len(parts.piece) == len(expect)
    np.testing.assert_array_equal(parts.piece, [0, 0, 0, 1, 1, 1, 1, 2, 3])
    np.testing.assert_array_equal(parts.xy, np.array([[a, b] for a, b, _ in expect], float))
    np.testing.assert_array_equal(touching, [t for _, _, t in expect])


def first_step(tmp_path, text: str, name: str):
    """(summary, the probe's move in the first dynamic step, its largest move from the
    dynamic start) of ``text`` run from its static answer."""
    s = run_scene(tmp_path, text, name)
    rec = np.array([r["displacement"] for r in s["probes"]["b0"] if r["stage"] == "dynamic"])
    return s, float(np.hypot(*(rec[1] - rec[0]))), float(np.abs(rec - rec[0]).max())


def test_a_block_held_by_friction_is_handed_over_in_balance(tmp_path):
    """Out of balance at the hand-over by the models' difference only (measured 5.5e-5 of
    the loads; 2.2e-2 with whole edges in the search), settled by a tiny move (4.7e-8 m),
    and the first step moves the block by round-off (4e-16 m)."""
    text = incline(30.0, (32.0,), static=True, duration=0.05)
    s, move, most = first_step(tmp_path, text, "held")
    start = s["dynamic"]["start"]
    assert start["settled"] and start["out_of_balance_static"] < 2e-4
    assert start["largest_move"] < 1e-7
    assert move < 1e-12 and most < 1e-12


def test_a_block_held_by_cohesion_starts_where_the_static_stage_left_it(tmp_path):
    """The cohesion-held block (FS 1.34): its pairs at the slip limit at the hand-over (14 of
    36 slip in the static answer) keep their bonds while the start settles and while a step
    moves them by round-off, so it stands: the first step moves it by round-off (measured
    4e-16 m) and 0.05 s later it has not moved (before: the settling broke those bonds,
    did not settle, and the block slid 0.2 m in 0.5 s). Its two points whose bond the static
    stage parted start parted (measured: out of balance 3.8e-4 of the loads, settled moving a
    point 3.2e-8 m; with their bonds whole again 1.3e-2 and 5.1e-7 m)."""
    text = with_cohesion(incline(30.0, (20.0,), static=True, duration=0.05), 3.0e3)
    s, move, most = first_step(tmp_path, text, "coh")
    assert s["static"]["outcome"] == "stands" and s["dynamic"]["start"]["settled"]
    start = s["dynamic"]["start"]
    assert start["out_of_balance_static"] < 1e-3      # the parted bonds stay parted
    assert start["largest_move"] < 1e-7
    assert move < 1e-12 and most < 1e-12
