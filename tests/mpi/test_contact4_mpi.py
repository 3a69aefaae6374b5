"""Run with mpirun -n 2: the open-close iteration with its KSP kept over its solves (one
symbolic factorization, numeric ones per iteration) and a second solve from the parted bonds
of the first (tests/test_contact4.py) give the one-rank answers: the same iterations, states
and parted points, the displacements to 1e-9."""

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


def _symbolic() -> int:
    return PETSc.Log.Event("MatLUFactorSym").getPerfInfo()["count"]


def test_kept_factorization_and_carried_bonds_on_two_ranks_equal_one_rank(tmp_path_factory):
    apply_solver_options({})
    PETSc.Log.begin()
    here = PETSc.COMM_WORLD.tompi4py().bcast(str(tmp_path_factory.mktemp("c4")))
    problem, disc, law = crack_near_surface(Path(here) / str(PETSc.COMM_WORLD.getRank()))
    s0 = _symbolic()
    par = solve_with_contact(problem, disc, PETSc.COMM_WORLD, law, 30)
    assert _symbolic() - s0 == 1 and par.iterations > 5
    ser = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, 30)
    assert par.iterations == ser.iterations
    assert np.array_equal(par.state, ser.state)
    assert np.array_equal(par.parted, ser.parted) and par.parted.any()
    scale = np.abs(ser.solution.all_cover_u).max()
    assert np.abs(par.solution.all_cover_u - ser.solution.all_cover_u).max() <= 1e-9 * scale
    # the next solve from the parted bonds: settled at once, on both
    again = [solve_with_contact(problem, disc, comm, law, 30, start=(ser.state, ser.slip_sign),
                                parted=ser.parted) for comm in (PETSc.COMM_WORLD, PETSc.COMM_SELF)]
    assert [a.iterations for a in again] == [1, 1]
    assert np.array_equal(again[0].state, again[1].state)
    assert np.array_equal(again[0].parted, ser.parted)
    assert (np.abs(again[0].solution.all_cover_u - again[1].solution.all_cover_u).max()
            <= 1e-9 * scale)
