"""Less memory per rank on several ranks: GAMG's distributed P^T A P formed all at once
(pmm.solvers.options.distributed_products) and the window's local covers not kept where
nothing re-cuts. Run with mpirun -n 2 (also passes on one rank)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.problem import CrackData  # noqa: E402
from pmm.solvers.options import GAMG_DISTRIBUTED_PRODUCTS, distributed_products  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

from test_solver_mpi import column, forget_solver, use_gamg  # noqa: E402


def _solve(problem, disc, comm, matptap: str | None):
    opts = PETSc.Options()
    use_gamg()
    if matptap is not None:
        opts.setValue("matptap_via", matptap)
    try:
        return solve_static(problem, disc, comm, gather_all=True)
    finally:
        forget_solver()
        opts.delValue("matptap_via")


def test_all_at_once_products_change_nothing_in_the_solve():
    problem = column()
    disc = discretize(problem)
    opts = PETSc.Options()
    default = _solve(problem, disc, PETSc.COMM_WORLD, None)
    for key in GAMG_DISTRIBUTED_PRODUCTS:
        assert not opts.hasName(key)            # only while the distributed set-up runs
    # PETSc's default on several ranks ("nonscalable" is refused by the serial product)
    petsc = _solve(problem, disc, PETSc.COMM_WORLD,
                   "nonscalable" if PETSc.COMM_WORLD.getSize() > 1 else "scalable")
    serial = _solve(problem, disc, PETSc.COMM_SELF, None)   # the option would fail there
    assert default.iterations == petsc.iterations <= 50
    assert max(default.iterations, serial.iterations) <= 1.3 * min(default.iterations,
                                                                   serial.iterations)
    scale = np.abs(petsc.all_cover_u).max()
    assert np.abs(default.all_cover_u - petsc.all_cover_u).max() <= 1e-12 * scale
    assert np.abs(default.all_cover_u - serial.all_cover_u).max() <= 1e-7 * scale


def test_the_users_choice_of_product_stands():
    problem = column(0.5)
    disc = discretize(problem)
    sol = _solve(problem, disc, PETSc.COMM_WORLD, "scalable")
    assert sol.iterations <= 50
    assert not PETSc.Options().hasName("matptap_via")


def test_window_covers_kept_only_where_a_recut_or_contact_can_ask():
    if PETSc.COMM_WORLD.getSize() == 1:
        return                                  # one rank: no Split
    plain = discretize(column(0.5), PETSc.COMM_WORLD.tompi4py())
    assert plain.split.window_covers is None and plain.split.window_pieces is None
    cracked = replace(column(0.5), cracks=[CrackData(np.array([[1.0, 9.0], [3.0, 11.0]]))])
    disc = discretize(cracked, PETSc.COMM_WORLD.tompi4py())
    assert disc.split.window_covers is not None
    assert len(disc.split.window_covers.piece_covers) == len(disc.split.window_pieces)


def test_the_products_are_asked_for_only_within_a_distributed_gamg_set_up():
    opts = PETSc.Options()
    ksp = PETSc.KSP().create(comm=PETSc.COMM_WORLD)
    try:
        ksp.getPC().setType("gamg")
        with distributed_products(ksp):
            inside = {k: opts.getString(k) if opts.hasName(k) else None
                      for k in GAMG_DISTRIBUTED_PRODUCTS}
        several = PETSc.COMM_WORLD.getSize() > 1
        assert inside == (GAMG_DISTRIBUTED_PRODUCTS if several
                          else dict.fromkeys(GAMG_DISTRIBUTED_PRODUCTS))
        assert not any(opts.hasName(k) for k in GAMG_DISTRIBUTED_PRODUCTS)
    finally:
        ksp.destroy()
