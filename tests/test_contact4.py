"""The static open-close iteration (contact4): a parted bond stays parted in the later solves
of the static stage, and the factorization's symbolic phase is done once per open-close
iteration (its solves share one nonzero pattern).

The scene with bonds that part is the dry tension crack near the surface of
tests/test_contact3.py (the slope cut to x 14-40 m, h 0.35)."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.contact import iteration
from pmm.contact.iteration import solve_with_contact
from pmm.contact.points import ContactPoints
from pmm.contact.warm import carried_parted
from pmm.solvers.static import KeptSolver

from test_contact3 import crack_near_surface

PETSc = pytest.importorskip("petsc4py.PETSc")


def points(xy, normal, crack, weight=None) -> ContactPoints:
    m = len(xy)
    rng = np.random.default_rng(7)
    phi_a, phi_b = rng.dirichlet(np.ones(3), m), rng.dirichlet(np.ones(3), m)
    return ContactPoints(xy=np.asarray(xy, float), piece_a=np.arange(m), piece_b=np.arange(m),
                         phi_a=phi_a, phi_b=phi_b, normal=np.asarray(normal, float),
                         weight=np.ones(m) if weight is None else np.asarray(weight, float),
                         crack=np.asarray(crack))


# -- 1: parted bonds carried ------------------------------------------------------------------

def test_parted_bonds_are_carried_by_the_points_identity():
    """Same point (place, normal, crack): carried; a point a re-cut moved along its old
    point's face (within half its length, facing the same way): carried; a point beyond that
    span, off the old face's line (a new, kinked segment), facing the other way, or between
    bodies with no same point: bonded."""
    h = 0.1
    old = points([[0.0, 0.0], [0.0, 1.0], [5.0, 5.0]], [[1, 0], [1, 0], [0, 1]], [0, 0, -1],
                 weight=[0.2, 0.2, 0.2])
    parted = np.array([True, False, True])
    new = points([[0.0, 0.0], [0.0, 1.0], [0.0, 0.05], [0.0, -0.15], [0.02, -0.09],
                  [0.0, -0.05], [5.0, 5.0], [5.0, 5.05]],
                 [[1, 0], [1, 0], [1, 0], [1, 0], [0.98, 0.2], [-1, 0], [0, 1], [0, 1]],
                 [0, 0, 0, 0, 0, 0, -1, -1])
    got = carried_parted(old, parted, new, h)
    # the same point; the same, not parted; moved on its face; beyond its span; on a kinked
    # segment; the other face; the same between bodies; a new point between bodies
    assert got.tolist() == [True, False, True, False, False, False, True, False]
    assert not carried_parted(old, parted, points([], np.zeros((0, 2)), []), h).any()


@pytest.fixture(scope="module")
def near_surface(tmp_path_factory):
    problem, disc, law = crack_near_surface(tmp_path_factory.mktemp("c4"))
    return problem, disc, law, solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)


def test_a_solve_from_the_parted_bonds_does_not_part_them_again(near_surface):
    """The next solve starts from the settled states with the parted bonds: at the same load it
    settles at once, in the same answer, and warns of nothing new. With the bonds whole again
    (as before) the same states flip again: 17 iterations, and bonds part anew."""
    problem, disc, law, r = near_surface
    assert r.parted.sum() > 0
    np.testing.assert_array_equal(r.parted, np.asarray(r.point_law.cohesion) == 0.0)
    again = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30,
                               start=(r.state, r.slip_sign), parted=r.parted)
    assert again.iterations == 1
    np.testing.assert_array_equal(again.state, r.state)
    np.testing.assert_array_equal(again.parted, r.parted)
    assert np.abs(again.jump - r.jump).max() <= 1e-9 * np.abs(r.jump).max()
    assert not any("parted" in w for w in again.solution.warnings)
    healed = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30,
                                start=(r.state, r.slip_sign))
    assert healed.iterations > 5
    assert any("their bond parted" in w for w in healed.solution.warnings)


def test_parted_bonds_only_part_points_with_a_bond(near_surface):
    """A parted set given for a joint without cohesion or tensile strength changes nothing
    (nothing to lose) and is not reported as parted."""
    problem, disc, law, r = near_surface
    from dataclasses import replace
    frictional = replace(law, cohesion=0.0)
    fresh = solve_with_contact(problem, disc, PETSc.COMM_SELF, frictional, 30)
    given = solve_with_contact(problem, disc, PETSc.COMM_SELF, frictional, 30,
                               parted=np.ones(len(r.points), bool))
    assert not given.parted.any() and given.iterations == fresh.iterations
    np.testing.assert_array_equal(given.state, fresh.state)


# -- 2: one symbolic factorization per open-close iteration -----------------------------------

class FreshSolver(KeptSolver):
    """A new KSP at every solve (what the open-close iteration did before)."""

    def ksp_for(self, comm, A):
        self.destroy()
        return super().ksp_for(comm, A)


def _factorizations() -> dict[str, int]:
    return {name: PETSc.Log.Event(name).getPerfInfo()["count"]
            for name in ("MatLUFactorSym", "MatLUFactorNum")}


def test_the_iteration_factors_symbolically_once_with_the_same_answer(near_surface, monkeypatch):
    """The open-close iteration's solves share one nonzero pattern: one symbolic factorization
    and one numeric one per iteration (it was one of each per iteration), and the answer of a
    new KSP at every solve to round-off."""
    problem, disc, law, r = near_surface
    PETSc.Log.begin()
    before = _factorizations()
    kept = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    after = _factorizations()
    assert after["MatLUFactorSym"] - before["MatLUFactorSym"] == 1
    assert after["MatLUFactorNum"] - before["MatLUFactorNum"] == kept.iterations > 5
    monkeypatch.setattr(iteration, "KeptSolver", FreshSolver)
    fresh = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    assert _factorizations()["MatLUFactorSym"] - after["MatLUFactorSym"] == fresh.iterations
    assert fresh.iterations == kept.iterations
    np.testing.assert_array_equal(fresh.state, kept.state)
    np.testing.assert_array_equal(fresh.parted, kept.parted)
    scale = np.abs(fresh.solution.all_cover_u).max()
    assert np.abs(fresh.solution.all_cover_u - kept.solution.all_cover_u).max() <= 1e-9 * scale
