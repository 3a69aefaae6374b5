#!/usr/bin/env python
"""Benchmark of the dynamic stage: steps per second, and the cost of a step against one static
solve of the same model.

The model is the laterally confined column under gravity applied at t = 0 (BENCHMARKS 18),
sized to about the requested number of pieces. It times one static solve (assembly, factor,
solve: solve_static), then the dynamic stage's set-up (K, M, f, the first factorization) and
``--steps`` time steps after the first one (a step is the Newmark increment with the rotation
correction's fixed point: back-substitutions with the factored operator, no factorization).
With ``--contact`` the column is cut into two blocks stacked on each other (contact pairs
searched and iterated at every step).

    python scripts/bench_dynamic.py                     # 100k pieces
    mpirun -n 2 python scripts/bench_dynamic.py --pieces 100k --steps 20
    python scripts/bench_dynamic.py --pieces 10k --contact

Unknown arguments go to PETSc (the default solver is MUMPS LU; -dyn_... for the dynamic one).
The goal: a step at most 0.15 of a static solve.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import petsc4py

petsc4py.init(sys.argv)

import numpy as np  # noqa: E402
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from pmm.analysis import Outputs  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.dynamic_stage import DynamicStage  # noqa: E402
from pmm.io import Summary  # noqa: E402
from pmm.problem import problem_from_scene  # noqa: E402
from pmm.scene import load_scene  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402
from pmm.verify import builders as B  # noqa: E402

WIDTH, HEIGHT = 10.0, 20.0


def scene_text(pieces: int, contact: bool) -> str:
    """The column of pmm.verify.builders, 10 m x 20 m (E = 1e8), h for about ``pieces``."""
    h = np.sqrt(WIDTH * HEIGHT * 4.0 / (np.sqrt(3.0) * pieces))
    return B.column_scene(1.0, 1.0e-3, 100000, h=h, width=WIDTH, height=HEIGHT, young=1.0e8,
                          origin=(0.0123, 0.0171), blocks=2 if contact else 1)


def run(pieces: int, steps: int, contact: bool) -> dict:
    comm = MPI.COMM_WORLD
    root = Path(comm.bcast(tempfile.mkdtemp(prefix="pmm-bench-") if comm.rank == 0 else None))
    path = root / "bench.toml"
    if comm.rank == 0:
        path.write_text(scene_text(pieces, contact))
    comm.Barrier()
    scene = load_scene(path)
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    comm.Barrier()
    t0 = time.perf_counter()
    if not contact:
        solve_static(problem, disc, PETSc.COMM_WORLD)
    comm.Barrier()
    static = time.perf_counter() - t0
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    summary = Summary(root / "summary.json", scene.name, comm.size, comm=comm)
    outputs = Outputs(root, scene.name, comm, with_cracks=contact)
    t0 = time.perf_counter()
    stage = DynamicStage(scene, problem, disc, outputs, summary, comm, timings, 0.0)
    stage._advance(1.0)                       # the first step (factors at this dt)
    comm.Barrier()
    setup = time.perf_counter() - t0
    f0, b0 = stage.solver.factorizations, stage.solver.back_substitutions
    t0 = time.perf_counter()
    for _ in range(steps):
        stage._advance(1.0)
    comm.Barrier()
    stepping = time.perf_counter() - t0
    out = {"ranks": comm.size, "pieces": len(disc.pieces), "dofs": disc.n_dofs,
           "static_solve_s": static if not contact else None, "setup_s": setup,
           "steps": steps, "step_s": stepping / steps, "steps_per_s": steps / stepping,
           "factorizations": stage.solver.factorizations - f0,
           "back_substitutions_per_step": (stage.solver.back_substitutions - b0) / steps}
    if not contact:
        out["step_over_static"] = out["step_s"] / static
    stage.solver.destroy()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pieces", default="100k")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--contact", action="store_true")
    args, _ = parser.parse_known_args()
    apply_solver_options({})
    n = int(float(args.pieces.lower().replace("k", "e3").replace("m", "e6")))
    r = run(n, args.steps, args.contact)
    if MPI.COMM_WORLD.rank == 0:
        for k, v in r.items():
            print(f"{k:30s} {v:.4g}" if isinstance(v, float) else f"{k:30s} {v}")


if __name__ == "__main__":
    main()
