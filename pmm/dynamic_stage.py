"""The dynamic stage: Newmark time stepping of M a + K u = f + f_contact, bodies in contact.

One method per step of the loop (``run``): find the contact pairs at the current positions,
take the Newmark step with the open-close iteration inside it, control the step size, record
(probes every step, energy and the series every ``output.every`` steps), show progress.

Newmark in increments: with the predictor p = dt v_n + dt^2 (1/2 - beta) a_n, the step solves

    (K + M / (beta dt^2) + C) du = f - K u_n + M p / (beta dt^2) + f_C

(C, f_C: the contact springs and forces of the step's states, pmm.contact.motion), then
a_{n+1} = (du - p) / (beta dt^2), v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1}),
u_{n+1} = u_n + du (sfepy's NewmarkTS has the same predictor / corrector on a cached
effective matrix). Why a loop on one KSP and not a TS: pmm.solvers.dynamic.

With gamma = 2 beta (the default 1/4, 1/2) the contact forces are taken at the step's end only
(the springs and their forces times 1 / (2 beta), M a_n replaced by the smooth force
f - K u_n - the rotation correction) and v_{n+1} = 2 du / dt - v_n: no acceleration is stored,
and a step gains no energy at a contact that opens or closes (``_predictor``).

Time: the stage's own time t runs from 0 to ``[dynamic] duration``; the series and the probes
get the physical time ``offset + t``, with ``offset`` the number of static steps before it
(0 without a static stage), so the time axis continues after the static steps (0, 1, 2, ...).

Start: from the last solved static state, at rest (v0 = 0): on the same discretization when
the static stage ended in equilibrium ("on"); carried onto the cut geometry when a crack path
cut a body apart (pmm.snapshot.carried_covers, the map the separated output step shows), so
that the stable part starts in equilibrium and only the released mass accelerates; likewise,
onto the grown geometry, the last equilibrium when max_events stopped growth that had not
arrested ("on"; StaticStage._hand_over). a0 comes
from the force out of balance at u0 (f - K u0, the rotation correction, the contact springs of
the faces that touch at u0). Without a static solution (none found, or no static stage): from
rest at u = 0 with the loads applied at t = 0.

Bodies move by their cover displacements: the current position of a point of a piece is its
reference position plus the piece's interpolated displacement (the affine image of the
reference piece under its three covers), and contact is found on those positions at every
step. K is built once on the reference geometry; the internal force adds each piece's rigid-
rotation correction (pmm.fem.rotation: co-rotated strain, so a rigid turn leaves no stress),
solved as a fixed point together with the open-close iteration, and the operator takes the
turned stiffness when pieces have turned by TURN since it was built. The loads keep their
reference directions.

Checkpoints ([output] checkpoint_every): pmm.checkpoint writes the whole state after every
n-th step; a stage built with ``resume`` (a checkpoint) takes it instead of computing a0 and
goes on from the step after it, without recording the checkpoint's step again.
"""

from __future__ import annotations

import time

import numpy as np
from mpi4py import MPI

from .contact.law import STATE_NAMES
from .contact.motion import MovingContact
from .discretize import Discretization
from .io import Summary
from .log import logger
from .problem import Problem
from .profiling import phase
from .scene import Scene
from .solvers.dissipation import StiffnessDamping
from .solvers.dynamic import DynamicSolver, dynamic_options
from .solvers.dynamic_start import dynamic_start
from .solvers.static import SolverError, StaticSolution
from .static_stage import record_probes

#: m/s^2: turns a unit weight into a density when the scene's gravity is 0
STANDARD_GRAVITY = 9.81
#: a step is cut by this factor when it does not settle or moves too far
CUT = 0.3
#: a step must not move any point more than this fraction of h
MAX_MOVE = 0.25
#: a move that a step cut by CUT does not shrink below this fraction of is not resolved by
#: smaller steps (a jump, not a motion) ...
UNRESOLVED = 0.6
#: ... and this many such cuts in a row end the stage
UNRESOLVED_CUTS = 3
#: after this many quiet steps the step grows back (by 1 / CUT, at most to time_step)
QUIET_STEPS = 10
#: smallest step, relative to time_step, before the stage gives up
MIN_STEP = 1e-6
#: the rotation correction's fixed point: at most this many iterations (without contact) ...
ROTATION_IT = 30
#: ... to this change of the correction relative to the step's right-hand side (or the loads)
ROTATION_RTOL = 1e-8
#: the operator is built again with the pieces' rotation when one turned this much (rad)
TURN = 0.05
#: pieces turned by less than this (rad) take no rotation correction
THETA_MIN = 1e-6
#: seconds of wall clock between two progress lines
PROGRESS_EVERY = 3.0


def densities(scene: Scene, summary: Summary | None = None) -> np.ndarray:
    """Density of each material: given (with a warning when it is more than 1 % off
    unit_weight / gravity), or unit_weight / gravity; with gravity = 0, unit_weight / 9.81
    (standard gravity), with a warning; a material without either fails."""
    out = []
    for name, m in scene.materials.items():
        if m.density is not None:
            out.append(m.density)
            implied = m.unit_weight / scene.gravity if scene.gravity > 0 else 0.0
            if summary is not None and implied > 0 and abs(m.density / implied - 1) > 0.01:
                summary.warn(f"material '{name}': density {m.density:.6g} kg/m^3 is not "
                             f"unit_weight / gravity = {implied:.6g}: the weight is "
                             f"unit_weight, the inertia density, so a free body falls at "
                             f"{m.unit_weight / m.density:.4g} m/s^2, not {scene.gravity:g}")
        elif scene.gravity > 0 and m.unit_weight > 0:
            out.append(m.unit_weight / scene.gravity)
        elif m.unit_weight > 0:
            out.append(m.unit_weight / STANDARD_GRAVITY)
            if summary is not None:
                summary.warn(f"material '{name}': gravity = 0, so the dynamic stage takes the "
                             f"density unit_weight / {STANDARD_GRAVITY} = {out[-1]:.6g} kg/m^3 "
                             "(give density to set it)")
        else:
            raise SolverError(f"material '{name}' has no mass for the dynamic stage: give "
                              "density (or set analysis.dynamic = \"off\")")
    return np.array(out, float)


class DynamicStage:
    """One run of the dynamic stage from a state of ``disc`` (``start``: cover displacements
    (ncovers, 2) of every cover, or None for rest at u = 0; ``parted``: the static contact
    points whose bond parted in the solve it starts from, and their mask, or None)."""

    def __init__(self, scene: Scene, problem: Problem, disc: Discretization, outputs,
                 summary: Summary, comm: MPI.Comm, timings: dict[str, float],
                 offset: float, start: np.ndarray | None = None, world=None, resume=None,
                 parted: tuple | None = None):
        from petsc4py import PETSc
        self.scene, self.problem, self.disc, self.outputs = scene, problem, disc, outputs
        self.summary, self.comm, self.timings = summary, comm, timings
        self.offset = float(offset)
        self.cfg = scene.dynamic
        self.every = scene.output.every
        self.beta, self.gamma = self.cfg.beta, self.cfg.gamma
        self.damping = StiffnessDamping(self.cfg.stiffness_damping)
        self.damping_work = 0.0
        dynamic_options()
        t0 = time.perf_counter()
        self.solver = DynamicSolver(problem, disc, world or PETSc.COMM_WORLD,
                                    densities(scene, summary))
        n = disc.n_dofs
        self.u = np.zeros(n) if start is None else np.asarray(start, float).ravel().copy()
        self.v = np.zeros(n)
        self.f = self.solver.external()
        self.load_norm = float(np.linalg.norm(self.f))    # the rotation fixed point's floor
        self.rotation = Rotation(problem, disc, self.solver.layout.pieces, comm)
        self.turned = np.zeros(len(self.solver.layout.pieces))  # the angles it was built at
        self.contact = (MovingContact(scene, problem, disc) if _can_touch(scene, problem, disc)
                        else None)
        if self.contact is not None and parted is not None:   # static bonds stay parted
            self.contact.inherit_parted(*parted)
        self.points = MaterialPoints(disc, self.contact)
        self.jumps: list[tuple[float, float]] = []      # (dt, move) of the cuts in a row
        #: gamma = 2 beta (the default 1/4, 1/2): the contact force of a step is taken at its
        #: end (``_contact_weight``) and the state is (u, v) (``_hand_over``); beta 1/2,
        #: gamma 1 takes it there already and keeps the stored-acceleration form
        self.end_contact = abs(self.gamma - 2.0 * self.beta) <= 1e-12 and self.beta != 0.5
        self.a: np.ndarray | None = None        # the stored acceleration (gamma != 2 beta)
        self._smooth0: np.ndarray | None = None  # the rotation correction at u (end_contact)
        if resume is None:
            self.u = dynamic_start(self)        # a static equilibrium settled in this model
            if not self.end_contact:            # with the contact force at the end the first
                force = self._start_force()     # step takes F_s(u0) itself (``_predictor``)
                self.a = self.solver.initial_acceleration(
                    force, 1.0 / (self.beta * self.cfg.time_step ** 2))
        self.timings["assemble"] += time.perf_counter() - t0
        self.t, self.dt, self.step, self.quiet = 0.0, self.cfg.time_step, 0, 0
        self.energy: list[dict] = []
        self.friction_work = 0.0
        self.history: list[list[float]] = []
        self.probe_rows_written = 0
        self.iterations = 0             # open-close iterations, summed over the steps
        self.checkpoints = None         # pmm.checkpoint.Writer, with [output] checkpoint_every
        if scene.output.checkpoint_every > 0:
            from .checkpoint import Writer, geometry_record
            self.checkpoints = Writer(self, scene.output.checkpoint_every,
                                      outputs.pieces.directory,
                                      geometry_record(problem, summary.data["events"]))
        self.resumed = resume           # the pmm.checkpoint.Found it continues from
        if resume is not None:
            from .checkpoint import restore
            restore(self, resume)

    def _start_force(self) -> np.ndarray:
        """The force out of balance at the start, f - K u0 - the rotation correction + the
        contact forces at u0 (the springs of the faces that touch there): a state in
        equilibrium starts with a0 = 0, and what a cut released accelerates."""
        if not self.u.any():
            return self.f.copy()
        force = self.f - self.solver.mult("K", self.u) - self.rotation.force(self.u)[0]
        if self.contact is not None:
            self.contact.search(self.u, np.zeros_like(self.u))
            force += self.solver.contact_vector(self.contact.terms(), len(force))
            self.contact.reset_step()
        return force

    def run(self) -> None:
        try:
            logger.info("dynamic stage: %d covers, duration %g s, time step %g s, beta %g, "
                        "gamma %g%s", self.disc.covers.n, self.cfg.duration, self.dt, self.beta,
                        self.gamma, ", contact search on" if self.contact else "")
            if self.resumed is None:
                self._record(written=True)
            else:
                logger.info("dynamic stage: restarted from the checkpoint of step %d (t = %.6g "
                            "s, written on %s rank(s)) in %s", self.step, self.t,
                            self.resumed.state.get("ranks"), self.resumed.path)
            wall0 = last = time.perf_counter()
            end = self.cfg.duration * (1 - 1e-12)
            self._first = (self.step, self.t)      # where this run's steps begin
            while self.t < end:
                self._advance(self.cfg.duration - self.t)
                self._record(written=self.step % self.every == 0 or self.t >= end)
                if self.checkpoints is not None and self.checkpoints.due(self.t >= end):
                    t0 = time.perf_counter()
                    with phase("output"):
                        path = self.checkpoints.write()
                    self.timings["output"] += time.perf_counter() - t0
                    logger.info("dynamic step %d: t = %.4g s, checkpoint %s", self.step, self.t,
                                path)
                now = time.perf_counter()
                if now - last >= PROGRESS_EVERY:
                    self._progress(now - wall0)
                    last = now
            self._progress(time.perf_counter() - wall0)
        except Exception:
            self._keep_records()
            raise
        finally:
            self.solver.destroy()

    def _keep_records(self) -> None:
        """A failing stage keeps what it did: summary.json's steps and time reach the last
        accepted step, and probes.csv has its rows (both else stop at the last written step).
        Local work only: the ranks may fail apart."""
        self.summary.update(dynamic={"steps": self.step, "time": self.t, "offset": self.offset})
        self._write_probe_csv()

    # -- the steps ------------------------------------------------------------------------------

    def _advance(self, room: float) -> None:
        """One accepted step (at most ``room`` long): search, solve with the open-close
        iteration, cut and retry when it does not settle or moves too far."""
        self.jumps = []
        while True:
            dt = min(self.dt, room)
            du, reason = self._try(dt)
            if reason is None:
                break
            self._cut(reason)
        v0 = self.v
        if self.end_contact:
            self._hand_over(du, dt)
        else:
            c0 = 1.0 / (self.beta * dt * dt)
            pred = dt * self.v + dt * dt * (0.5 - self.beta) * self.a
            a_new = c0 * (du - pred)
            self.v = self.v + dt * ((1 - self.gamma) * self.a + self.gamma * a_new)
            self.a = a_new
        if self.damping:
            self.damping_work += dt * self.damping.dissipation_rate(
                self._K_times, 0.5 * (v0 + self.v))
        self.u = self.u + du
        if self.contact is not None:
            self.friction_work += self.contact.accept(du)
        self.t += dt
        self.step += 1
        self.quiet += 1
        if self.quiet >= QUIET_STEPS and self.dt < self.cfg.time_step:
            new = min(self.cfg.time_step, self.dt / CUT)
            logger.info("dynamic step %d: t = %.4g s, time step grows from %.3g to %.3g s",
                        self.step, self.t, self.dt, new)
            self.dt, self.quiet = new, 0

    def _try(self, dt: float) -> tuple[np.ndarray | None, str | None]:
        """The increment du of a step of size dt, or why the step must be cut."""
        c0 = 1.0 / (self.beta * dt * dt)
        t0 = time.perf_counter()
        self.solver.new_step()
        pred, inertia = self._predictor(dt, c0)
        rhs = self.f - self.solver.mult("K", self.u) + inertia
        weight = self._contact_weight()
        k_scale = 1.0
        if self.damping:
            rhs += self.damping.force(self._K_times, self._start_velocity(pred, dt))
            k_scale = self.damping.stiffness_scale(dt, self.beta, self.gamma)
        # the rotation correction of the internal force, at the latest guess of the step's
        # end (a fixed point with the step's operator, together with the open-close iteration)
        guess = pred
        g_used = self.rotation.force(self.u + guess)[0]
        # settled against the step's right-hand side or the loads, whichever is larger: at
        # rest the right-hand side is a round-off out of balance while the correction's own
        # round-off is that of the pieces' internal forces, of the order of the loads
        scale = max(float(np.linalg.norm(rhs)), self.load_norm) or 1.0
        if self.contact is not None:
            self.contact.search(self.u, pred, dt)
        max_it = self.scene.contact.max_iterations if self.contact is not None else ROTATION_IT
        self._turn_tangent()
        self.solver.set_step(c0, None, k_scale)
        for it in range(1, max_it + 1):
            extra = (_scaled(self.contact.terms(), weight) if self.contact is not None
                     else None)
            b = rhs - g_used + self.solver.turn_mult(guess)     # the turned tangent's share
            if extra is not None:
                b = b + self.solver.contact_vector(extra, len(rhs))
            du = self.solver.solve(b, extra)
            changed = self.contact.update(du) if self.contact is not None else 0
            self.iterations += 1
            g_new = self.rotation.force(self.u + du)[0]
            guess = du
            settled = float(np.linalg.norm(g_new - g_used)) <= ROTATION_RTOL * scale
            g_used = g_new
            if changed == 0 and settled:
                break
        else:
            self.timings["solve"] += time.perf_counter() - t0
            return None, (f"the open-close iteration did not settle in {max_it} iterations "
                          f"({changed} point(s) changing)" if changed else
                          f"the rotation correction did not settle in {max_it} iterations")
        self.timings["solve"] += time.perf_counter() - t0
        move = self.points.largest_move(du)
        if move > MAX_MOVE * self.problem.h:
            self._unresolved(dt, move)
            return None, f"a point moves {move:.3g} m > {MAX_MOVE} h in one step"
        self._smooth_end = g_used           # the rotation correction at u + du
        return du, None

    # -- the contact force at the step's end (gamma = 2 beta) ------------------------------------
    #
    # Newmark with the total force (penalty springs included) at both ends of a step creates
    # energy where a pair opens or closes within it: the trapezoidal rule gives a pair that is
    # compressed at the start and open at the end the work of its start force over the whole
    # move, far more than its spring held when the penalty is stiff (omega dt >> 1). With
    # gamma = 2 beta, the step keeps the smooth forces F_s = f - K u - the rotation correction
    # at both ends with Newmark's weights and takes the contact force F_c (normal and
    # friction) at the end only, as an impulse dt F_c:
    #     u1 = u0 + dt v0 + dt^2 M^-1 ((1/2 - beta) F_s(u0) + beta F_s(u1) + F_c(u1) / 2),
    #     v1 = v0 + dt M^-1 ((1 - gamma) F_s(u0) + gamma F_s(u1) + F_c(u1)),
    # so the step's operator carries the springs times 1 / (2 beta), the right-hand side
    # (1 / (2 beta) - 1) F_s(u0) in place of M a0, and v1 = 2 du / dt - v0: the state handed
    # to the next step is (u, v), no acceleration. With beta 1/4 the smooth part is the
    # trapezoidal rule (energy-conserving for K), the contact's work F_c(u1) . du is at most
    # minus the change of the springs' energy (less by k dg^2 / 2 for a closed pair; an open
    # end does no work) and the slip work is >= 0: a step gains no energy at the contact.
    # With beta 1/2, gamma 1 it is the scheme as before.

    def _predictor(self, dt: float, c0: float) -> tuple[np.ndarray, np.ndarray]:
        """(the step's predicted move (search reach, the rotation's first guess), the inertia
        side of its right-hand side): Newmark's p = dt v + dt^2 (1/2 - beta) a and c0 M p;
        with the contact force at the end, p = dt v and c0 M dt v + (1/(2 beta) - 1) F_s(u),
        F_s(u) = f - K u - the rotation correction at u (no contact), the first step's too: a
        state in equilibrium (F_s = -F_c at both ends) stays at rest."""
        if not self.end_contact:
            pred = dt * self.v + dt * dt * (0.5 - self.beta) * self.a
            return pred, self.solver.mult("M", c0 * pred)
        pred = dt * self.v
        inertia = self.solver.mult("M", c0 * pred)
        share = 0.5 / self.beta - 1.0
        if self._smooth0 is None:
            self._smooth0 = self.rotation.force(self.u)[0]
        smooth = self.f - self.solver.mult("K", self.u) - self._smooth0
        if self.damping:                        # F_s(u, v) has the damping force -b K v
            smooth = smooth + self.damping.force(self._K_times, self.v)
        return pred, inertia + share * smooth

    def _start_velocity(self, pred: np.ndarray, dt: float) -> np.ndarray:
        """v*, the step's end velocity without its increment's share gamma / (beta dt) du
        (pmm.solvers.dissipation): -v with the contact force at the end (v1 = 2 du / dt - v)."""
        if self.end_contact:
            return -self.v
        return self.damping.start_velocity(self.v, self.a, pred, dt, self.beta, self.gamma)

    def _contact_weight(self) -> float:
        """The factor of the contact springs and forces in the step's equation: 1 / (2 beta)
        with the contact force at the end (gamma = 2 beta), else 1."""
        return 0.5 / self.beta if self.end_contact else 1.0

    def _hand_over(self, du: np.ndarray, dt: float) -> None:
        """The end of an accepted step with the contact force at the end: v1 = 2 du / dt - v0
        (u1 - u0 = dt (v0 + v1) / 2), and the rotation correction at u1 kept for the next
        step's F_s(u1)."""
        self.v = 2.0 / dt * du - self.v
        self._smooth0 = self._smooth_end

    def _unresolved(self, dt: float, move: float) -> None:
        """Fail when cutting the step does not shrink the move: a point that jumps by the same
        distance in 0.3, 0.09, ... of the step has no velocity a smaller step could follow
        (an instability), and cutting on would only crawl."""
        self.jumps.append((dt, move))
        last = self.jumps[-UNRESOLVED_CUTS - 1:]
        if len(last) <= UNRESOLVED_CUTS or any(b[1] < UNRESOLVED * a[1]
                                                for a, b in zip(last, last[1:])):
            return
        (dt0, m0), (dt1, m1) = last[0], last[-1]
        raise SolverError(
            f"dynamic step {self.step} at t = {self.t:.4g} s: unstable: a point jumps "
            f"{m0:.3g} m in {dt0:.3g} s and still {m1:.3g} m in {dt1:.3g} s (a smaller step "
            "does not resolve it; last energies in summary.json dynamic.energy)")

    def _K_times(self, x: np.ndarray) -> np.ndarray:
        return self.solver.mult("K", x)

    def _turn_tangent(self) -> None:
        """When pieces have turned by more than TURN since the operator was built, build it
        with their turned stiffness R K_P R^T (a factorization), so that the rotation
        correction's fixed point converges in a few iterations however far a body turns."""
        theta, change, largest = self.rotation.max_turn(self.u, self.turned)
        if change <= TURN:
            return
        self.turned = theta
        self.solver.turn(self.rotation.turned_stiffness(theta))
        logger.info("dynamic step %d: t = %.4g s, the operator takes the pieces' rotation "
                    "(up to %.1f degrees)", self.step, self.t, np.degrees(largest))

    def _cut(self, reason: str) -> None:
        new = CUT * self.dt
        if new < MIN_STEP * self.cfg.time_step:
            raise SolverError(f"dynamic step {self.step} at t = {self.t:.4g} s: the time step "
                              f"fell below {MIN_STEP:g} x time_step ({reason})")
        logger.info("dynamic step %d: t = %.4g s, time step cut from %.3g to %.3g s: %s",
                    self.step, self.t, self.dt, new, reason)
        self.dt, self.quiet = new, 0
        if self.contact is not None:
            self.contact.reset_step()

    # -- what a step records --------------------------------------------------------------------

    def solution(self) -> StaticSolution:
        """The current state in the form the outputs take (each rank's local covers)."""
        lay = self.solver.layout
        U = self.u.reshape(-1, 2)
        return MovingSolution(lay, U[lay.local_covers], 0.0, 0, {}, U, self.rotation)

    def energies(self) -> dict[str, float]:
        """Kinetic, strain, gravity (minus the work of the loads), penalty, friction work."""
        e = {"time": self.offset + self.t,
             "kinetic": 0.5 * float(self.v @ self.solver.mult("M", self.v)),
             "strain": 0.5 * float(self.u @ self.solver.mult("K", self.u))
             + self.rotation.force(self.u)[1],
             "gravity": -float(self.f @ self.u),
             "penalty": self.contact.penalty_energy() if self.contact else 0.0,
             "friction": self.friction_work}
        e["total"] = e["kinetic"] + e["strain"] + e["gravity"] + e["penalty"] + e["friction"]
        if self.damping:                    # the work the stiffness damping took out
            e["damping"] = self.damping_work
            e["total"] += self.damping_work
        return e

    def _record(self, written: bool) -> None:
        t0 = time.perf_counter()
        sol = self.solution()
        time_now = self.offset + self.t
        record_probes(self.scene, self.problem, self.disc, sol, self.summary, self.comm,
                      stage="dynamic", step=self.step, time=time_now)
        if self.scene.probes:
            last = [self.summary.data["probes"][p.name][-1] for p in self.scene.probes]
            self.history.append([time_now] + [x for r in last for x in
                                              (r["displacement"] or [np.nan] * 2)
                                              + (r["stress"] or [np.nan] * 3)])
        if written:
            self.outputs.write(time_now, self.problem, self.disc, sol,
                               self.contact.result(sol) if self.contact else None)
            self.energy.append(self.energies())
            self.summary.update(dynamic={"steps": self.step, "time": self.t,
                                         "offset": self.offset, "energy": self.energy,
                                         "factorizations": self.solver.factorizations,
                                         "back_substitutions": self.solver.back_substitutions,
                                         "open_close_iterations": self.iterations})
            if self.contact is not None:
                self.summary.update(contact=self.contact.counts())
            self._write_probe_csv()
            self.summary.write()
        self.timings["output"] += time.perf_counter() - t0

    def _write_probe_csv(self) -> None:
        """probes.csv: time and ux, uy, sxx, syy, sxy of each probe, one row per dynamic step."""
        if not self.scene.probes or self.comm.rank != 0:
            return
        path = self.summary.path.parent / "probes.csv"
        rows = self.history[self.probe_rows_written:]
        mode = "a" if self.probe_rows_written else "w"
        with open(path, mode) as fh:
            if not self.probe_rows_written:
                cols = ["time"] + [f"{p.name}_{c}" for p in self.scene.probes
                                   for c in ("ux", "uy", "sxx", "syy", "sxy")]
                fh.write(",".join(cols) + "\n")
            for r in rows:
                fh.write(",".join(repr(float(x)) for x in r) + "\n")
        self.probe_rows_written = len(self.history)

    def _progress(self, wall: float) -> None:
        step0, t0 = getattr(self, "_first", (0, 0.0))
        rate = (self.step - step0) / wall if wall > 0 else 0.0
        left = (self.cfg.duration - self.t) / max(self.t - t0, 1e-300) * wall
        extra = ""
        if self.contact is not None:
            counts = self.contact.counts()
            extra = ", " + ", ".join(f"{counts[k]} {k}" for k in STATE_NAMES)
        logger.info("dynamic: t = %.4g of %.4g s, %d steps, %.1f steps/s, dt = %.3g s, about "
                    "%.0f s left%s", self.t, self.cfg.duration, self.step, rate, self.dt, left,
                    extra)


class Rotation:
    """The rigid-rotation correction (pmm.fem.rotation) of the rank's pieces, summed over the
    ranks into global arrays. Pieces turned by less than THETA_MIN are left to the linear
    theory (their correction is of the order of the strain squared)."""

    def __init__(self, problem: Problem, disc: Discretization, owned: np.ndarray, comm: MPI.Comm):
        from .fem.elasticity import piece_stiffness
        from .parallel.petsc import element_dofs
        p = disc.pieces
        self.comm = comm
        self.grid, self.tri, self.nodes = disc.grid, p.tri, p.nodes
        self.D = problem.D()[disc.material]
        self.owned = owned
        self.pc = disc.covers.piece_covers[owned]
        self.Ke = piece_stiffness(disc.grid, p.tri[owned], p.area[owned], disc.material[owned],
                                  problem.D())
        self.dofs = element_dofs(self.pc)
        self.n = disc.n_dofs
        from .fem.rotation import gradients, local_positions, node_positions
        self.X = node_positions(disc.grid, p.nodes[owned])
        self.local = local_positions(self.X)        # the same at every call: made once
        self.owned_tri = p.tri[owned]
        self.grad = tuple(np.ascontiguousarray(g) for g in gradients(disc.grid, self.owned_tri))

    def _sum(self, local: np.ndarray) -> np.ndarray:
        if self.comm.size == 1:
            return local
        out = np.empty_like(local)
        self.comm.Allreduce(local, out, op=MPI.SUM)
        return out

    def force(self, u: np.ndarray) -> tuple[np.ndarray, float]:
        """(internal force minus K u (global array), strain energy minus 1/2 u K u)."""
        from .fem.rotation import internal_correction, rotations
        pu = u.reshape(-1, 2)[self.pc].reshape(-1, 6)
        tri = self.owned_tri
        theta = rotations(self.grid, tri, pu, self.grad)
        keep = np.abs(theta) > THETA_MIN
        if keep.all():          # no copies of the pieces' arrays when every piece takes it
            f, e = internal_correction(self.grid, tri, self.X, pu, self.Ke, self.grad, theta,
                                       self.local)
            dofs = self.dofs
        else:
            sel = np.flatnonzero(keep)
            f, e = internal_correction(self.grid, tri[sel], self.X[sel], pu[sel], self.Ke[sel],
                                       (self.grad[0][sel], self.grad[1][sel]), theta[sel],
                                       self.local[sel])
            dofs = self.dofs[sel]
        local = np.append(np.bincount(dofs.ravel(), f.ravel(), self.n), e.sum())
        total = self._sum(local)
        return total[:-1], float(total[-1])

    def max_turn(self, u: np.ndarray, since: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(angles of the rank's pieces, largest change since ``since``, largest angle), the
        maxima over every rank."""
        from .fem.rotation import rotations
        theta = rotations(self.grid, self.owned_tri, u.reshape(-1, 2)[self.pc].reshape(-1, 6),
                          self.grad)
        local = [float(np.max(np.abs(theta - since), initial=0.0)),
                 float(np.max(np.abs(theta), initial=0.0))]
        both = local if self.comm.size == 1 else [self.comm.allreduce(x, op=MPI.MAX)
                                                  for x in local]
        return theta, both[0], both[1]

    def turned_stiffness(self, theta: np.ndarray) -> np.ndarray:
        """R K_P R^T - K_P (m, 6, 6) of the rank's pieces turned by theta."""
        c, s = np.cos(theta), np.sin(theta)
        T = np.zeros((len(theta), 6, 6))
        for k in range(3):
            T[:, 2 * k, 2 * k], T[:, 2 * k, 2 * k + 1] = c, -s
            T[:, 2 * k + 1, 2 * k], T[:, 2 * k + 1, 2 * k + 1] = s, c
        return np.einsum("mij,mjk,mlk->mil", T, self.Ke, T) - self.Ke

    def stress(self, pieces: np.ndarray, piece_u: np.ndarray) -> np.ndarray:
        from .fem.rotation import corotated_stress
        return corotated_stress(self.grid, self.tri[pieces], self.nodes[pieces], piece_u,
                                self.D[pieces])


class MaterialPoints:
    """Material points whose move in a step is checked: the pieces' centroids and, with
    contact, the boundary sample points the search pairs (cover values themselves are not
    points: a cover whose support is a sliver may take a large value that moves no point)."""

    def __init__(self, disc: Discretization, contact: MovingContact | None):
        from .geometry.grid import barycentric
        p = disc.pieces
        covers = [disc.covers.piece_covers]
        phi = [barycentric(disc.grid.triangle_xy(p.tri), p.centroid)]
        if contact is not None:
            covers.append(disc.covers.piece_covers[contact.bnd.piece])
            phi.append(contact.bnd.phi)
        self.covers, self.phi = np.concatenate(covers), np.concatenate(phi)

    def largest_move(self, du: np.ndarray) -> float:
        """The largest distance a point moves by the increment ``du`` (global array)."""
        if len(self.covers) == 0:
            return 0.0
        d = np.einsum("mk,mkc->mc", self.phi, du.reshape(-1, 2)[self.covers])
        return float(np.sqrt(np.max(np.einsum("mc,mc->m", d, d))))


class MovingSolution(StaticSolution):
    """A dynamic state for the outputs: its stresses carry the rotation correction."""

    def __init__(self, *args):
        *base, self.rotation = args
        super().__init__(*base)

    def stress(self, pieces: np.ndarray, piece_u: np.ndarray) -> np.ndarray:
        return self.rotation.stress(pieces, piece_u)


def _can_touch(scene: Scene, problem: Problem, disc: Discretization) -> bool:
    """Contact is searched when the material is in more than one part."""
    from .geometry.covers import count_parts
    return scene.contact is not None and count_parts(disc.covers) > 1


def _scaled(extra, weight: float):
    """Contact terms (pmm.solvers.static.ExtraElements) with K and f times ``weight``."""
    if weight == 1.0 or extra is None:
        return extra
    from dataclasses import replace
    hold = None if extra.K_hold is None else weight * extra.K_hold
    return replace(extra, K=weight * extra.K, f=weight * extra.f, K_hold=hold)
