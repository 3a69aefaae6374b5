"""A run: check the scene, set up the outputs, run the stages, record success or failure.

Only what the scene asks for is done: a scene without cracks does no crack or contact work,
one without [fracture] judges no tips. The static stage is pmm.static_stage, the dynamic stage
pmm.dynamic_stage; ``run_stages`` composes them (analysis.static, analysis.dynamic).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from .discretize import Discretization, discretize
from .geometry.covers import count_parts
from .agree import arm, on_interrupt
from .refuse import refuse_unsound
from .io import SeriesWriter, Summary
from .io.vtk import remove_stale_steps, write_atomic
from .log import logger
from .problem import Problem, problem_from_scene
from .scene import Scene, SceneError, run_record_toml, scene_to_toml
from .snapshot import carried_fields, crack_faces, piece_fields
from .solvers.options import apply_solver_options, unused_options_warning
from .solvers.static import NoStaticEquilibrium, SolverError
from .static_stage import StaticStage, mesh_counts


class RunFailed(RuntimeError):
    """The run could not finish; summary.json says why."""


def check_solvable(scene: Scene) -> None:
    """Refuse scenes whose static problem has no supports (it has no unique solution); a
    dynamic-only run (static = false) needs none: a free body falls."""
    if not scene.analysis.static and scene.analysis.dynamic == "off":
        raise SceneError(scene.path, "analysis.dynamic",
                         'with static = false, "off" leaves nothing to run (use "on")')
    if scene.analysis.static and not scene.supports:
        raise SceneError(scene.path, "supports",
                         "a static analysis needs at least one [[supports]] entry to hold the bodies")


def build(scene: Scene) -> tuple[Problem, Discretization, float]:
    """The problem and its discretization, and the seconds it took."""
    t0 = time.perf_counter()
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    return problem, disc, time.perf_counter() - t0


def check(scene: Scene) -> dict[str, int]:
    """--check: validate, build the covers, report their counts."""
    check_solvable(scene)
    problem, disc, seconds = build(scene)
    refuse_unsound(scene, problem, disc)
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


def run_record(scene: Scene, out_dir: Path, comm: MPI.Comm) -> dict:
    """What this run uses beyond the scene: r0 per crack, the contact penalty, the output
    directory, the PETSc options of the command line, the versions (the resolved scene's [run])."""
    import petsc4py
    from petsc4py import PETSc

    from . import __version__
    from .contact.law import joint_law
    from .fracture.tips import crack_length

    r0 = None
    if scene.fracture is not None and scene.cracks:
        r0 = [float(scene.fracture.r0) if scene.fracture.r0 is not None
              else 0.05 * crack_length(np.asarray(c.points, float)) for c in scene.cracks]
    penalty = None
    if scene.contact is not None:
        j = scene.joints
        penalty = joint_law(max(m.young for m in scene.materials.values()), scene.mesh.size,
                            scene.contact.penalty, j.friction_angle, j.cohesion,
                            j.tensile_strength).k_n
    options = {k: v for k, v in PETSc.Options().getAll().items()}
    return {"out": str(out_dir), "ranks": comm.size,
            "petsc_options": " ".join(f"-{k} {v}".rstrip() for k, v in sorted(options.items())),
            "r0": r0, "penalty": penalty, "pmm": __version__,
            "petsc": ".".join(map(str, PETSc.Sys.getVersion())) + f" (petsc4py {petsc4py.__version__})",
            "numpy": np.__version__}


def _make_out_dir(scene: Scene, out_dir: Path, comm: MPI.Comm) -> None:
    """Rank 0 creates the directory and writes the resolved scene; every rank learns whether
    that worked (a broadcast, not a barrier, so a failure ends every rank alike)."""
    error = None
    if comm.rank == 0:
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
            write_atomic(out_dir / "scene.toml",
                         scene_to_toml(scene) + run_record_toml(run_record(scene, out_dir, comm)))
        except OSError as err:
            error = f"cannot write the output directory {out_dir}: {err.strerror or err}"
    error = comm.bcast(error, root=0)
    if error is not None:
        raise RunFailed(error)


def _warn_unused_options(summary: Summary, command_line: frozenset[str] | set[str],
                         solver: dict[str, str]) -> None:
    """Name the PETSc options that nothing used (log and summary.json warnings)."""
    message = unused_options_warning(set(command_line), solver)
    if message:
        logger.warning("warning: %s", message)
        summary.warn(message)


#: plane-strain Poisson's ratios from here on get the locking warning: the linear covers' error
#: in bending grows as 1 / (1 - 2 nu) (a cantilever at h = D/12, pmm.verify.stability's case:
#: tip deflection -1.1 % at nu = 0.3, -4.0 % at 0.48, -7.1 % at 0.49, -12 % at 0.495, -36 % at
#: 0.499; at h = D/24: -0.3, -1.0, -1.9, -3.7, -15 %)
LOCKING_POISSON = 0.49


def _warn_locking(scene: Scene, summary: Summary) -> None:
    """Name the plane-strain materials near incompressibility: linear covers lock there (too
    stiff in bending), and nothing else in the run says so."""
    if scene.plane != "strain":
        return
    for name, m in scene.materials.items():
        if m.poisson >= LOCKING_POISSON:
            message = (f"material '{name}': poisson = {m.poisson:g} in plane strain: the linear "
                       "covers lock near incompressibility and come out too stiff in bending "
                       "(a cantilever at 12 elements through its depth: tip deflection -7 % at "
                       "nu = 0.49, -12 % at 0.495, -36 % at 0.499, against -1 % at 0.3); refine "
                       "the mesh where the ground bends, or use a smaller nu")
            logger.warning("warning: %s", message)
            summary.warn(message)


def _record_alone(summary: Summary, message: str) -> None:
    """summary.json says "failed", written by this rank whatever its number (the job aborts)."""
    summary.data.update(status="failed", error=message)
    write_atomic(summary.path, summary.text())


def run(scene: Scene, out_dir: Path, comm: MPI.Comm,
        command_line: frozenset[str] | set[str] = frozenset(), resume=None) -> Summary:
    """Run the scene; write every output into out_dir. Raises RunFailed after writing the failure.

    ``command_line``: the PETSc option names given there (to say where an unused one came from).
    ``resume``: a checkpoint (pmm.checkpoint.Found) of a run in out_dir to continue from.
    """
    check_solvable(scene)
    check_fracture(scene)
    t_start = time.perf_counter()
    if resume is not None and comm.size > 1:     # rank 0 checked the vectors: its choice
        resume = comm.bcast(resume, root=0)
    _make_out_dir(scene, out_dir, comm)
    summary = Summary(out_dir / "summary.json", scene.name, comm.size, comm=comm)
    summary.update(cracks=[{"points": [list(p) for p in c.points]} for c in scene.cracks])
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    if resume is not None:
        from .checkpoint import continued_summary
        continued_summary(resume, summary, timings, comm.size)
        t_start -= timings["total"]
    for probe in scene.probes:      # every probe is listed, with no records if the run fails first
        summary.data["probes"].setdefault(probe.name, [])
    summary.write()
    # a signal records itself at once: the rank may not get through its tidying up (pmm.agree)
    on_interrupt(lambda: _record_alone(summary, f"interrupted (on rank {comm.rank} alone)"))
    if scene.water is not None and not any(c.water for c in scene.cracks):
        message = ("[water]: no crack takes the water (no [[cracks]], or every crack has "
                   "water = false): it loads nothing")
        logger.warning(message)
        summary.warn(message)
    _warn_locking(scene, summary)
    try:
        options = apply_solver_options(scene.solver)
        logger.info("scene %s: %d bod%s, %d crack(s), h = %g m, %s, solver %s", scene.name,
                    len(scene.bodies), "y" if len(scene.bodies) == 1 else "ies", len(scene.cracks),
                    scene.mesh.size, "plane " + scene.plane,
                    " ".join(f"-{k} {v}" for k, v in sorted(options.items()) if v))
        outputs = Outputs(out_dir, scene.name, comm,
                          with_cracks=bool(scene.cracks) or len(scene.bodies) > 1,
                          resume=None if resume is None else resume.state["series"])
        run_stages(scene, outputs, summary, comm, timings, t_start, resume)
        timings["total"] = time.perf_counter() - t_start
        summary.set_timings(timings)
        _warn_unused_options(summary, command_line, scene.solver)
        summary.complete()
        logger.info("done: %s (%.2f s)", out_dir / f"{scene.name}.pvd", timings["total"])
        on_interrupt(None)
        return summary
    except (Exception, KeyboardInterrupt) as err:  # noqa: BLE001 - every failure must reach summary.json
        err = _interruption(err)
        message = str(err) if isinstance(err, (SolverError, RunFailed, SceneError)) else \
            "interrupted" if isinstance(err, KeyboardInterrupt) else \
            f"{type(err).__name__}: {err} (set PMM_DEBUG=1 for a traceback)"
        # tidying up is collective: should the other ranks not come, this rank records the
        # failure and aborts the job
        arm(2 if isinstance(err, SceneError) else 1, message,
            on_abort=lambda: _record_alone(summary, f"{message} (on rank {comm.rank} alone)"))
        if os.environ.get("PMM_DEBUG"):
            raise
        timings["total"] = time.perf_counter() - t_start
        if isinstance(err, KeyboardInterrupt) and comm.size > 1:
            # this rank's: a collective could meet one of the run's on a rank still running
            summary.data["timings"].update(timings)
        else:
            summary.set_timings(timings)
        _warn_unused_options(summary, command_line, scene.solver)
        summary.update(static={"outcome": "failed", "reason": message})
        summary.fail(message)
        if isinstance(err, SceneError):     # found while building the geometry: bad input
            raise
        raise RunFailed(message) from err


def _interruption(err: BaseException) -> BaseException:
    """The KeyboardInterrupt (a signal) behind ``err``, else ``err``: a signal that lands in
    the middle of an assembly leaves PETSc's matrix half set, and the clean-up on the way out
    (putting the bulk matrix's entries back) then fails with an error of its own, whose
    context is the interruption."""
    seen: BaseException | None = err
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return seen
        seen = seen.__context__
    return err


def expected_unknowns(scene: Scene) -> int:
    """About how many unknowns the scene gives, before the geometry is built: two per grid node
    in the bodies, a node for every two triangles of area sqrt(3)/4 h^2."""
    from .scene import body_polygon
    area = sum(body_polygon(b).area for b in scene.bodies)
    return int(round(area / (np.sqrt(3.0) / 4.0 * scene.mesh.size ** 2)))


def run_stages(scene: Scene, outputs, summary: Summary, comm: MPI.Comm,
               timings: dict[str, float], t_start: float, resume=None) -> None:
    """The static stage (analysis.static), then the dynamic one: always with dynamic = "on"
    (from the last static state, or from rest without a static stage); with "auto" when the
    static stage cut a body apart (from the last stable static state carried onto the cut
    geometry: StaticStage.carried, the first solve at the final level, before the unstable run
    of events) or found no static equilibrium (from rest then), or when there is no static stage.
    With ``resume`` (a checkpoint): the dynamic stage only, from the checkpoint's state on the
    discretization rebuilt from it."""
    from petsc4py import PETSc

    from .dynamic_stage import DynamicStage
    if resume is not None:
        from .checkpoint import rebuild
        t0 = time.perf_counter()
        problem, disc = rebuild(scene, resume.state["geometry"])
        timings["geometry"] += time.perf_counter() - t0
        DynamicStage(scene, problem, disc, outputs, summary, comm, timings,
                     offset=resume.state["dynamic"]["offset"], resume=resume,
                     world=PETSc.Comm(comm)).run()
        return
    problem = problem_from_scene(scene)
    mode = scene.analysis.dynamic
    disc, start, why = None, None, None
    if scene.analysis.static:
        stage = StaticStage(scene, problem, outputs, summary, comm, timings, t_start)
        try:
            problem = stage.run()
            if stage.separated:
                why = "a crack path cut a body apart"
                start = stage.carried
            elif stage.carried is not None:     # max_events with tips growing: the last
                start = stage.carried           # equilibrium (StaticStage._hand_over)
            elif stage.solved is not None:
                start = _all_covers(stage.solved, comm)
        except NoStaticEquilibrium as err:
            stage.safety_of_cut_off(stands=False)   # a mass the scene's cracks cut off
            if mode == "off":
                raise
            problem, why = stage.problem, str(err)
            summary.warn(f"static stage: {err}; the dynamic stage takes over")
            start = stage.last_equilibrium("no static equilibrium")
            summary.update(static={"steps": len(outputs.pieces.steps), "events": len(stage.events),
                                   "separated": stage.held_cut is not None,
                                   "equilibrium": False})
            if stage.dynamic_start is not None:
                summary.update(static={"dynamic_start": stage.dynamic_start})
        # the dynamic stage needs the whole geometry on every rank: a shared one is rebuilt
        disc = stage.disc if stage.disc is None or stage.disc.split is None else None
    if mode == "off" or (mode == "auto" and why is None and scene.analysis.static):
        return
    if why is not None:
        logger.info("static stage ends: %s; the dynamic stage starts from %s", why,
                    "rest" if start is None else
                    f"static step {stage.dynamic_start['static_step']} (the last equilibrium)"
                    + ("" if stage.dynamic_start["cause"] == "no_equilibrium" else
                       " carried onto the cut geometry") if stage.dynamic_start else
                    "the last static state")
    if disc is None:
        disc = discretize(problem)
        summary.update(mesh=mesh_counts(disc), bodies=count_parts(disc.covers))
    try:
        dynamic = DynamicStage(scene, problem, disc, outputs, summary, comm, timings,
                               offset=len(outputs.pieces.steps), start=start,
                               world=PETSc.Comm(comm),   # the run's ranks, not the world's
                               parted=stage.parted_start() if scene.analysis.static else None)
    except SolverError as err:
        if why is None:
            raise
        # the static stage's cause comes first: it is what the user must know
        raise SolverError(f"{why}; the dynamic stage cannot take over: {err}") from err
    dynamic.run()


def _all_covers(sol, comm: MPI.Comm) -> np.ndarray:
    """The static solution at every cover, on every rank (ncovers, 2)."""
    if sol.all_cover_u is not None:
        return sol.all_cover_u
    lay = sol.layout
    return np.concatenate(comm.allgather(sol.cover_u[:lay.n_owned]))


def remove_earlier_outputs(out_dir: Path, name: str) -> None:
    """The series an earlier run of this scene left in out_dir: NAME.pvd, NAME_cracks.pvd,
    their step files, and probes.csv (nothing else), so that no stale step outlives the run
    that wrote it (a shorter run, or one without cracks, writes fewer)."""
    for series in (name, f"{name}_cracks"):
        remove_stale_steps(out_dir, series)
        try:
            (out_dir / series).rmdir()          # only when empty: files pmm did not write stay
        except OSError:
            pass
    (out_dir / "probes.csv").unlink(missing_ok=True)


class Outputs:
    """The pieces' series and, with cracks, the cracks' series."""

    def __init__(self, out_dir: Path, name: str, comm: MPI.Comm, with_cracks: bool,
                 resume: dict | None = None):
        """``resume``: the series' steps so far ({"pieces": [(time, file)], "cracks": ...}) of
        a run that is continued from a checkpoint."""
        self.comm = comm
        if resume is None and comm.rank == 0:      # a restart keeps the steps it continues
            remove_earlier_outputs(out_dir, name)
        resume = resume or {}
        self.pieces = SeriesWriter(out_dir, name, comm=comm, resume=resume.get("pieces"))
        self.cracks = (SeriesWriter(out_dir, f"{name}_cracks", comm=comm, cell_kind="polyline",
                                    resume=resume.get("cracks"))
                       if with_cracks else None)

    def series(self) -> dict:
        """The steps written so far, for a checkpoint (Outputs(..., resume=...))."""
        return {"pieces": list(self.pieces.steps),
                "cracks": None if self.cracks is None else list(self.cracks.steps)}

    def write(self, time: float, problem: Problem, disc: Discretization, sol,
              contact=None, carried: np.ndarray | None = None) -> None:
        """One step; ``carried`` (cover displacements of ``disc``: the last solved state carried
        onto it, pmm.snapshot.carried_covers) fills a state that was not solved (``sol`` None)."""
        rank, size = self.comm.rank, self.comm.size
        pieces = (carried_fields(problem, disc, carried, rank, size)
                  if sol is None and carried is not None else
                  piece_fields(problem, disc, sol, rank, size))
        self.pieces.write(time, pieces)
        if self.cracks is not None:
            self.cracks.write(time, crack_faces(problem, contact, rank, disc,
                                                carried if sol is None else None))
