"""GAMG's smoothed-aggregation eigenvalue estimate by CG (pmm.solvers.options.GAMG_DEFAULTS):
put in whenever pc_type is gamg, below what the user set, looked up by PETSc, and the solve
ends with the same answer as with PETSc's GMRES estimate, in no more iterations (fewer vectors alive at
once in the set-up: docs/scaling.md)."""

from __future__ import annotations

import numpy as np
import pytest
from petsc4py import PETSc

from pmm.discretize import discretize
from pmm.solvers.options import GAMG_DEFAULTS, choose_default_solver, unused_options
from pmm.solvers.static import solve_static

from mpi.test_solver_mpi import SOLVER_KEYS, column, forget_solver, use_gamg

KEY = "pc_gamg_esteig_ksp_type"


@pytest.fixture
def clean():
    opts = PETSc.Options()
    saved = {k: opts.getString(k) for k in SOLVER_KEYS if opts.hasName(k)}
    forget_solver()
    yield opts
    forget_solver()
    for k, v in saved.items():
        opts.setValue(k, v)


def test_the_estimate_by_cg_is_a_gamg_default(clean):
    assert GAMG_DEFAULTS[KEY] == "cg"
    assert "GAMG" in choose_default_solver(10**6, {})
    assert clean.getString(KEY) == "cg"


def test_the_users_estimate_stands(clean):
    clean.setValue(KEY, "gmres")
    choose_default_solver(10**6, {})
    assert clean.getString(KEY) == "gmres"
    forget_solver()
    choose_default_solver(10**6, {KEY: "gmres"})      # the scene's [solver] table
    assert not clean.hasName(KEY)


def test_no_estimate_option_without_gamg(clean):
    choose_default_solver(1000, {})                   # direct
    assert not clean.hasName(KEY)


def _solve(problem, disc, estimate: str):
    use_gamg()
    PETSc.Options().setValue(KEY, estimate)
    try:
        sol = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
        left = unused_options()
    finally:
        forget_solver()
    return sol, left


def test_cg_estimate_changes_nothing_in_the_solve(clean):
    problem = column(0.5)
    disc = discretize(problem)
    cg, left = _solve(problem, disc, "cg")
    if left is not None:
        assert KEY not in left                        # GAMG read it
    gmres, _ = _solve(problem, disc, "gmres")
    assert cg.iterations <= gmres.iterations + 1 and cg.iterations <= 50
    assert cg.residual <= 1e-9 and gmres.residual <= 1e-9
    scale = np.abs(gmres.all_cover_u).max()
    assert np.abs(cg.all_cover_u - gmres.all_cover_u).max() <= 1e-8 * scale
