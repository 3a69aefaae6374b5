"""Run with mpirun -n 2: contact (closed and slipping faces) gives the one-rank answer."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.contact.iteration import solve_with_contact  # noqa: E402
from pmm.contact.law import joint_law  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402


def compressed_block(friction: float) -> Problem:
    """A block with an inclined closed crack under compression on top, rollers elsewhere."""
    body = body_polygon([(0.013, 0.017), (4.013, 0.017), (4.013, 4.017), (0.013, 4.017)])
    s = lambda x0, y0, x1, y1: np.array([[0, 0, x0, y0, x1, y1]], float)  # noqa: E731
    crack = np.array([[1.2, 1.4], [2.9, 2.4]])
    return Problem(h=0.2, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3)], cracks=[CrackData(crack)],
                   dirichlet=[Dirichlet(s(0.013, 0.017, 4.013, 0.017), "y"),
                              Dirichlet(s(0.013, 0.017, 0.013, 4.017), "x")],
                   neumann=[Neumann(s(0.013, 4.017, 4.013, 4.017), pressure=1e5),
                            Neumann(s(4.013, 0.017, 4.013, 4.017), pressure=4e4)])


def test_contact_on_two_ranks_equals_one_rank():
    apply_solver_options({})
    for friction in (40.0, 5.0):           # all stick; then slip along the crack
        problem = compressed_block(friction)
        disc = discretize(problem)
        law = joint_law(1e7, 0.2, 0.0, friction, 0.0, 0.0)
        par = solve_with_contact(problem, disc, PETSc.COMM_WORLD, law, 30)
        ser = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
        assert np.array_equal(par.state, ser.state)
        assert par.iterations == ser.iterations
        scale = np.abs(ser.solution.all_cover_u).max()
        assert np.abs(par.solution.all_cover_u - ser.solution.all_cover_u).max() <= 1e-10 * scale
        if friction < 10:
            assert np.any(ser.state == 2)  # some points slip
        else:
            assert np.all(ser.state == 1)
