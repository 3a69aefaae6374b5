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

from .discretize import Discretization, discretize, rediscretize
from .geometry.covers import count_parts
from .io import SeriesWriter, Summary
from .io.vtk import write_atomic
from .log import logger
from .problem import Problem, problem_from_scene
from .scene import Scene, SceneError, scene_to_toml
from .fracture.growth import apply_events, new_segment, wrap_degrees
from .fracture.tips import crack_length, evaluate_tips
from .contact.iteration import contact_points, couplings, scene_law, solve_with_contact
from .parallel.petsc import assemble_static, reassemble_static
from .snapshot import crack_faces, piece_fields, probe_values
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


def check_fracture(scene: Scene) -> None:
    """[fracture] needs a strength for every material that holds a tip."""
    if scene.fracture is None:
        return
    for name, m in scene.materials.items():
        if m.tensile_strength is None and m.fracture_toughness is None:
            key = "material" if len(scene.materials) == 1 and name == "default" else f"materials.{name}"
            raise SceneError(scene.path, f"{key}.tensile_strength",
                             "[fracture] needs tensile_strength or fracture_toughness")


def run(scene: Scene, out_dir: Path, comm: MPI.Comm) -> Summary:
    """Run the scene; write every output into out_dir. Raises RunFailed after writing the failure."""
    check_solvable(scene)
    check_fracture(scene)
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
        outputs = Outputs(out_dir, scene.name, comm, with_cracks=bool(scene.cracks))
        static_stage(scene, problem_from_scene(scene), outputs, summary, comm, timings, t_start)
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


class Outputs:
    """The pieces' series and, with cracks, the cracks' series."""

    def __init__(self, out_dir: Path, name: str, comm: MPI.Comm, with_cracks: bool):
        self.comm = comm
        self.pieces = SeriesWriter(out_dir, name, comm=comm)
        self.cracks = (SeriesWriter(out_dir, f"{name}_cracks", comm=comm, cell_kind="polyline")
                       if with_cracks else None)

    def write(self, time: float, problem: Problem, disc: Discretization, sol,
              contact=None) -> None:
        self.pieces.write(time, piece_fields(problem, disc, sol, self.comm.rank, self.comm.size))
        if self.cracks is not None:
            self.cracks.write(time, crack_faces(problem, contact, self.comm.rank))


def static_stage(scene: Scene, problem: Problem, outputs: Outputs, summary: Summary,
                 comm: MPI.Comm, timings: dict[str, float], t_start: float) -> Problem:
    """Solve, evaluate the tips, grow those that reach the strength, repeat; stop when no tip
    grows, at max_events, or when a body separates. Every solved state is a step."""
    initial_length = [crack_length(c.points) for c in problem.cracks]
    law = scene_law(scene, problem) if scene.contact is not None else None
    held: dict = {}     # the bulk system, kept from one step to the next (PETSc objects)
    try:
        return _static_steps(scene, problem, outputs, summary, comm, timings, t_start,
                             initial_length, law, held)
    finally:
        if held.get("bulk") is not None:
            held["bulk"].destroy()


def _static_steps(scene: Scene, problem: Problem, outputs: Outputs, summary: Summary,
                  comm: MPI.Comm, timings: dict[str, float], t_start: float,
                  initial_length: list[float], law, held: dict) -> Problem:
    fracture = scene.fracture
    events: list[dict] = []
    step, parts0 = 0, None
    disc, new_segments, bulk = None, [], None
    while True:
        t0 = time.perf_counter()
        if disc is None:
            disc = discretize(problem)
        else:
            disc, redone = rediscretize(problem, disc, new_segments)
            logger.info("static step %d: re-cut %d triangle(s), re-found %d cover(s)", step,
                        redone["triangles_recut"], redone["covers_refound"])
        timings["geometry"] += time.perf_counter() - t0
        parts = count_parts(disc.covers)
        parts0 = parts if parts0 is None else parts0
        separated = parts > parts0
        summary.update(mesh=mesh_counts(disc), bodies=parts,
                       cracks=[{"points": c.points.tolist()} for c in problem.cracks])
        logger.info("static step %d: %d pieces, %d covers, %d unknowns, %d part(s)", step,
                    len(disc.pieces), disc.covers.n, disc.n_dofs, parts)
        if separated:
            # the detached part has no equilibrium without contact: stop before solving
            logger.info("static step %d: a crack path cut the body into %d parts: the static "
                        "stage ends", step, parts)
            t0 = time.perf_counter()
            outputs.write(float(step), problem, disc, None)
            timings["output"] += time.perf_counter() - t0
            summary.update(static={"steps": step + 1, "events": len(events), "separated": True},
                           tips=[])
            _save(summary, timings, t_start)
            if scene.analysis.dynamic != "off":
                logger.warning("the dynamic stage is not implemented in this version: stopping "
                               "at separation")
            return problem

        t0 = time.perf_counter()
        points = contact_points(problem, disc) if law is not None else None
        pairs = couplings(points, disc) if points is not None else None
        previous = bulk
        bulk = (assemble_static(problem, disc, PETSc.COMM_WORLD, law is None, pairs)
                if previous is None else
                reassemble_static(problem, disc, previous, PETSc.COMM_WORLD, pairs))
        if previous is not None:
            previous.destroy()
        held["bulk"] = bulk
        timings["assemble"] += time.perf_counter() - t0
        contact = None
        if law is not None:
            contact = solve_with_contact(
                problem, disc, PETSc.COMM_WORLD, law, scene.contact.max_iterations,
                log=lambda it, changed, n: logger.info(
                    "  open-close %d: %d open, %d stick, %d slip, %d changed", it, n["open"],
                    n["stick"], n["slip"], changed), assembly=bulk, points=points)
            sol, solve_times = contact.solution, contact.timings
        else:
            sol = solve_static(problem, disc, PETSc.COMM_WORLD, gather_all=fracture is not None,
                               assembly=bulk)
            solve_times = sol.timings
        timings["assemble"] += solve_times["assemble"]
        timings["solve"] += solve_times["solve"]
        logger.info("static step %d: solved, relative residual %.2e, %d iteration(s) "
                    "(assemble %.2f s, solve %.2f s)", step, sol.residual, sol.iterations,
                    solve_times["assemble"], solve_times["solve"])
        states = []
        if fracture is not None:
            states = evaluate_tips(problem, disc, sol.all_piece_u(disc.covers.piece_covers),
                                   fracture.method, fracture.r0, initial_length)
            for st in states:
                logger.info("  tip of crack %d at (%.3f, %.3f): sigma_theta_max %.4g Pa of %.4g, "
                            "kink %.1f deg%s%s", st.tip.crack, *st.tip.point, st.sigma_theta_max,
                            st.strength, np.degrees(st.kink),
                            "" if st.K_I is None else f", K_I {st.K_I:.4g}, K_II {st.K_II:.4g}",
                            ": grows" if st.grows else "")
        t0 = time.perf_counter()
        outputs.write(float(step), problem, disc, sol, contact)
        record_probes(scene, problem, disc, sol, summary, comm, stage="static", step=step,
                      time=float(step))
        timings["output"] += time.perf_counter() - t0
        summary.update(static={"steps": step + 1, "events": len(events), "separated": False},
                       tips=[st.record() for st in states])
        if contact is not None:
            summary.update(contact={"iterations": contact.iterations, **contact.counts()})
        _save(summary, timings, t_start)

        growing = [st for st in states if st.grows]
        if fracture is None or not growing:
            if fracture is not None:
                logger.info("static stage: no tip reaches the strength after %d event(s)",
                            len(events))
            return problem
        if len(events) >= fracture.max_events:
            logger.warning("static stage: max_events = %d reached with tips still growing",
                           fracture.max_events)
            return problem
        new = [new_segment(problem, st, fracture.growth_length)
               for st in growing][:fracture.max_events - len(events)]
        problem = apply_events(problem, new)
        new_segments = [np.stack([ev.start, ev.end]) for ev in new]
        step += 1
        for ev in new:
            events.append(ev.record(step))
            logger.info("event %d: crack %d grows from (%.3f, %.3f) to (%.3f, %.3f) at %.1f deg%s",
                        len(events), ev.crack, *ev.start, *ev.end, wrap_degrees(np.degrees(ev.angle)),
                        " and runs out" if ev.clipped else "")
        summary.update(events=events)


def _save(summary: Summary, timings: dict[str, float], t_start: float) -> None:
    timings["total"] = time.perf_counter() - t_start
    summary.set_timings(timings)
    summary.write()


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
