"""Run with mpirun -n 2: the open-close iteration that parts flipping bonds (the dry tension
crack near the surface of tests/test_contact3.py) gives the one-rank answer: the same points
parted, the same states, the same iterations."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_contact3 import crack_near_surface  # noqa: E402

from pmm.contact.iteration import solve_with_contact  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402


def test_parted_bonds_on_two_ranks_equal_one_rank(tmp_path_factory):
    apply_solver_options({})
    here = PETSc.COMM_WORLD.tompi4py().bcast(str(tmp_path_factory.mktemp("c3")))
    problem, disc, law = crack_near_surface(Path(here) / str(PETSc.COMM_WORLD.getRank()))
    par = solve_with_contact(problem, disc, PETSc.COMM_WORLD, law, 30)
    ser = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    assert par.iterations == ser.iterations
    assert np.array_equal(par.state, ser.state)
    assert np.array_equal(par.point_law.cohesion, ser.point_law.cohesion)
    assert np.any(np.asarray(ser.point_law.cohesion) == 0.0)     # some bonds parted
    scale = np.abs(ser.solution.all_cover_u).max()
    assert np.abs(par.solution.all_cover_u - ser.solution.all_cover_u).max() <= 1e-9 * scale
