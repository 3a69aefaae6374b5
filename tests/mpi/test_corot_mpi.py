"""Run with mpirun -n 2: the dynamic start settled into the co-rotated model's equilibrium
(pmm.solvers.dynamic_start) is the same on two ranks as on one: the turned cantilever of
tests/test_corot.py, from its linear static solution."""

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
from test_corot import beam  # noqa: E402

from pmm.analysis import Outputs  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.dynamic_stage import DynamicStage  # noqa: E402
from pmm.io import Summary  # noqa: E402
from pmm.problem import problem_from_scene  # noqa: E402
from pmm.scene import load_scene  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402


def settled(comm: MPI.Comm, world, directory: Path):
    """(the settled start, the probe rows of 0.05 s, the start's record)."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "beam.toml"
    if comm.rank == 0:
        path.write_text(beam(duration=0.05))
    comm.Barrier()
    scene = load_scene(path)
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    u0 = solve_static(problem, disc, world, gather_all=True).all_cover_u
    summary = Summary(directory / "summary.json", scene.name, comm.size, comm=comm)
    summary.update(static={"outcome": "stands"})       # what a standing static stage records
    outputs = Outputs(directory, scene.name, comm, with_cracks=False)
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    stage = DynamicStage(scene, problem, disc, outputs, summary, comm, timings, 1.0,
                         start=u0, world=world)
    start = stage.u.copy()
    stage.run()
    return start, np.array(stage.history), summary.data["dynamic"]["start"]


def test_settled_start_two_ranks_equal_one_rank():
    apply_solver_options({})
    world = MPI.COMM_WORLD
    root = Path(world.bcast(tempfile.mkdtemp(prefix="pmm-corot-") if world.rank == 0 else None))
    u_par, h_par, rec_par = settled(world, PETSc.COMM_WORLD, root / "par")
    u_ser, h_ser, rec_ser = settled(MPI.COMM_SELF, PETSc.COMM_SELF, root / f"ser{world.rank}")
    assert rec_par["settled"] and rec_ser["settled"]
    assert rec_par["pseudo_steps"] == rec_ser["pseudo_steps"]
    assert np.abs(u_par - u_ser).max() <= 1e-10 * np.abs(u_ser).max()
    assert h_par.shape == h_ser.shape
    assert np.abs(h_par[:, 1:3] - h_ser[:, 1:3]).max() <= 1e-10
    assert np.abs(h_ser[:, 1:3] - h_ser[0, 1:3]).max() < 1e-9        # at rest
