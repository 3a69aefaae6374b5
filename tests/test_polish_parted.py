"""A bond that parted in the static stage stays parted in the dynamic stage.

The static stage parts the bond of a point that opens and closes again PARTING_TURNS times
(pmm.contact.iteration) and keeps it parted in its later solves (pmm.contact.warm
carried_parted). The dynamic stage gave every pair that touches at its start its cohesion and
tensile strength again: a broken bond healed. Now the static solve the dynamic stage starts
from hands its parted points over (StaticStage.parted_start), and the search's sample points
on their faces (both faces of a crack: the static stage samples one) start with friction only
(MovingContact.inherit_parted, pmm.contact.warm.parted_samples).
"""

from __future__ import annotations

import numpy as np
import pytest

PETSc = pytest.importorskip("petsc4py.PETSc")


def test_the_parted_points_of_a_static_solve_mark_the_samples_of_both_faces(tmp_path):
    """The dry tension crack near the surface of test_contact3 parts 21 bonds in its static
    solve: 42 sample points of the dynamic stage's search (two faces) stand on them, each
    within half the length its point stood for, and no sample away from them."""
    from test_contact3 import crack_near_surface

    from pmm.contact.iteration import solve_with_contact
    from pmm.contact.search import boundary
    from pmm.contact.warm import parted_samples
    from pmm.static_stage import parted_points

    problem, disc, law = crack_near_surface(tmp_path)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    n_parted = int(r.parted.sum())
    assert n_parted > 0
    pts, mask = parted_points(r)
    assert len(pts) == n_parted and mask.all()
    b = boundary(problem, disc)
    d = b.edge_X[b.edge, 1] - b.edge_X[b.edge, 0]
    n = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    on = parted_samples(pts, mask, b.X, n, b.edge_crack[b.edge], problem.h)
    assert on.sum() == 2 * n_parted
    # each static parted point has one sample of each face on it
    dist = np.linalg.norm(b.X[on][:, None] - pts.xy[None], axis=2)
    nearest = np.argmin(dist, axis=1)
    assert np.all(np.bincount(nearest, minlength=n_parted) == 2)
    facing = np.einsum("sk,sk->s", n[on], pts.normal[nearest])
    assert sorted(np.sign(facing).tolist()) == [-1.0] * n_parted + [1.0] * n_parted
    # points whose bond holds mark nothing
    assert not parted_samples(pts, np.zeros(len(pts), bool), b.X, n,
                              b.edge_crack[b.edge], problem.h).any()


def block_on_incline(tmp_path):
    """The block of test_outside2's incline (35 degrees, friction 20 degrees) bonded by a
    cohesion of 10 kPa: the friction alone does not hold it, the bond does."""
    import tomllib

    from test_outside2 import incline

    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.scene import parse_scene

    text = incline(35.0, 20.0).replace("friction_angle = 20.0\n",
                                       "friction_angle = 20.0\ncohesion = 1.0e4\n")
    assert "cohesion = 1.0e4" in text
    scene = parse_scene(tomllib.loads(text), str(tmp_path / "inc.toml"))
    problem = problem_from_scene(scene)
    return scene, problem, discretize(problem, contact=True)


def test_the_dynamic_stage_starts_with_the_parted_bonds_parted(tmp_path):
    """The static contact points between block and incline, all parted: the dynamic stage's
    pairs there start with no cohesion (and stay so: they are not strong); without the
    hand-over (or with nothing parted) every touching pair has the 10 kPa."""
    from pmm.contact.iteration import contact_points
    from pmm.contact.motion import REACH_MIN, MovingContact

    scene, problem, disc = block_on_incline(tmp_path)
    points = contact_points(problem, disc)
    assert len(points) > 0 and np.all(points.crack == -1)
    zero = np.zeros(disc.n_dofs)
    cohesion = {}
    for case, parted in (("none handed over", None),
                         ("none parted", np.zeros(len(points), bool)),
                         ("all parted", np.ones(len(points), bool)),
                         ("lower half parted", points.xy[:, 0] < np.median(points.xy[:, 0]))):
        moving = MovingContact(scene, problem, disc)
        moving.inherit_parted(points if parted is not None else None, parted)
        moving.search(zero, zero)
        A = moving.active
        touch = A.g0n <= REACH_MIN * problem.h       # the pairs that start strong
        assert touch.sum() >= len(points) // 2
        cohesion[case] = (A.cohesion[touch], A.points.xy[touch], moving.strong)
    for case in ("none handed over", "none parted"):
        assert np.all(cohesion[case][0] == 1.0e4)
    assert np.all(cohesion["all parted"][0] == 0.0) and not cohesion["all parted"][2].any()
    c, xy, _ = cohesion["lower half parted"]
    cut = np.median(points.xy[:, 0])
    lo, hi = np.min(points.xy[:, 0]), np.max(points.xy[:, 0])
    clear = (xy[:, 0] < cut - 0.3 * (cut - lo)) | (xy[:, 0] > cut + 0.3 * (hi - cut))
    assert np.all(c[clear & (xy[:, 0] < cut)] == 0.0)
    assert np.all(c[clear & (xy[:, 0] > cut)] == 1.0e4)
