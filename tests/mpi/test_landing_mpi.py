"""Run with mpirun -n 2: a block dropped onto the ground under the default Newmark (beta 1/4,
gamma 1/2: the contact force taken at each step's end, pmm.dynamic_stage) lands on two ranks
as on one: the same probe histories and energies, and neither gains energy."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_outside4_dynamics import drop  # noqa: E402

from pmm.solvers.options import apply_solver_options  # noqa: E402
from test_dynamic_mpi import run_stage  # noqa: E402


def landing(comm: MPI.Comm, world, directory: Path) -> tuple[np.ndarray, np.ndarray]:
    """(probe rows, total energies) of a 0.1 m drop to 0.25 s (it lands at 0.143 s)."""
    stage = run_stage(comm, world, directory, drop(0.1, 0.25, beta=0.25, gamma=0.5, every=1),
                      "drop")
    return np.array(stage.history), np.array([e["total"] for e in stage.energy])


def test_a_landing_on_two_ranks_equals_one_rank():
    apply_solver_options({})
    world = MPI.COMM_WORLD
    root = Path(world.bcast(tempfile.mkdtemp(prefix="pmm-land-") if world.rank == 0 else None))
    par, e_par = landing(world, PETSc.COMM_WORLD, root / "par")
    ser, e_ser = landing(MPI.COMM_SELF, PETSc.COMM_SELF, root / f"ser{world.rank}")
    assert par.shape == ser.shape and len(ser) == 51
    u = slice(1, None)
    scale = np.abs(ser[:, u]).max(axis=0)
    assert np.all(np.abs(par[:, u] - ser[:, u]) <= 1e-6 * scale + 1e-12)
    impact = 0.6 * 0.4 * 1.8e4 * 0.1
    assert np.allclose(e_par, e_ser, rtol=0, atol=1e-6 * impact)
    assert e_ser.max() <= 1e-3 * impact
    assert ser[:, 2].max() <= 1e-6 and ser[-1, 2] < -0.05       # it fell, never above its start
