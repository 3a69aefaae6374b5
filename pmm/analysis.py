"""The stages of a run: build the covers, solve the static state, write the results.

Only what the scene asks for is done: a scene without cracks does no crack work; the static
stage of this version solves the initial state (crack growth and dynamics come later).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from .discretize import Discretization, discretize
from .geometry.covers import count_parts
from .io import SeriesWriter, Summary
from .io.vtk import write_atomic
from .log import logger
from .problem import Problem, problem_from_scene
from .scene import Scene, SceneError, scene_to_toml
from .snapshot import crack_lines, piece_fields, probe_values
from .solvers.options import apply_solver_options
from .solvers.static import SolverError, solve_static


class RunFailed(RuntimeError):
    """The run could not finish; summary.json says why."""


def check_solvable(scene: Scene) -> None:
    """Refuse scenes whose static problem has no supports (it has no unique solution)."""
    if scene.analysis.static and not scene.supports:
        raise SceneError(scene.path, "supports",
                         "a static analysis needs at least one [[supports]] entry to hold the bodies")


def build(scene: Scene) -> tuple[Problem, Discretization, float]:
    """The problem and its discretization, and the seconds it took."""
    t0 = time.perf_counter()
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    return problem, disc, time.perf_counter() - t0


def mesh_counts(disc: Discretization) -> dict[str, int]:
    return {"elements": len(disc.pieces), "covers": disc.covers.n, "dofs": disc.n_dofs}


def check(scene: Scene) -> dict[str, int]:
    """--check: validate, build the covers, report their counts."""
    check_solvable(scene)
    _, disc, seconds = build(scene)
    counts = mesh_counts(disc)
    logger.info("check: %d pieces in %d triangles, %d covers, %d unknowns, %d part(s) (%.2f s)",
                counts["elements"], len(np.unique(disc.pieces.tri)), counts["covers"],
                counts["dofs"], count_parts(disc.covers), seconds)
    return counts


def run(scene: Scene, out_dir: Path, comm: MPI.Comm) -> Summary:
    """Run the scene; write every output into out_dir. Raises RunFailed after writing the failure."""
    check_solvable(scene)
    t_start = time.perf_counter()
    if comm.rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_atomic(out_dir / "scene.toml", scene_to_toml(scene))
    comm.Barrier()
    summary = Summary(out_dir / "summary.json", scene.name, comm.size, comm=comm)
    summary.update(cracks=[{"points": [list(p) for p in c.points]} for c in scene.cracks])
    summary.write()
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    try:
        options = apply_solver_options(scene.solver)
        logger.info("scene %s: %d bod%s, %d crack(s), h = %g m, %s, solver %s", scene.name,
                    len(scene.bodies), "y" if len(scene.bodies) == 1 else "ies", len(scene.cracks),
                    scene.mesh.size, "plane " + scene.plane,
                    " ".join(f"-{k} {v}" for k, v in sorted(options.items()) if v))
        problem, disc, timings["geometry"] = build(scene)
        parts = count_parts(disc.covers)
        summary.update(mesh=mesh_counts(disc), bodies=parts)
        logger.info("covers: %d pieces, %d covers, %d unknowns, %d part(s) (%.2f s)",
                    len(disc.pieces), disc.covers.n, disc.n_dofs, parts, timings["geometry"])
        writer = SeriesWriter(out_dir, scene.name, comm=comm)
        crack_writer = SeriesWriter(out_dir, f"{scene.name}_cracks", comm=comm,
                                    cell_kind="polyline") if scene.cracks else None

        logger.info("static step 0: solving %d equations on %d rank(s)", disc.n_dofs, comm.size)
        sol = solve_static(problem, disc, PETSc.COMM_WORLD)
        timings["assemble"] += sol.timings["assemble"]
        timings["solve"] += sol.timings["solve"]
        logger.info("static step 0: solved, relative residual %.2e, %d iteration(s) "
                    "(assemble %.2f s, solve %.2f s)", sol.residual, sol.iterations,
                    sol.timings["assemble"], sol.timings["solve"])

        t0 = time.perf_counter()
        writer.write(0.0, piece_fields(problem, disc, sol))
        if crack_writer is not None:
            crack_writer.write(0.0, crack_lines(problem, comm.rank))
        record_probes(scene, problem, disc, sol, summary, comm, stage="static", step=0, time=0.0)
        summary.update(static={"steps": 1, "events": 0, "separated": False})
        timings["output"] += time.perf_counter() - t0
        timings["total"] = time.perf_counter() - t_start
        summary.set_timings(timings)
        summary.complete()
        logger.info("done: %s (%.2f s)", out_dir / f"{scene.name}.pvd", timings["total"])
        return summary
    except Exception as err:  # noqa: BLE001 - every failure must reach summary.json
        if os.environ.get("PMM_DEBUG"):
            raise
        message = str(err) if isinstance(err, (SolverError, RunFailed)) else \
            f"{type(err).__name__}: {err} (set PMM_DEBUG=1 for a traceback)"
        timings["total"] = time.perf_counter() - t_start
        summary.set_timings(timings)
        summary.fail(message)
        raise RunFailed(message) from err


def record_probes(scene: Scene, problem: Problem, disc: Discretization, sol, summary: Summary,
                  comm: MPI.Comm, stage: str, step: int, time: float) -> None:
    """Gather each probe's values from the rank that holds it into the summary."""
    if not scene.probes:
        return
    local = probe_values(problem, disc, sol, [np.asarray(p.point, float) for p in scene.probes])
    gathered = comm.allgather(local)
    for k, probe in enumerate(scene.probes):
        found = next((g[k] for g in gathered if g[k] is not None), None)
        record = {"stage": stage, "step": step, "time": time,
                  "displacement": found["displacement"] if found else None,
                  "stress": found["stress"] if found else None}
        summary.add_probe(probe.name, record)
