"""The static stage: solve, judge the tips, grow those that reach the strength, repeat.

With ``[water] start_level`` the water in the cracks rises in equal increments up to
``level``: at each level the stage solves, judges the tips and grows while any tip reaches the
criterion, then raises the water (new crack faces take the current level). It stops when no tip
grows at the top level, at ``max_events``, or when a crack path cuts a body apart; the summary
says which and why (``static.outcome``, ``static.reason``). Every solved state is a step of the
output series. Between steps the discretization is updated in place of being rebuilt (only
what a new segment touches), and the bulk system is kept and patched; with contact, the
open-close iteration runs on top of it.

Unstable growth: a crack that still reaches the criterion after an event at the unchanged
level does not arrest there; at a fixed load it runs through in milliseconds, and the ground
does not pass through the linear solutions on the shrinking ligament that the stage goes on to
solve (they give the path's direction: the shape of the stress field). Such events are marked
``unstable`` in ``events``; when the run cuts a body apart, what the dynamic stage starts from
(``carried``, ``static.dynamic_start``) is the last equilibrium the ground does pass through:
the first solve at the final level, before the unstable run, carried onto the cut geometry.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import shapely
from mpi4py import MPI
from petsc4py import PETSc

from .contact.iteration import ContactResult, contact_points, couplings, scene_law, solve_with_contact
from .contact.law import OPEN
from .contact.warm import carried_parted, carried_states
from .discretize import Discretization, discretize, rediscretize
from .fracture.growth import Event, apply_events, step_events, wrap_degrees
from .fracture.tips import TipState, crack_length, evaluate_tips, short_ring_message
from .io import Summary
from .log import logger
from .static_assembly import Assembly, assemble_static, reassemble_static
from .problem import Problem
from .refuse import refuse_unsound
from .profiling import phase
from .scene import Scene, crack_joints
from .small_strain import (SINGULAR_NEAR_H, SmallStrainCheck, largest, near_singular,
                           singular_points)
from .snapshot import carried_covers, carried_probe_values, detached_outlines, probe_values
from .fem.tractions import crack_water
from .mechanisms import body_parts, cut_off_parts
from .stability import (CONTACT_INSET_H, FS_CAP, Safety, factor_of_safety, split_at_level,
                        turns_back)
from .solvers.static import NoStaticEquilibrium, SolverError, StaticSolution, solve_static


def mesh_counts(disc: Discretization) -> dict[str, int]:
    return {"elements": disc.n_pieces, "covers": disc.covers.n, "dofs": disc.n_dofs}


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
        self.bulk_current = False              # the bulk system matches the discretization
        self.bulk_disc: Discretization | None = None   # the discretization it was built on
        self.levels = scene.water.levels() if scene.water is not None else (None,)
        self.critical_level: float | None = None   # the level at which growth first started
        self.max_events_reached = False
        self.short_ring_warned = False         # a tip's ring was below SIF_MIN_RADIUS_H (once)
        self.last: tuple | None = None         # (solution, contact, tip states) of the last solve
        self.separated = False                 # the stage ended because a body was cut apart
        self.solved: StaticSolution | None = None   # the last solved state (on self.disc)
        # when separated: the state the dynamic stage starts from, the last stable equilibrium
        # (``stable``) carried onto the cut geometry (ncovers, 2)
        self.carried: np.ndarray | None = None
        # the first solve at the current level (disc, every piece's cover values, step, level,
        # events before it): the last equilibrium the ground passes through when growth at
        # this level does not arrest
        self.stable: tuple | None = None
        self.dynamic_start: dict | None = None     # static.dynamic_start, when separated
        # the parted contact points (points, mask; parted_points) of the level's first solve,
        # of the last written solve, and of the solve the dynamic stage starts from
        self.stable_parted: tuple | None = None
        self.written_parted: tuple | None = None
        self.start_parted: tuple | None = None
        # (events before it, step, water level, the rank's owned cover values) of the last solve
        self.equilibrium: tuple | None = None
        self.small_strain = SmallStrainCheck(summary, problem.body_names)
        # a crack path cut a body apart, every part cut off held by supports: what was said
        self.held_cut: str | None = None

    def run(self) -> Problem:
        try:
            new_segments: list[np.ndarray] = []
            parts0 = None
            for i, level in enumerate(self.levels):
                self._raise_water(i, level)
                first = True                # the first solve at this level: an equilibrium
                while True:
                    if self.disc is None or new_segments:
                        parts = self._discretize(new_segments)
                        new_segments = []
                        parts0 = parts if parts0 is None else parts0
                        if parts > parts0 and not self._cut_held(parts):
                            self._stop_separated(parts)
                            return self.problem
                        parts0 = parts
                    sol = contact = None        # the last solve's: let go (_release_solution)
                    self._release_solution()
                    sol, contact = self._solve()
                    states = self._judge_tips(sol, contact)
                    if first:
                        self._keep_stable(sol, contact)
                        first = False
                    else:
                        self._judge_stability(states)
                    self.last = (sol, contact, states)
                    self._write(sol, contact, states)
                    new = self._growth(states)
                    if not new:
                        break
                    new_segments = self._grow(new)
                if self.max_events_reached:
                    break
            self._stands()
            return self.problem
        finally:
            if self.bulk is not None:
                self.bulk.destroy()

    # -- the steps ------------------------------------------------------------------------------

    def _raise_water(self, i: int, level: float | None) -> None:
        """Set the water in the cracks to the i-th level (a new step after the first)."""
        self.summary.update(static={"water_level": level,
                                    "critical_water_level": self.critical_level,
                                    "factor_of_safety": None})
        if level is None:
            return
        self.problem = dataclasses.replace(self.problem, water_level=level)
        if i > 0:
            self.step += 1
        if len(self.levels) > 1:
            logger.info("static step %d: water level %g m (%d of %d)", self.step, level, i + 1,
                        len(self.levels))

    def _keep_stable(self, sol: StaticSolution, contact: ContactResult | None = None) -> None:
        """Keep the first solve at a level (a load change): the equilibrium the dynamic stage
        starts from should the growth that follows at this level not arrest (and its parted
        bonds, ``stable_parted``)."""
        if sol.all_cover_u is None:             # no growth to follow (no [fracture])
            return
        self.stable_parted = parted_points(contact)
        self.stable = (self.disc, sol.all_piece_u(self.disc.covers.piece_covers), self.step,
                       self.problem.water_level, len(self.events))

    def _judge_stability(self, states: list[TipState]) -> None:
        """After an event at the unchanged level: each event of the last step is unstable when
        its crack still reaches the criterion (it does not arrest at a fixed load); say once per
        level that the solves of an unstable run are not states the ground passes through."""
        grows = {st.tip.crack for st in states if st.grows}
        n0 = sum(e["step"] < self.step for e in self.events)     # events before the last step
        for e in self.events[n0:]:      # one that cut a body apart stays unstable
            e["unstable"] = bool(e.get("unstable")) or e["crack"] in grows
        self.summary.update(events=self.events)
        level_start = self.stable[4] if self.stable is not None else 0
        if (any(e["crack"] in grows for e in self.events[n0:])
                and not any(e.get("unstable") for e in self.events[level_start:n0])):
            at = (f" at water level {self.problem.water_level:g} m"
                  if self.problem.water_level is not None else "")
            logger.info("static step %d: a tip still reaches the strength after event %d%s: the "
                        "growth is unstable (at a fixed load the crack runs through in "
                        "milliseconds); the solves that follow give the path's direction, not "
                        "states the ground passes through", self.step, len(self.events), at)

    def _stands(self) -> None:
        """The stage ended with the body whole: record why in the log and the summary."""
        if self.max_events_reached:
            outcome = "max_events"
            reason = (f"max_events = {self.fracture.max_events} reached with tips still growing "
                      f"at water level {self.problem.water_level:g} m"
                      if self.problem.water_level is not None else
                      f"max_events = {self.fracture.max_events} reached with tips still growing")
        else:
            outcome = "stands"
            sol, contact, states = self.last
            reason = why_it_stands(self.problem, self.fracture is not None, contact, states)
        if self.held_cut is not None:
            reason += f"; {self.held_cut}"
        if outcome == "stands":
            reason += self.safety_of_cut_off()
        logger.info("static stage ends, %s: %s", "standing" if outcome == "stands" else
                    "at max_events", reason)
        self.summary.update(static={"outcome": outcome, "reason": reason})
        if self.max_events_reached and self.scene.analysis.dynamic == "on":
            # the last solve is on the run of events, not a state the ground passes through
            self._hand_over(reason)
            self.summary.update(static={"dynamic_start": self.dynamic_start})
        self._save()

    def safety_of_cut_off(self, stands: bool = True) -> str:
        """A free mass that the scene's own cracks cut off from the start and that stands (a
        planar or wedge failure given as a tension crack and its sliding surface): its
        limit-equilibrium factor of safety on the crack that bounds it, as for a mass a growth
        path cuts off (``separated_safety``), in summary.json ``static.factor_of_safety`` and
        ``static.safety``; the clause for the reason ("" when there is no such mass). Also
        when it does not stand (``stands`` False: no static equilibrium): the factor then says
        by how much, and a factor of 1 or more gets a warning, since the two models disagree."""
        if (self.disc is None or not self.problem.cracks or self.scene.joints is None
                or self.disc.n_parts() < 2):
            return ""
        if self.separated:      # a growth path cut the mass off: _stop_separated gave its factor
            return ""
        disc = self.disc if self.disc.split is None else discretize(self.problem)
        masses = detached_outlines(disc, [d.fix for d in self.problem.dirichlet])
        crack = bounding_crack(self.problem, masses)
        if crack is None:
            return ""
        seat = other_body_seat(self.problem, masses)
        if seat is not None:
            logger.info("static stage: the mass crack %d cuts off rests on body '%s' too: no "
                        "factor of safety on the crack alone", crack, seat)
            return (f"; the mass crack {crack} cuts off rests on body '{seat}' too, so it has "
                    "no factor of safety on the crack alone")
        found = separated_safety(self.scene, self.problem, disc, crack, masses)
        if found is None:
            return ""
        safety, record = found
        logger.info("static stage: the mass crack %d cuts off weighs %.4g kN/m; its factor of "
                    "safety on the crack is %.3f (%s; water force %.4g kN/m)", crack,
                    safety.weight / 1e3, safety.factor, safety.method, safety.water_force / 1e3)
        self.summary.update(static={"factor_of_safety": safety.factor, "safety": record})
        if not stands and safety.factor >= 1.0:
            message = (
                f"static stage: the mass crack {crack} cuts off has a limit-equilibrium factor "
                f"of safety of {safety.factor:.3f} ({safety.method}, the whole crack holding "
                "with its c and phi), but the deformable model finds no static equilibrium: "
                "where the crack's faces open they hold nothing (no cohesion beyond the "
                "tensile strength), so the mass fails before its limit-equilibrium load")
            logger.warning(message)
            self.summary.warn(message)
        return (f"; the mass crack {crack} cuts off stands, its factor of safety on the crack "
                f"{safety.factor:.3f} ({safety.method})")

    @phase("geometry")
    def _discretize(self, new_segments: list[np.ndarray]) -> int:
        """Build (first step) or update the discretization; returns the number of parts."""
        self.bulk_current = False
        t0 = time.perf_counter()
        if self.disc is None:
            # the geometry is shared over the ranks (each cuts its window, cracks and growth
            # included); with contact every rank also holds the pieces along the faces
            self.disc = discretize(self.problem, self.comm, contact=self.law is not None)
            refuse_unsound(self.scene, self.problem, self.disc)
            self._say_geometry()
        else:
            # in place (the old tables take the new ones) unless the last stable state holds it
            self.disc, redone = rediscretize(self.problem, self.disc, new_segments, in_place=(
                self.stable is None or self.stable[0] is not self.disc))
            logger.info("static step %d: re-cut %d triangle(s), re-found %d cover(s)", self.step,
                        redone["triangles_recut"], redone["covers_refound"])
        self.timings["geometry"] += time.perf_counter() - t0
        disc = self.disc
        parts = disc.n_parts()
        self.summary.update(mesh=mesh_counts(disc), bodies=parts,
                            cracks=[{"points": c.points.tolist()} for c in self.problem.cracks])
        logger.info("static step %d: %d pieces, %d covers, %d unknowns, %d part(s)", self.step,
                    disc.n_pieces, disc.covers.n, disc.n_dofs, parts)
        return parts

    def _say_geometry(self) -> None:
        """Which path the geometry took, in the log and summary.json ``geometry``."""
        shared = self.disc.split is not None
        how = "windows" if shared else "whole"
        why = (f"each of {self.comm.size} ranks cuts its window of the grid"
               + (" and holds the pieces along the crack faces and interfaces for contact"
                  if shared and self.law is not None else "") if shared else "one rank")
        logger.info("static stage: geometry %s: %s", how, why)
        self.summary.update(geometry=how)

    def _whole_geometry(self) -> None:
        """A shared geometry that a crack path cut apart becomes the whole one on every rank
        (the separated state is written from it and the dynamic stage runs on it); the state
        handed over was carried onto the windows before (``_hand_over``)."""
        self.disc = discretize(self.problem)

    def _cut_held(self, parts: int) -> bool:
        """A crack path cut a body apart: True when every part cut off is held by supports in
        x and y (pmm.mechanisms.cut_off_parts): no free mass, nothing to slide, so the stage
        goes on on the cut geometry (its parts have a static equilibrium); the log and
        summary.json say so (``static.separated``, ``static.held_parts``)."""
        cut_off, held = cut_off_parts(self.disc, [d.fix for d in self.problem.dirichlet])
        if (cut_off & ~held).any():
            return False
        for e in self.events:
            if e["step"] == self.step:          # it cut through: nothing arrested it
                e["unstable"] = True
        at = (f" at water level {self.problem.water_level:g} m"
              if self.problem.water_level is not None else "")
        n = int(cut_off.sum())
        self.held_cut = (f"a crack path cut {self._cut_into(parts)} after {len(self.events)} "
                         f"event(s){at}, the part{'s' if n > 1 else ''} cut off held by "
                         f"supports (fixed in x and y): no free mass, nothing to slide")
        logger.info("static step %d: %s; the static stage goes on on the cut geometry",
                    self.step, self.held_cut)
        self.summary.update(static={"separated": True, "held_parts": n}, events=self.events)
        return True

    @phase("output")
    def _stop_separated(self, parts: int) -> None:
        """A crack path cut a body apart: write the cut geometry (unsolved: the detached part
        has no static equilibrium) and end the stage. With ``analysis.dynamic = "off"`` the
        cut is solved instead (``_solve_cut``): written solved when it holds, else the run
        fails (``_judge_cut``) after the unsolved step and the summary are written."""
        logger.info("static step %d: a crack path cut %s: the static stage ends", self.step,
                    self._cut_into(parts))
        t0 = time.perf_counter()
        for e in self.events:
            if e["step"] == self.step:          # it cut through: nothing arrested it
                e["unstable"] = True
        self.summary.update(events=self.events)
        cut = None
        if self.scene.analysis.dynamic == "off":    # no dynamic stage: the cut is solved
            cut = self._solve_cut()
            t0 = time.perf_counter()                # the solve and its step timed themselves
        else:
            self._hand_over()
        if self.disc.split is not None:
            self._whole_geometry()
        if cut is None or cut[1] is not None:       # not solved, or no equilibrium found
            self.outputs.write(float(self.step), self.problem, self.disc, None,
                               carried=self.carried)
            # one probe record per written step: the state the frame shows
            record_probes(self.scene, self.problem, self.disc, None, self.summary, self.comm,
                          stage="static", step=self.step, time=float(self.step),
                          carried=self.carried)
        self.timings["output"] += time.perf_counter() - t0
        crack = self.events[-1]["crack"] if self.events else 0
        # a mass the path cuts off onto another body rests on it too: no factor on the path
        # alone (as for the scene's own cracks, safety_of_cut_off)
        masses = detached_outlines(self.disc, [d.fix for d in self.problem.dirichlet])
        seat = other_body_seat(self.problem, masses)
        other = None if seat is not None else other_bounding_crack(self.problem, masses, crack)
        found = (separated_safety(self.scene, self.problem, self.disc, crack, masses)
                 if seat is None and other is None else None)
        safety, record = found if found is not None else (None, None)
        at = (f" at water level {self.problem.water_level:g} m"
              if self.problem.water_level is not None else "")
        reason = (f"separated: a crack path cut {self._cut_into(parts)} after "
                  f"{len(self.events)} event(s){at}")
        if seat is not None:
            logger.info("static stage: the mass crack %d cuts off rests on body '%s' too: no "
                        "factor of safety on the crack path alone", crack, seat)
            reason += (f"; the mass crack {crack} cuts off rests on body '{seat}' too, so it "
                       "has no factor of safety on the crack path alone")
        elif other is not None:
            logger.info("static stage: the mass crack %d cuts off is bounded by crack %d too: "
                        "no factor of safety on the path of crack %d alone", crack, other, crack)
            reason += (f"; the mass crack {crack} cuts off is bounded by crack {other} too "
                       f"(more than a mesh size of its outline), so it has no factor of safety "
                       f"on the path of crack {crack} alone")
        elif safety is None:
            reason += "; no limit-equilibrium factor of safety on this path (see the log)"
        else:
            reason += f"; factor of safety {safety.factor:.3f} ({safety.method})"
            if safety.factor >= FS_CAP:
                reason += ": the path holds the block in its seat at any strength"
                if safety.overturning is not None:
                    reason += (f" (about its foot the loads' moment out of the slope is "
                               f"{safety.overturning:.2f} of their moment back into it)")
                if self.dynamic_start and self.dynamic_start.get("unstable_events"):
                    message = ("static stage: the separated mass is held as a rigid block at any "
                               "strength, but the dynamic stage starts from the equilibrium "
                               "before the cut, in which the ligament the unstable events cut "
                               "still carried it: on the cut geometry the mass starts out of "
                               "balance, and its motion begins as that release")
                    logger.warning(message)
                    self.summary.warn(message)
            logger.info("static stage: the separated mass weighs %.4g kN/m; its factor of "
                        "safety on the crack path is %.3f (%s; water force %.4g kN/m)",
                        safety.weight / 1e3, safety.factor, safety.method,
                        safety.water_force / 1e3)
        self.summary.update(static={"steps": self.step + 1, "events": len(self.events),
                                    "separated": True, "outcome": "separated",
                                    "reason": reason, "dynamic_start": self.dynamic_start,
                                    "factor_of_safety": None if safety is None else safety.factor,
                                    "safety": record},
                            tips=[])
        failed = self._judge_cut(cut, reason, safety) if cut is not None else None
        self._save()
        self.separated = True
        self.solved = None
        if failed is not None:
            raise failed

    def _cut_into(self, parts: int) -> str:
        """What a cut made, in words: "the body into 2 parts" in a scene of one body, else
        "body 'top' into 2 parts", the parts of the body the last event's segment lies in (the
        parts of the material, summary.json ``bodies``, count the bodies left whole too)."""
        problem = self.problem
        if len(problem.bodies) < 2 or not self.events:
            return f"the body into {parts} parts"
        e = self.events[-1]
        middle = shapely.points(0.5 * (np.asarray(e["from"]) + np.asarray(e["to"])))
        b = int(np.argmin(shapely.distance(problem.bodies, middle)))
        n = int(body_parts(self.disc, len(problem.bodies))[b])
        name = problem.body_names[b] if b < len(problem.body_names) else f"body{b}"
        return f"body '{name}' into {n} parts"

    def _solve_cut(self) -> tuple[ContactResult | None, SolverError | None]:
        """With ``analysis.dynamic = "off"`` no dynamic stage takes over a mass cut off: solve
        the cut geometry statically, the path's new faces in contact with the crack's joint
        law, the water as the problem loads it, the contact states carried from the last solve
        (``_solve``). In equilibrium, that state is the cut's static step (written, probes
        recorded): (its contact, None). Else (None, the error: NoStaticEquilibrium naming the
        motion, or another SolverError), and the last equilibrium carried onto the cut geometry
        (``carried``) fills the unsolved step, as when the dynamic stage takes over."""
        logger.info("static step %d: analysis.dynamic = \"off\": the static stage solves the "
                    "cut geometry", self.step)
        self._release_solution()
        try:
            sol, contact = self._solve()
        except SolverError as err:
            if self.stable is not None:
                disc, piece_u = self.stable[:2]
                self.carried = self._carried(disc, piece_u)
            return None, err
        self._write(sol, contact, [])
        return contact, None

    def _judge_cut(self, cut: tuple[ContactResult | None, SolverError | None], reason: str,
                   safety: Safety | None) -> SolverError | None:
        """The static solve of the cut (``_solve_cut``) in summary.json: in equilibrium, the
        reason (``reason``, the cut's) says the mass cut off is held on the path (by how many
        of the path's contact points): None. Else the run's error: the solve's (the motion),
        then the cut and its factor of safety. A limit-equilibrium factor that disagrees with
        the solve (1 or more without equilibrium, below 1 with it) gets a warning."""
        contact, err = cut
        crack = self.events[-1]["crack"] if self.events else 0
        if err is None:
            where, points = held_where(contact, crack)
            clause = (f"the cut-off mass is held in equilibrium{where} (analysis.dynamic = "
                      "\"off\": the static solve of the cut geometry, its new faces in contact "
                      f"with the crack's joints and the water as loaded, converged{points})")
            logger.info("static stage: %s", clause)
            reason += f"; {clause}"
            self.summary.update(static={"reason": reason})
            if safety is not None and safety.factor < 1.0:
                self._disagree(f"the static solve of the cut geometry holds the mass crack "
                               f"{crack} cut off, but its limit-equilibrium factor of safety "
                               f"on the path is {safety.factor:.3f} ({safety.method})")
            return None
        message = (f"{err}; on the cut geometry: {reason.removeprefix('separated: ')}; with "
                   "analysis.dynamic = \"off\" no dynamic stage takes over")
        failed = (NoStaticEquilibrium(message, err.motions)
                  if isinstance(err, NoStaticEquilibrium) else SolverError(message))
        failed.__cause__ = err
        if isinstance(err, NoStaticEquilibrium) and safety is not None and safety.factor >= 1.0:
            self._disagree(f"the mass crack {crack} cut off has a limit-equilibrium factor of "
                           f"safety of {safety.factor:.3f} ({safety.method}, the whole path "
                           "holding with its c and phi), but the static solve of the cut "
                           "geometry finds no static equilibrium: where the path's faces open "
                           "they hold nothing (no cohesion beyond the tensile strength)")
        return failed

    def _disagree(self, message: str) -> None:
        """A warning (log and summary.json) that the limit equilibrium and the solve differ."""
        message = f"static stage: {message}"
        logger.warning(message)
        self.summary.warn(message)

    def _hand_over(self, cause: str | None = None) -> None:
        """The state the dynamic stage starts from once a path cut a body apart (``carried``,
        ``static.dynamic_start``): the first solve at the final level, the last equilibrium
        before the run of events that cut through, carried onto the cut geometry (each cut only
        subdivides pieces, so one carry from that discretization is the chain of carries
        through every re-cut). ``cause``: another end of the stage while tips still grow (the
        words of max_events); the state is carried onto the grown geometry alike, or is the
        last solve itself when it was the first at its level."""
        if self.stable is None:
            return
        disc, piece_u, step, level, before = self.stable
        self.start_parted = self.stable_parted      # that solve's parted bonds
        run = self.events[before:]
        onto = "the cut geometry" if cause is None else "the grown geometry"
        if cause is not None and not run:       # the last solve is the level's first
            self._record_start(step, level, before, [], "max_events",
                               f"{cause}, at the first solve of its level; the dynamic stage "
                               f"starts at rest from static step {step}, that equilibrium")
            return
        self.carried = self._carried(disc, piece_u)
        unstable = [before + k + 1 for k, e in enumerate(run) if e.get("unstable")]
        at = f" at water level {level:g} m" if level is not None else ""
        if len(unstable) == len(run):
            why = (f"growth{at} did not arrest: event{'s' if len(run) > 1 else ''} "
                   f"{before + 1}{f'-{len(self.events)}' if len(run) > 1 else ''} "
                   f"unstable (at a fixed load the crack runs through in milliseconds; the "
                   f"ground does not pass through the static solutions on the shrinking "
                   f"ligament)")
        else:                       # a crack arrested while another ran on to the cut
            why = (f"the first solve{at}, before the events that cut through" if cause is None
                   else f"the first solve{at}, before the events since")
        if cause is not None:
            why = f"{cause}: {why}"
        self._record_start(step, level, before, unstable,
                           "separated" if cause is None else "max_events",
                           f"{why}; the dynamic stage starts at rest from static step {step}, "
                           f"the equilibrium solved before event {before + 1}, carried onto "
                           f"{onto}")

    def parted_start(self) -> tuple | None:
        """(points, parted) of the static solve the dynamic stage starts from (the one
        ``static.dynamic_start`` names; else the last solve): its bonds that parted stay
        parted in the dynamic stage (pmm.contact.motion.MovingContact.inherit_parted). A
        start carried from the level's first solve takes that solve's parted set, not the
        later ones of the run of events the ground does not pass through."""
        return self.start_parted if self.dynamic_start is not None else self.written_parted

    def _carried(self, disc: Discretization, piece_u: np.ndarray) -> np.ndarray:
        """A solution on ``disc`` (its pieces' cover values) carried onto the current geometry,
        every cover on every rank."""
        if self.disc.split is not None:     # each rank carries onto its window, then gathered
            from .parallel.geometry import carried_covers_shared
            return carried_covers_shared(disc, piece_u, self.disc)
        return carried_covers(disc, piece_u, self.disc)

    def last_equilibrium(self, why: str) -> np.ndarray | None:
        """After a solve found no static equilibrium (``why``): the state the dynamic stage
        starts from at rest, every cover on every rank (collective). The last solve when it is
        on this geometry (the level before stood: the water rose past what the ground holds);
        else the first solve at this level carried onto the geometry its events made
        (``stable``); else None (the first solve failed: rest at u = 0). Starting from rest at
        u = 0 instead would apply the weight anew and kick the bodies (a block on an incline
        7.5 mm/s at once). Records ``static.dynamic_start``, cause ``"no_equilibrium"``."""
        onto = ""
        if self.equilibrium is not None and self.equilibrium[0] == len(self.events):
            before, step, level, owned = self.equilibrium
            start = np.concatenate(self.comm.allgather(owned))
            self.start_parted = self.written_parted
        elif self.stable is not None:
            disc, piece_u, step, level, before = self.stable
            start, onto = self._carried(disc, piece_u), ", carried onto the grown geometry"
            self.start_parted = self.stable_parted
        else:
            return None
        at = f" at water level {level:g} m" if level is not None else ""
        self._record_start(step, level, before, [], "no_equilibrium",
                           f"{why}; the dynamic stage starts at rest from static step {step}, "
                           f"the last equilibrium{at}{onto}")
        return start

    def _record_start(self, step: int, level: float | None, before: int, unstable: list[int],
                      cause: str, reason: str) -> None:
        """``static.dynamic_start``: the static step the dynamic stage starts from, and why."""
        self.dynamic_start = {"static_step": step, "water_level": level, "events_before": before,
                              "unstable_events": unstable, "cause": cause, "reason": reason}
        logger.info("static stage: %s", reason)

    @phase("solve")
    def _solve(self) -> tuple[StaticSolution, ContactResult | None]:
        """Assemble (or patch) the bulk system and solve, with the open-close iteration when
        something can touch."""
        problem, disc, world = self.problem, self.disc, PETSc.Comm(self.comm)  # the run's ranks
        t0 = time.perf_counter()
        points = phase("contact")(contact_points)(problem, disc) if self.law is not None else None
        pairs = couplings(points, disc) if points is not None else None
        if not self.bulk_current:      # else only the water rose: the bulk system stands
            previous = self.bulk
            # patched only across an event: on the same discretization the face loads changed
            self.bulk = (assemble_static(problem, disc, world, self.law is None, pairs)
                         if previous is None or self.bulk_disc is disc else
                         reassemble_static(problem, disc, previous, world, pairs,
                                           in_place=True))
            self.bulk_disc = disc
            if world.getSize() > 1:     # the local CSR (a second copy of the rank's rows) only
                self.bulk.dist.csr = None   # serves to patch a one-rank system after an event
            if previous is not None:
                previous.destroy()
            del previous    # else this frame keeps its layout and tables through the solves
            self.bulk_current = self.law is not None or not problem.cracks
        self.timings["assemble"] += time.perf_counter() - t0
        contact = None
        if self.law is not None:
            before = self.last[1] if self.last is not None else None
            start = (carried_states(before.points, before.state, before.slip_sign, points,
                                    problem.h) if before is not None else None)
            parted = (carried_parted(before.points, before.parted, points, problem.h)
                      if before is not None and before.parted is not None else None)
            contact = phase("contact")(solve_with_contact)(
                problem, disc, world, self.law, self.scene.contact.max_iterations,
                log=lambda it, changed, n: logger.info(
                    "  open-close %d: %d open, %d stick, %d slip, %d changed", it, n["open"],
                    n["stick"], n["slip"], changed), assembly=self.bulk, points=points,
                start=start, parted=parted)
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
        for note in sol.warnings:
            logger.warning(note)
            self.summary.warn(note)
        self._check_small_strain(sol)
        return sol, contact

    def _release_solution(self) -> None:
        """Let the last solve's solution go before the next assembly and solves: this solve
        replaces it, and after an event it is on the old discretization. Its arrays (the rank's
        cover values, the whole solution gathered on every rank, its layout's tables) would
        otherwise be alive beside GAMG's set-up. With contact its points' states stay (the
        next iteration starts from them)."""
        self.solved = None
        if self.last is not None:
            _, contact, states = self.last
            if contact is not None:
                contact = dataclasses.replace(contact, solution=None)
            self.last = (None, contact, states)

    def _check_small_strain(self, sol: StaticSolution) -> None:
        """Warn (once per stage, pmm.small_strain) when the largest strain or rotation away
        from the singular points (re-entrant corners, crack tips) is beyond small strain."""
        pieces = sol.layout.pieces
        near = near_singular(self.disc, pieces, singular_points(self.problem),
                             SINGULAR_NEAR_H * self.problem.h)
        mine = largest(self.disc, pieces, sol.piece_u(), near)
        found = {key: max((g[key] for g in self.comm.allgather(mine)), key=lambda v: v[0])
                 for key in mine}
        self.small_strain.add(self.step, found)

    @phase("criterion")
    def _judge_tips(self, sol: StaticSolution, contact: ContactResult | None) -> list[TipState]:
        if self.fracture is None:
            return []
        f = self.fracture
        states = evaluate_tips(self.problem, self.disc,
                               sol.all_piece_u(self.disc.covers.piece_covers), f.method, f.r0,
                               self.initial_length, contact, f.growth_length)
        for st in states:
            logger.info("  tip of crack %d at (%.3f, %.3f)%s: sigma_theta_max %.4g Pa of %.4g, "
                        "kink %.1f deg, K_I %.4g, K_II %.4g, T %.4g%s", st.tip.crack,
                        *st.tip.point, " (closed: the faces touch)" if st.closed else "",
                        st.sigma_theta_max, st.strength, np.degrees(st.kink), st.K_I, st.K_II,
                        st.T, ": grows" if st.grows else "")
            ring = short_ring_message(self.problem, st.tip, st.radius)
            if ring is not None and not self.short_ring_warned:
                self.short_ring_warned = True
                message = f"static step {self.step}: tip of crack {st.tip.crack}: {ring}"
                logger.warning("  %s", message)
                self.summary.warn(message)
            if st.kink_at_edge:
                message = (f"static step {self.step}: tip of crack {st.tip.crack}: the largest "
                           f"sigma_theta is at the edge of the search range "
                           f"({np.degrees(st.kink):.0f} deg): the kink is limited to it")
                logger.warning("  %s", message)
                self.summary.warn(message)
        return states

    @phase("output")
    def _write(self, sol: StaticSolution, contact: ContactResult | None,
               states: list[TipState]) -> None:
        t0 = time.perf_counter()
        self.solved = sol
        self.equilibrium = (len(self.events), self.step, self.problem.water_level,
                            sol.cover_u[:sol.layout.n_owned].copy())
        self.written_parted = parted_points(contact)
        self.outputs.write(float(self.step), self.problem, self.disc, sol, contact)
        record_probes(self.scene, self.problem, self.disc, sol, self.summary, self.comm,
                      stage="static", step=self.step, time=float(self.step))
        self.timings["output"] += time.perf_counter() - t0
        self.summary.update(static={"steps": self.step + 1, "events": len(self.events),
                                    "separated": self.held_cut is not None},
                            tips=[st.record() for st in states])
        if contact is not None:
            self.summary.update(contact={"iterations": contact.iterations, **contact.counts(),
                                         "parted": int(np.sum(contact.parted))})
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
            self.max_events_reached = True
            logger.warning("static stage: max_events = %d reached with tips still growing",
                           self.fracture.max_events)
            return []
        return step_events(self.problem, most_critical(growing, room), self.fracture.growth_length)

    @phase("events")
    def _grow(self, new: list[Event]) -> list[np.ndarray]:
        """Apply the events; returns their segments (what the discretization must re-cut)."""
        self.problem = apply_events(self.problem, new)
        self.step += 1
        if self.critical_level is None and self.problem.water_level is not None:
            self.critical_level = self.problem.water_level
            logger.info("static stage: growth starts at water level %g m (critical)",
                        self.critical_level)
            self.summary.update(static={"critical_water_level": self.critical_level})
            message = first_level_critical(self.levels, self.critical_level)
            if message is not None:
                logger.warning("static stage: %s", message)
                self.summary.warn(message)
        for ev in new:
            self.events.append(ev.record(self.step))
            logger.info("event %d: crack %d grows from (%.3f, %.3f) to (%.3f, %.3f) at %.1f deg%s",
                        len(self.events), ev.crack, *ev.start, *ev.end,
                        wrap_degrees(np.degrees(ev.angle)),
                        (" and runs out (extended to meet what lay just beyond)" if ev.extended
                         else " and runs out") if ev.clipped else "")
        self.summary.update(events=self.events)
        return [np.stack([ev.start, ev.end]) for ev in new]

    def _save(self) -> None:
        self.timings["total"] = time.perf_counter() - self.t_start
        self.summary.set_timings(self.timings)
        self.summary.write()


def parted_points(contact: ContactResult | None) -> tuple | None:
    """(points, all True) of the contact points of ``contact`` whose bond parted, or None
    when none did (the parted ones only: the dynamic stage needs no more)."""
    if contact is None or contact.parted is None or not np.any(contact.parted):
        return None
    keep = np.asarray(contact.parted, dtype=bool)
    p = contact.points
    points = dataclasses.replace(p, **{f.name: getattr(p, f.name)[keep]
                                       for f in dataclasses.fields(p)})
    return points, np.ones(len(points), dtype=bool)


def most_critical(growing: list[TipState], room: int) -> list[TipState]:
    """The ``room`` growing tips that grow when max_events leaves room for fewer than all:
    the furthest above their strength (sigma_theta_max / strength), in their own order, so
    that the order of the cracks in the scene file does not choose them."""
    if room >= len(growing):
        return growing
    ratio = [st.sigma_theta_max / st.strength if st.strength > 0 else np.inf for st in growing]
    keep = sorted(sorted(range(len(growing)), key=lambda i: -ratio[i])[:room])
    return [growing[i] for i in keep]


def first_level_critical(levels: tuple, critical: float | None) -> str | None:
    """The warning when growth starts at the first level of a rain: the level reported as
    critical is then only an upper bound of it (the crack may grow at lower water too)."""
    if len(levels) < 2 or critical is None or critical != levels[0]:
        return None
    return (f"growth started at the first water level ({critical:g} m, water.start_level): "
            f"the critical water level is at or below it; a lower start_level finds it")


def separated_safety(scene: Scene, problem: Problem, disc: Discretization, crack: int,
                     masses: list[np.ndarray] | None = None) -> tuple[Safety, dict] | None:
    """Limit-equilibrium factor of safety of the detached mass on the crack path that cut it
    off: the crack's joint law (its own, else [joints]) c and phi on every segment, the
    model's crack water (pmm.fem.tractions crack_water: it drains at the cut's exit). The
    lowest over the detached masses (``masses``: their outlines, detached_outlines, when the
    caller has them), with its summary record (``interlocked``: the path steps back against
    its run-out, see ``turns_back``); None when it cannot be formed."""
    if masses is None:
        masses = detached_outlines(disc, [d.fix for d in problem.dirichlet])
    if not masses:
        logger.info("static stage: the parts the cracks cut off are held by supports: no free "
                    "mass, no factor of safety")
    if not masses or scene.joints is None:
        return None
    path = np.asarray(problem.cracks[crack].points, float)
    flip = path[-1, 0] < path[0, 0]                   # the mass moves towards -x: mirror
    mirror = np.array([-1.0 if flip else 1.0, 1.0])
    law = crack_joints(scene, crack)                  # the crack's own law, else [joints]
    c, tp = law.cohesion, np.tan(np.radians(law.friction_angle))
    gamma = problem.materials[int(problem.body_material[0])].unit_weight
    water_in = crack_water(problem, crack)

    def fs(ring: np.ndarray, line: np.ndarray) -> Safety:
        surface, cs, ts = split_at_level(line * mirror, problem.water_level, c, tp)
        water = (water_in.pressure(surface * mirror) if water_in is not None
                 else np.zeros(len(surface)))
        return factor_of_safety(ring * mirror, surface, cs, ts, water, gamma,
                                inset=CONTACT_INSET_H * problem.h)

    results = []
    for ring in masses:
        try:
            results.append(fs(ring, path))
        except ValueError as err:
            logger.warning("static stage: no factor of safety for a separated mass: %s", err)
    if not results:
        return None
    safety = min(results, key=lambda r: r.factor)
    record = safety.record()
    for part in record.get("seat", []):         # back from the mirrored frame
        part["from"], part["to"] = ((np.asarray(part[k]) * mirror).tolist() for k in ("from", "to"))
    return safety, {**record, "interlocked": turns_back(path * mirror)}


def held_where(contact: ContactResult | None, crack: int) -> tuple[str, str]:
    """Where a solved cut holds its mass, for the reason: (" on the path", ": 5 of 112 contact
    points of crack 0 closed"); other cracks' and the bodies' interfaces' points too when
    there are any (a column on another body: " on another body", ": 0 of 38 contact points of
    crack 0, 12 of 40 between bodies closed")."""
    if contact is None:
        return "", ""
    closed = contact.state != OPEN
    on_crack = contact.points.crack
    groups = [("on the path", on_crack == crack, f"contact points of crack {crack}"),
              ("on other cracks", (on_crack >= 0) & (on_crack != crack), "on other cracks"),
              ("on another body", on_crack < 0, "between bodies")]
    where = [w for w, on, _ in groups if closed[on].any()]
    counts = [f"{int(closed[on].sum())} of {int(on.sum())} {what}"
              for k, (_, on, what) in enumerate(groups) if k == 0 or on.any()]
    return (" " + " and ".join(where) if where else ""), ": " + ", ".join(counts) + " closed"


def outline_band(problem: Problem, mass: shapely.Polygon) -> shapely.Polygon:
    """The band within a hundredth of h of a mass's outline: what lies on the outline, to the
    round-off of the cut."""
    return shapely.buffer(mass.exterior, 0.01 * problem.h)


def bounding_crack(problem: Problem, masses: list[np.ndarray]) -> int | None:
    """The crack that bounds the masses (rings) over the greatest length (within a hundredth
    of h of their outlines), or None when no crack bounds any: a body apart from the start (a
    block on an incline) has no crack path to judge."""
    if not masses:
        return None
    near = shapely.union_all([outline_band(problem, shapely.polygons(m)) for m in masses])
    points = [np.asarray(c.points, float) for c in problem.cracks]   # of any vertex counts
    lines = shapely.linestrings(np.concatenate(points),
                                indices=np.repeat(np.arange(len(points)), [len(p) for p in points]))
    along = shapely.length(shapely.intersection(lines, near))
    total = shapely.length(lines)
    best = int(np.argmax(along))
    return best if along[best] > 0.5 * total[best] else None


def other_body_seat(problem: Problem, masses: list[np.ndarray]) -> str | None:
    """The name of a body other than its own that a mass (ring) rests on along more than a
    mesh size of its outline (within a hundredth of h), or None: the limit equilibrium on the
    crack alone does not hold such a mass (the interface between the bodies is not in it), so
    it gets no factor rather than a wrong one."""
    names = problem.body_names or tuple(f"body {k}" for k in range(len(problem.bodies)))
    for ring in masses:
        mass = shapely.polygons(ring)
        own = shapely.contains(problem.bodies, shapely.point_on_surface(mass))
        near = outline_band(problem, mass)
        along = shapely.length(shapely.intersection(
            [b.exterior for b in problem.bodies], near))
        along[own] = 0.0
        if along.max(initial=0.0) > problem.h:
            return names[int(np.argmax(along))]
    return None


def other_bounding_crack(problem: Problem, masses: list[np.ndarray], crack: int) -> int | None:
    """A crack other than ``crack`` that bounds a mass (ring) along more than a mesh size of
    its outline (within a hundredth of h), or None: the limit equilibrium on the path of
    ``crack`` alone leaves out that crack's faces, which hold the mass or push it (a column
    cut off between two tension cracks: 0.708 on one of them while the other confines it)."""
    for ring in masses:
        near = outline_band(problem, shapely.polygons(ring))
        for k, c in enumerate(problem.cracks):
            along = shapely.length(shapely.intersection(
                shapely.linestrings(np.asarray(c.points, float)), near))
            if k != crack and along > problem.h:
                return k
    return None


def why_it_stands(problem: Problem, judged: bool, contact: ContactResult | None,
                  states: list[TipState]) -> str:
    """Why no tip grows, one clause per tip: how much of its crack is in contact, and its
    sigma_theta against the strength, at the current water level."""
    if not judged:
        return "no [fracture]: the tips are not judged"
    if not states:
        return "no crack tip inside a body" if problem.cracks else "no crack"
    at = (f" at water level {problem.water_level:g} m" if problem.water_level is not None
          else "")
    clauses = []
    for st in states:
        k = st.tip.crack
        stress = (f"sigma_theta {st.sigma_theta_max / 1e3:.1f} kPa against "
                  f"{st.strength / 1e3:.1f}{at}")
        if contact is None:
            clauses.append(f"crack {k}: {stress}")
            continue
        on = contact.points.crack == k
        n, closed = int(on.sum()), int(np.sum(contact.state[on] != 0))
        shut = "closed" if closed == n else "open" if closed == 0 else "partly open"
        clauses.append(f"crack {k} {shut}: {closed} of {n} points in contact, {stress}")
    return "; ".join(clauses)


def record_probes(scene: Scene, problem: Problem, disc: Discretization, sol, summary: Summary,
                  comm: MPI.Comm, stage: str, step: int, time: float,
                  carried: np.ndarray | None = None) -> None:
    """Gather each probe's values from the rank that holds it into the summary; ``sol`` None:
    a step written unsolved, the probes take the state ``carried`` onto it (every cover, on
    every rank; None: no values), as its frame shows it."""
    if not scene.probes:
        return
    points = [np.asarray(p.point, float) for p in scene.probes]
    if sol is None:
        gathered = [carried_probe_values(problem, disc, carried, points)]
    else:
        gathered = comm.allgather(probe_values(problem, disc, sol, points))
    for k, probe in enumerate(scene.probes):
        found = next((g[k] for g in gathered if g[k] is not None), None)
        record = {"stage": stage, "step": step, "time": time,
                  "displacement": found["displacement"] if found else None,
                  "stress": found["stress"] if found else None}
        summary.add_probe(probe.name, record)
