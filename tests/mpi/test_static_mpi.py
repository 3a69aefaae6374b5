"""Run with mpirun -n 2: the distributed solve equals the one-rank solve on every piece."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.problem import CrackData, Dirichlet, MaterialData, Problem, body_polygon  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402


def slope_problem(h: float = 0.7) -> Problem:
    body = body_polygon([(0, 0), (60, 0), (60, 5), (38.66, 5), (30, 20), (0, 20)])
    seg = np.array([[0, 0, 0, 0, 60, 0], [0, 0, 0, 0, 0, 20]], float)
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(71.82e6, 0.3, 23.6e3)],
                   cracks=[CrackData(np.array([[27.0, 20.0], [27.0, 18.0]]), 0.0, True)],
                   water_level=20.0, dirichlet=[Dirichlet(seg, "xy")])


def test_distributed_equals_serial():
    apply_solver_options({})
    problem = slope_problem()
    disc = discretize(problem)
    par = solve_static(problem, disc, PETSc.COMM_WORLD)
    ser = solve_static(problem, disc, PETSc.COMM_SELF)
    pu_par = par.piece_u()
    pu_ser = ser.piece_u()[par.layout.pieces]
    scale = np.abs(ser.piece_u()).max()
    assert np.abs(pu_par - pu_ser).max() <= 1e-10 * scale
    comm = PETSc.COMM_WORLD.tompi4py()
    owned = comm.allreduce(len(par.layout.pieces))
    assert owned == len(disc.pieces)              # every piece is owned by exactly one rank
    if comm.size > 1:
        assert len(par.layout.pieces) < len(disc.pieces)
