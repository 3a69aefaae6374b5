"""Run with mpirun -n 2: the parts a crack cuts off and whether supports hold them
(pmm.mechanisms.cut_off_parts) are the same on the geometry shared over the ranks (each rank
its window, with contact) as on the whole one."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.mechanisms import cut_off_parts  # noqa: E402
from pmm.problem import CrackData, Dirichlet, MaterialData, Problem, body_polygon  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


@pytest.mark.skipif(MPI.COMM_WORLD.size < 2, reason="needs at least 2 MPI ranks")
def test_cut_off_parts_on_windows_equal_the_whole():
    comm = MPI.COMM_WORLD
    body = body_polygon([(0, 0), (4, 0), (4, 4), (0, 4)])
    bottom = np.array([[0, 0, 0.0, 0.0, 4.0, 0.0]])
    left_top = np.array([[0, 0, 0.0, 3.0, 0.0, 4.0]])
    for fixes in (("xy", "x"), ("xy", "xy")):
        problem = Problem(h=0.25, bodies=[body], body_material=np.array([0]),
                          materials=[MaterialData(1e7, 0.3, 2e4)],
                          cracks=[CrackData(np.array([[0.0, 2.01], [4.0, 2.01]]))],
                          dirichlet=[Dirichlet(bottom, fixes[0]), Dirichlet(left_top, fixes[1])])
        shared = discretize(problem, comm, contact=True)
        assert shared.split is not None
        got = cut_off_parts(shared, list(fixes))
        want = cut_off_parts(discretize(problem), list(fixes))
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
        assert bool((got[0] & ~got[1]).any()) is (fixes[1] == "x")
