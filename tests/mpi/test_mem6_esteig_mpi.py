"""GAMG with pmm's defaults, the smoothed aggregation's eigenvalue estimate by CG included
(pmm.solvers.options.GAMG_DEFAULTS): as many iterations on 2 ranks as on one (within 1.3x, at
most 50) and the same answer, and the same answer as with PETSc's GMRES estimate. Run with
mpirun -n 2 (also passes on one rank)."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.solvers.options import choose_default_solver  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

from test_solver_mpi import column, forget_solver  # noqa: E402

KEY = "pc_gamg_esteig_ksp_type"


def _solve(problem, disc, comm, estimate: str | None):
    forget_solver()
    opts = PETSc.Options()
    if estimate is not None:
        opts.setValue(KEY, estimate)
    try:
        assert "GAMG" in choose_default_solver(10**6, {})
        assert opts.getString(KEY) == (estimate or "cg")
        return solve_static(problem, disc, comm, gather_all=True)
    finally:
        forget_solver()
        opts.delValue(KEY)


def test_cg_estimate_iterations_do_not_depend_on_the_ranks():
    problem = column()
    disc = discretize(problem)
    par = _solve(problem, disc, PETSc.COMM_WORLD, None)
    ser = _solve(problem, disc, PETSc.COMM_SELF, None)
    gmres = _solve(problem, disc, PETSc.COMM_WORLD, "gmres")
    assert max(par.iterations, ser.iterations) <= 1.3 * min(par.iterations, ser.iterations)
    assert max(par.iterations, ser.iterations) <= 50
    assert par.iterations <= gmres.iterations + 1
    scale = np.abs(ser.all_cover_u).max()
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-7 * scale
    assert np.abs(par.all_cover_u - gmres.all_cover_u).max() <= 1e-7 * scale
