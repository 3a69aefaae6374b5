"""CG + GAMG set up for plane elasticity: run with mpirun -n 2 (also passes on one rank).

The matrix has block size 2 and the rigid-body motions of the covers as its near-null space,
so GAMG needs about as many iterations on 2 ranks as on 1.
"""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.static_assembly import assemble_static, owned_cover_xy  # noqa: E402
from pmm.problem import Dirichlet, MaterialData, Problem, body_polygon  # noqa: E402
from pmm.solvers.options import GAMG_DEFAULTS, ITERATIVE, choose_default_solver  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

SOLVER_KEYS = ("ksp_type", "pc_type", "pc_factor_mat_solver_type", *ITERATIVE, *GAMG_DEFAULTS)


def column(h: float = 0.25) -> Problem:
    """A 5 x 20 gravity column, bottom fixed, sides on rollers, off the grid nodes."""
    x0, y0, x1, y1 = 0.013, 0.017, 5.013, 20.017
    seg = lambda ax, ay, bx, by: np.array([[0.0, 0.0, ax, ay, bx, by]])  # noqa: E731
    return Problem(h=h, bodies=[body_polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])],
                   body_material=np.array([0]), materials=[MaterialData(30e6, 0.3, 20e3)],
                   plane="strain", dirichlet=[Dirichlet(seg(x0, y0, x1, y0), "xy"),
                                              Dirichlet(seg(x1, y0, x1, y1), "x"),
                                              Dirichlet(seg(x0, y1, x0, y0), "x")])


def use_gamg() -> None:
    opts = PETSc.Options()
    for key in SOLVER_KEYS:
        opts.delValue(key)
    opts.setValue("pc_type", "gamg")
    opts.setValue("ksp_type", "cg")
    opts.setValue("ksp_norm_type", "unpreconditioned")
    opts.setValue("ksp_rtol", "1e-10")
    assert choose_default_solver(1000, {}).startswith("as given")


def forget_solver() -> None:
    opts = PETSc.Options()
    for key in SOLVER_KEYS:
        opts.delValue(key)


def test_gamg_iterations_do_not_depend_on_the_ranks():
    problem = column()
    disc = discretize(problem)
    assert disc.n_dofs > 3000
    use_gamg()
    try:
        par = solve_static(problem, disc, PETSc.COMM_WORLD, gather_all=True)
        ser = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    finally:
        forget_solver()
    assert max(par.iterations, ser.iterations) <= 1.3 * min(par.iterations, ser.iterations)
    assert ser.iterations <= 50
    scale = np.abs(ser.all_cover_u).max()
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-7 * scale


def test_rigid_body_modes_attached():
    problem = column(0.5)
    disc = discretize(problem)
    for comm in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        assembly = assemble_static(problem, disc, comm)
        try:
            A = assembly.A
            assert A.getBlockSizes() == (2, 2)
            modes = A.getNearNullSpace().getVecs()
            assert len(modes) == 3
            V = np.stack([v.getArray() for v in modes], axis=1)          # owned rows
            xy = owned_cover_xy(disc, assembly.layout)
            rigid = np.stack([np.column_stack([np.ones(len(xy)), np.zeros(len(xy))]).ravel(),
                              np.column_stack([np.zeros(len(xy)), np.ones(len(xy))]).ravel(),
                              np.column_stack([-xy[:, 1], xy[:, 0]]).ravel()], axis=1)
            # the modes span the rigid motions: each is a combination of them, on every rank
            coef = comm.tompi4py().allreduce(V.T @ rigid)                # modes are orthonormal
            off = rigid - V @ coef
            worst = comm.tompi4py().allreduce(np.abs(off).max(initial=0.0), op=max_op())
            assert worst <= 1e-9 * np.abs(rigid).max()
        finally:
            assembly.destroy()


def max_op():
    from mpi4py import MPI
    return MPI.MAX
