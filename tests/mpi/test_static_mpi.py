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


def test_ghost_penalty_pairs_on_two_ranks_equal_one_rank():
    """A column whose top sits 1e-4 h above a grid row: slivers on weak covers, tied to their
    neighbours by ghost-penalty pairs that may cross the ranks' boundary."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import test_elasticity as te

    apply_solver_options({})
    problem = te.sliver_column(te.sliver_origin("top+", 1e-4))
    disc = discretize(problem)
    assert len(disc.ghost) > 0
    par = solve_static(problem, disc, PETSc.COMM_WORLD, gather_all=True)
    ser = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    scale = np.abs(ser.all_cover_u).max()
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-10 * scale
