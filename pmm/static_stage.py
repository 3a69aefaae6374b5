"""The static stage: solve, judge the tips, grow those that reach the strength, repeat.

It stops when no tip grows, at ``max_events``, or when a crack path cuts a body apart. Every
solved state is a step of the output series. Between steps the discretization is updated in
place of being rebuilt (only what a new segment touches), and the bulk system is kept and
patched; with contact, the open-close iteration runs on top of it.
"""

from __future__ import annotations

import time

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from .contact.iteration import ContactResult, contact_points, couplings, scene_law, solve_with_contact
from .discretize import Discretization, discretize, rediscretize
from .fracture.growth import Event, apply_events, new_segment, wrap_degrees
from .fracture.tips import TipState, crack_length, evaluate_tips
from .geometry.covers import count_parts
from .io import Summary
from .log import logger
from .parallel.petsc import Assembly, assemble_static, reassemble_static
from .problem import Problem
from .scene import Scene
from .snapshot import probe_values
from .solvers.static import StaticSolution, solve_static


def mesh_counts(disc: Discretization) -> dict[str, int]:
    return {"elements": len(disc.pieces), "covers": disc.covers.n, "dofs": disc.n_dofs}


class StaticStage:
    """One run of the static stage; ``run`` returns the problem with its grown cracks."""

    def __init__(self, scene: Scene, problem: Problem, outputs, summary: Summary,
                 comm: MPI.Comm, timings: dict[str, float], t_start: float):
        self.scene, self.problem, self.outputs = scene, problem, outputs
        self.summary, self.comm, self.timings, self.t_start = summary, comm, timings, t_start
        self.fracture = scene.fracture
        self.law = scene_law(scene, problem) if scene.contact is not None else None
        self.initial_length = [crack_length(c.points) for c in problem.cracks]
        self.events: list[dict] = []
        self.step = 0
        self.disc: Discretization | None = None
        self.bulk: Assembly | None = None      # kept from one step to the next (PETSc objects)
        self.separated = False                 # the stage ended because a body was cut apart
        self.solved: StaticSolution | None = None   # the last solved state (on self.disc)

    def run(self) -> Problem:
        try:
            new_segments: list[np.ndarray] = []
            parts0 = None
            while True:
                parts = self._discretize(new_segments)
                parts0 = parts if parts0 is None else parts0
                if parts > parts0:
                    self._stop_separated(parts)
                    return self.problem
                sol, contact = self._solve()
                states = self._judge_tips(sol)
                self._write(sol, contact, states)
                new = self._growth(states)
                if not new:
                    return self.problem
                new_segments = self._grow(new)
        finally:
            if self.bulk is not None:
                self.bulk.destroy()

    # -- the steps ------------------------------------------------------------------------------

    def _discretize(self, new_segments: list[np.ndarray]) -> int:
        """Build (first step) or update the discretization; returns the number of parts."""
        t0 = time.perf_counter()
        if self.disc is None:
            self.disc = discretize(self.problem)
        else:
            self.disc, redone = rediscretize(self.problem, self.disc, new_segments)
            logger.info("static step %d: re-cut %d triangle(s), re-found %d cover(s)", self.step,
                        redone["triangles_recut"], redone["covers_refound"])
        self.timings["geometry"] += time.perf_counter() - t0
        disc = self.disc
        parts = count_parts(disc.covers)
        self.summary.update(mesh=mesh_counts(disc), bodies=parts,
                            cracks=[{"points": c.points.tolist()} for c in self.problem.cracks])
        logger.info("static step %d: %d pieces, %d covers, %d unknowns, %d part(s)", self.step,
                    len(disc.pieces), disc.covers.n, disc.n_dofs, parts)
        return parts

    def _stop_separated(self, parts: int) -> None:
        """A crack path cut a body apart: write the cut geometry (unsolved: the detached part
        has no static equilibrium) and end the stage."""
        logger.info("static step %d: a crack path cut the body into %d parts: the static stage "
                    "ends", self.step, parts)
        t0 = time.perf_counter()
        self.outputs.write(float(self.step), self.problem, self.disc, None)
        self.timings["output"] += time.perf_counter() - t0
        self.summary.update(static={"steps": self.step + 1, "events": len(self.events),
                                    "separated": True}, tips=[])
        self._save()
        self.separated = True
        self.solved = None

    def _solve(self) -> tuple[StaticSolution, ContactResult | None]:
        """Assemble (or patch) the bulk system and solve, with the open-close iteration when
        something can touch."""
        problem, disc, world = self.problem, self.disc, PETSc.COMM_WORLD
        t0 = time.perf_counter()
        points = contact_points(problem, disc) if self.law is not None else None
        pairs = couplings(points, disc) if points is not None else None
        previous = self.bulk
        self.bulk = (assemble_static(problem, disc, world, self.law is None, pairs)
                     if previous is None else
                     reassemble_static(problem, disc, previous, world, pairs))
        if previous is not None:
            previous.destroy()
        self.timings["assemble"] += time.perf_counter() - t0
        contact = None
        if self.law is not None:
            contact = solve_with_contact(
                problem, disc, world, self.law, self.scene.contact.max_iterations,
                log=lambda it, changed, n: logger.info(
                    "  open-close %d: %d open, %d stick, %d slip, %d changed", it, n["open"],
                    n["stick"], n["slip"], changed), assembly=self.bulk, points=points)
            sol, times = contact.solution, contact.timings
        else:
            sol = solve_static(problem, disc, world, gather_all=self.fracture is not None,
                               assembly=self.bulk)
            times = sol.timings
        self.timings["assemble"] += times["assemble"]
        self.timings["solve"] += times["solve"]
        logger.info("static step %d: solved, relative residual %.2e, %d iteration(s) "
                    "(assemble %.2f s, solve %.2f s)", self.step, sol.residual, sol.iterations,
                    times["assemble"], times["solve"])
        return sol, contact

    def _judge_tips(self, sol: StaticSolution) -> list[TipState]:
        if self.fracture is None:
            return []
        f = self.fracture
        states = evaluate_tips(self.problem, self.disc,
                               sol.all_piece_u(self.disc.covers.piece_covers), f.method, f.r0,
                               self.initial_length)
        for st in states:
            logger.info("  tip of crack %d at (%.3f, %.3f): sigma_theta_max %.4g Pa of %.4g, "
                        "kink %.1f deg%s%s", st.tip.crack, *st.tip.point, st.sigma_theta_max,
                        st.strength, np.degrees(st.kink),
                        "" if st.K_I is None else f", K_I {st.K_I:.4g}, K_II {st.K_II:.4g}",
                        ": grows" if st.grows else "")
        return states

    def _write(self, sol: StaticSolution, contact: ContactResult | None,
               states: list[TipState]) -> None:
        t0 = time.perf_counter()
        self.solved = sol
        self.outputs.write(float(self.step), self.problem, self.disc, sol, contact)
        record_probes(self.scene, self.problem, self.disc, sol, self.summary, self.comm,
                      stage="static", step=self.step, time=float(self.step))
        self.timings["output"] += time.perf_counter() - t0
        self.summary.update(static={"steps": self.step + 1, "events": len(self.events),
                                    "separated": False}, tips=[st.record() for st in states])
        if contact is not None:
            self.summary.update(contact={"iterations": contact.iterations, **contact.counts()})
        self._save()

    def _growth(self, states: list[TipState]) -> list[Event]:
        """The events of this step: the growing tips' new segments, within max_events."""
        growing = [st for st in states if st.grows]
        if self.fracture is None:
            return []
        if not growing:
            logger.info("static stage: no tip reaches the strength after %d event(s)",
                        len(self.events))
            return []
        room = self.fracture.max_events - len(self.events)
        if room <= 0:
            logger.warning("static stage: max_events = %d reached with tips still growing",
                           self.fracture.max_events)
            return []
        return [new_segment(self.problem, st, self.fracture.growth_length)
                for st in growing][:room]

    def _grow(self, new: list[Event]) -> list[np.ndarray]:
        """Apply the events; returns their segments (what the discretization must re-cut)."""
        self.problem = apply_events(self.problem, new)
        self.step += 1
        for ev in new:
            self.events.append(ev.record(self.step))
            logger.info("event %d: crack %d grows from (%.3f, %.3f) to (%.3f, %.3f) at %.1f deg%s",
                        len(self.events), ev.crack, *ev.start, *ev.end,
                        wrap_degrees(np.degrees(ev.angle)), " and runs out" if ev.clipped else "")
        self.summary.update(events=self.events)
        return [np.stack([ev.start, ev.end]) for ev in new]

    def _save(self) -> None:
        self.timings["total"] = time.perf_counter() - self.t_start
        self.summary.set_timings(self.timings)
        self.summary.write()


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
