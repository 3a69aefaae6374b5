"""Run with mpirun -n 2: a checkpoint of one rank continued on two, and one of two ranks
continued on one, end with the uninterrupted one-rank probe histories to round-off (the block
sliding on the incline, contact found again at every step)."""

from __future__ import annotations

import shutil
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from pmm.analysis import Outputs  # noqa: E402
from pmm.checkpoint import continued_summary, find, rebuild  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.dynamic_stage import DynamicStage  # noqa: E402
from pmm.io import Summary  # noqa: E402
from pmm.problem import problem_from_scene  # noqa: E402
from pmm.scene import parse_scene  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.verify import builders as B  # noqa: E402


def incline(duration: float) -> str:
    return B.incline_scene(10.0, duration=duration, dt=0.02, every=5).replace(
        "every = 5", "every = 5\ncheckpoint_every = 4")


def dynamic_run(text: str, directory: Path, comm: MPI.Comm, world, restart: bool = False):
    """The dynamic stage of the scene on ``comm`` into ``directory`` (or continued from its
    last checkpoint, as ``--restart`` does); the probe history (time, ux, uy, sxx, syy, sxy of
    each probe per step)."""
    if comm.rank == 0:
        directory.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    scene = parse_scene(tomllib.loads(text), str(directory / "scene.toml"))
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    summary = Summary(directory / "summary.json", scene.name, comm.size, comm=comm)
    found = find(directory) if restart else None
    if found is not None:
        problem, disc = rebuild(scene, found.state["geometry"])
        continued_summary(found, summary, timings, comm.size)
    else:
        problem = problem_from_scene(scene)
        disc = discretize(problem)
    outputs = Outputs(directory, scene.name, comm, with_cracks=True,
                      resume=found.state["series"] if found else None)
    stage = DynamicStage(scene, problem, disc, outputs, summary, comm, timings, 0.0,
                         world=world, resume=found)
    stage.run()
    return np.array(stage.history)


def close(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to each column's largest value."""
    assert a.shape == b.shape
    return float((np.abs(a - b).max(axis=0) / np.abs(a).max(axis=0)).max())


def test_checkpoints_continue_on_another_number_of_ranks():
    apply_solver_options({})
    world = MPI.COMM_WORLD
    root = Path(world.bcast(tempfile.mkdtemp(prefix="pmm-ckpt-") if world.rank == 0 else None))
    mine = root / f"rank{world.rank}"
    full = dynamic_run(incline(0.2), mine / "full", MPI.COMM_SELF, PETSc.COMM_SELF)
    assert len(full) == 11 and abs(B.incline_slide(full)[-1]) > 0.02
    # one rank stops after 5 steps (checkpoint at step 4); two ranks continue
    dynamic_run(incline(0.1), mine / "one", MPI.COMM_SELF, PETSc.COMM_SELF)
    two = dynamic_run(incline(0.2), root / "rank0" / "one", world, PETSc.COMM_WORLD,
                      restart=True)
    assert close(full, two) < 1e-8          # measured 3.2e-9 (the 2-rank solve's round-off)
    # two ranks stop after 5 steps; each rank continues a copy on its own
    dynamic_run(incline(0.1), root / "two", world, PETSc.COMM_WORLD)
    world.Barrier()
    shutil.copytree(root / "two", mine / "two")
    one = dynamic_run(incline(0.2), mine / "two", MPI.COMM_SELF, PETSc.COMM_SELF, restart=True)
    assert close(full, one) < 1e-8          # measured 2.5e-9
    world.Barrier()
    if world.rank == 0:
        shutil.rmtree(root, ignore_errors=True)
