"""Run with mpirun -n 2: the node on a crack tip (pmm.geometry.tipnodes) over the ranks. A crack
grows upwards through the rows where the ranks' strips meet, its tip's node moving with it: the
windows stay one rank's geometry (pieces, covers, faces), the reshaped triangles included, and
the solutions equal one rank's."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_dist_cracks_mpi as tdc  # noqa: E402
import test_parallel_events as tpe  # noqa: E402

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.geometry.pieces import strip_of  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


def rising_crack():
    """pulled_plate with a crack from the left edge's middle, to be grown upwards."""
    plate = tpe.pulled_plate()
    crack = replace(plate.cracks[0], points=np.array([[-1.0, -1.2], [-0.93, -0.6]]))
    return replace(plate, cracks=[crack])


@two_ranks
def test_tip_node_moving_across_the_ranks_gives_one_rank_answers():
    apply_solver_options({})
    problem = rising_crack()
    full, shared = discretize(problem), discretize(problem, MPI)
    on_both = False
    for to in [None, (-0.88, -0.1), (-0.86, 0.3), (-0.8, 0.8)]:
        if to is not None:
            problem, seg = tpe.grown(problem, to)
            full, _ = rediscretize(problem, full, [seg])
            shared, _ = rediscretize(problem, shared, [seg])
        assert shared.grid == full.grid and len(full.grid.moved) == 2
        at = tdc.check_geometry(full, shared)
        # the tips' reshaped triangles the rank owns
        own = shared.split.owned
        mine = np.isin(shared.pieces.tri[own], full.grid.moved_triangles).any()
        on_both |= bool(MPI.allreduce(int(mine)) == MPI.size)
        ser = solve_static(problem, full, PETSc.COMM_SELF, gather_all=True)
        par = solve_static(problem, shared, PETSc.COMM_WORLD, gather_all=True)
        tdc.close(par.all_cover_u, ser.all_cover_u)
        tdc.check_tips(problem, full, shared, at, ser.all_cover_u)
    assert on_both                       # some tip node's triangles were on both ranks
    assert len(np.unique(strip_of(full.grid, full.grid.moved_triangles))) >= 2
