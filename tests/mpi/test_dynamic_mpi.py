"""Run with mpirun -n 2: the dynamic stage (a block sliding on an incline, contact found again
at every step) gives the one-rank probe histories on two ranks."""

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
from test_dynamics import incline  # noqa: E402

from pmm.analysis import Outputs  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.dynamic_stage import DynamicStage  # noqa: E402
from pmm.io import Summary  # noqa: E402
from pmm.problem import problem_from_scene  # noqa: E402
from pmm.scene import load_scene  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402


def run_stage(comm: MPI.Comm, world, directory: Path, text: str, name: str) -> DynamicStage:
    """The dynamic stage of the scene ``text`` (written as ``name``.toml) on ``comm``, run."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.toml"
    if comm.rank == 0:
        path.write_text(text)
    comm.Barrier()
    scene = load_scene(path)
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    summary = Summary(directory / "summary.json", scene.name, comm.size, comm=comm)
    outputs = Outputs(directory, scene.name, comm, with_cracks=True)
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    stage = DynamicStage(scene, problem, disc, outputs, summary, comm, timings, 0.0, world=world)
    stage.run()
    return stage


def history(comm: MPI.Comm, world, directory: Path, extra: str = "") -> np.ndarray:
    """Probe rows (time, ux, uy, sxx, syy, sxy per probe) of 0.2 s of sliding (``extra``:
    more [dynamic] keys)."""
    text = incline(10.0).replace("duration = 1.0", "duration = 0.2" + extra)
    return np.array(run_stage(comm, world, directory, text, "incline").history)


def test_dynamic_two_ranks_equal_one_rank():
    apply_solver_options({})
    world = MPI.COMM_WORLD
    root = Path(world.bcast(tempfile.mkdtemp(prefix="pmm-dyn-") if world.rank == 0 else None))
    par = history(world, PETSc.COMM_WORLD, root / "par")
    ser = history(MPI.COMM_SELF, PETSc.COMM_SELF, root / f"ser{world.rank}")
    assert par.shape == ser.shape and len(ser) == 11
    u = slice(1, None)
    scale = np.abs(ser[:, u]).max(axis=0)
    assert np.all(np.abs(par[:, u] - ser[:, u]) <= 1e-6 * scale + 1e-12)
    assert np.abs(ser[-1, 1]) > 0.01               # it slid


def test_stiffness_damping_two_ranks_equal_one_rank():
    """[dynamic] stiffness_damping (the damping force -b K v on the right-hand side, K scaled in
    the operator) gives the one-rank probe histories on two ranks."""
    apply_solver_options({})
    world = MPI.COMM_WORLD
    root = Path(world.bcast(tempfile.mkdtemp(prefix="pmm-dyn-") if world.rank == 0 else None))
    extra = "\nstiffness_damping = 0.001"
    par = history(world, PETSc.COMM_WORLD, root / "par", extra)
    ser = history(MPI.COMM_SELF, PETSc.COMM_SELF, root / f"ser{world.rank}", extra)
    plain = history(MPI.COMM_SELF, PETSc.COMM_SELF, root / f"plain{world.rank}")
    assert par.shape == ser.shape and len(ser) == 11
    u = slice(1, None)
    scale = np.abs(ser[:, u]).max(axis=0)
    assert np.all(np.abs(par[:, u] - ser[:, u]) <= 1e-6 * scale + 1e-12)
    assert np.abs(ser[-1, 1]) > 0.01
    assert np.abs(ser[:, u] - plain[:, u]).max() > 1e-9       # the key acts
