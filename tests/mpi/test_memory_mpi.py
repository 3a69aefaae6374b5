"""GAMG with pmm's default of freeing the coarse products' intermediate data
(pmm.solvers.options.GAMG_PRODUCTS): the same iterations and answer as PETSc's default, which
keeps it, on 2 ranks and on one. Run with mpirun -n 2 (also passes on one rank)."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.solvers.options import (GAMG_DEFAULTS, GAMG_PRODUCTS, ITERATIVE,  # noqa: E402
                                 choose_default_solver)
from pmm.solvers.static import solve_static  # noqa: E402

from test_solver_mpi import column  # noqa: E402

KEYS = ("pc_factor_mat_solver_type", *ITERATIVE, *GAMG_DEFAULTS, *GAMG_PRODUCTS)


def solve(problem, disc, comm, clear: str):
    opts = PETSc.Options()
    for key in KEYS:
        opts.delValue(key)
    opts.setValue("mat_product_clear", clear)
    try:
        assert "GAMG" in choose_default_solver(10**6, {})
        return solve_static(problem, disc, comm, gather_all=True)
    finally:
        for key in KEYS:
            opts.delValue(key)


def test_freeing_the_products_changes_nothing_in_the_solve():
    problem = column()
    disc = discretize(problem)
    for comm in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        kept = solve(problem, disc, comm, "0")
        freed = solve(problem, disc, comm, "1")
        assert freed.iterations == kept.iterations <= 50
        scale = np.abs(kept.all_cover_u).max()
        assert np.abs(freed.all_cover_u - kept.all_cover_u).max() <= 1e-12 * scale
