"""The static open-close iteration (contact4): the factorization's symbolic phase is done once
per open-close iteration (its solves share one nonzero pattern).

The scene with bonds that part is the dry tension crack near the surface of
tests/test_contact3.py (the slope cut to x 14-40 m, h 0.35)."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.contact import iteration
from pmm.contact.iteration import solve_with_contact
from pmm.contact.points import ContactPoints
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


@pytest.fixture(scope="module")
def near_surface(tmp_path_factory):
    problem, disc, law = crack_near_surface(tmp_path_factory.mktemp("c4"))
    return problem, disc, law, solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)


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
    scale = np.abs(fresh.solution.all_cover_u).max()
    assert np.abs(fresh.solution.all_cover_u - kept.solution.all_cover_u).max() <= 1e-9 * scale
