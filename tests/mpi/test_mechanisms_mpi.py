"""Run with mpirun -n 2: the rigid-motion test decides the same on every rank; an undriven free
motion is removed the same way on two ranks as on one; a driven one raises on every rank."""

from __future__ import annotations

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.problem import Dirichlet, MaterialData, Neumann, Problem, body_polygon  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import NoStaticEquilibrium, solve_static  # noqa: E402


def on_rollers(push: float) -> Problem:
    """A block under its weight on y rollers along its base; ``push`` Pa on its left side."""
    body = body_polygon([(0.03, 0.02), (6.03, 0.02), (6.03, 4.02), (0.03, 4.02)])
    s = lambda x0, y0, x1, y1: np.array([[0, 0, x0, y0, x1, y1]], float)  # noqa: E731
    loads = [Neumann(s(0.03, 0.02, 0.03, 4.02), traction=(push, 0.0))] if push else []
    return Problem(h=0.5, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3, 2e4)],
                   dirichlet=[Dirichlet(s(0.03, 0.02, 6.03, 0.02), "y")], neumann=loads,
                   body_names=("domain",))


def test_undriven_free_motion_same_on_two_ranks():
    apply_solver_options({})
    problem = on_rollers(0.0)
    disc = discretize(problem)
    par = solve_static(problem, disc, PETSc.COMM_WORLD, gather_all=True)
    ser = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    assert par.warnings == ser.warnings and "free to move in x" in par.warnings[0]
    scale = np.abs(ser.all_cover_u).max()
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-10 * scale
    assert abs(ser.all_cover_u[:, 0].mean()) <= 1e-12 * scale     # zero mean x motion


def test_driven_free_motion_raises_on_every_rank():
    apply_solver_options({})
    problem = on_rollers(1.0)
    disc = discretize(problem)
    with pytest.raises(NoStaticEquilibrium, match="body 'domain' is free to move in x") as info:
        solve_static(problem, disc, PETSc.COMM_WORLD)
    assert info.value.motions == ["body 'domain' is free to move in x (pushed towards +x)"]
    comm = PETSc.COMM_WORLD.tompi4py()
    assert comm.allgather(str(info.value)) == [str(info.value)] * comm.size
