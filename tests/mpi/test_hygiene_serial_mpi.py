"""A serial run through the Python API inside mpirun (one rank alone, the other waiting
elsewhere): the stages take the communicator they are given, not PETSc's world, so the run
ends with one rank's answer instead of waiting for a rank that never comes."""

from __future__ import annotations

import faulthandler
import sys

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.verify import builders as B, solve  # noqa: E402

#: a hang here would hang the whole mpirun: end the process, with its stacks, instead
HANG_SECONDS = 120


def _alone(rank: int, fn):
    """fn() on ``rank`` only, while the others wait in a barrier; its result there (None
    elsewhere)."""
    world = PETSc.COMM_WORLD.tompi4py()
    out = None
    faulthandler.dump_traceback_later(HANG_SECONDS, exit=True, file=sys.stderr)
    try:
        if world.rank == rank:
            out = fn()
        world.Barrier()
    finally:
        faulthandler.cancel_dump_traceback_later()
    return out


def test_a_serial_dynamic_run_on_one_rank_of_two():
    """BENCHMARKS 11's train for 0.2 s, by solve.run_dynamic on the last rank alone: the slides
    of tests/mpi/test_joints_mpi.py's one-rank run."""
    from test_joints_mpi import TRAIN_ONE_RANK

    rank = PETSc.COMM_WORLD.getSize() - 1
    moved = _alone(rank, lambda: solve.run_dynamic(B.train_scene(25.0, 15.0, duration=0.2,
                                                                 every=10**6)))
    if PETSc.COMM_WORLD.getRank() == rank:
        assert moved.summary["ranks"] == 1 and moved.summary["status"] == "completed"
        np.testing.assert_allclose(B.train_slides(moved.history)[-1], TRAIN_ONE_RANK, rtol=1e-7)


def test_a_serial_static_run_on_one_rank_of_two():
    """A block held on an incline (phi 40 > 30 degrees), statics only, through pmm.analysis.run
    on rank 0 alone: the answer of the same run on every rank by itself."""
    text = B.incline_scene(40.0, 'static = true\ndynamic = "off"')
    alone = _alone(0, lambda: solve.run_scene(text)[0])
    each = solve.run_scene(text)[0]
    if PETSc.COMM_WORLD.getRank() == 0:
        assert alone["status"] == "completed" and alone["ranks"] == 1
        assert alone["static"] == each["static"] and alone["mesh"] == each["mesh"]
        assert alone["probes"] == each["probes"] and alone["probes"]
