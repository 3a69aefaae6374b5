"""The dynamic stage's start: an equilibrium of the dynamic model itself.

The static stage is linear: its strain of a piece turned by theta holds a spurious -theta^2/2
(a linearized rotation stretches), its compressed pieces do not lean further as they turn
(no P-delta), and its contact is judged on the reference geometry. The dynamic stage
co-rotates each piece's strain (pmm.fem.rotation) and finds its contact pairs at the current
positions. So a static equilibrium whose pieces have turned, or whose faces have slid, is out
of balance in the dynamic model's terms, and a body the static stage holds can move when the
dynamic stage starts from it.

``settle`` solves the dynamic model's static problem from the static state u0 (what a time
step solves, without the mass term) by Newton: pseudo-steps, each one search of the contact
pairs at the current positions and the open-close iteration with Newton on the rotation
correction g inside it (its exact tangent K_g = dg/du, pmm.fem.rotation.correction_tangent,
in the place of the stage's turned stiffness),

    (K + K_g(u + du) + C) du_new = f - K u - g(u + du) + K_g(u + du) du + f_C,

until the out-of-balance force f - K u - g(u) + f_C(u) is below ``RTOL`` of the loads
(2-norms), or below ``ROUNDOFF`` and no longer halving from one pseudo-step to the next (the
solves' round-off: bodies of Young's moduli 250 times apart, a soft block on a stiff incline,
leave the rotation correction's change at 1.1e-10 of the loads, iteration after iteration);
the rotation correction's fixed point inside a pseudo-step likewise. A tiny mass term (``REGULARIZE`` of the first step's) keeps the operator regular
along a free motion that no load drives (a body on rollers); it vanishes with du. When the
iteration does not settle within ``MAX_MOVE`` h of u0 (no equilibrium of the dynamic model
near the static one: a body the linear stage holds is not held once its turn is counted), the
stage starts from u0 as before, with a warning: the motion is then the dynamic model's
verdict. (The block examples/slope_slanted.toml cuts off, held by the static solve of the cut
geometry leaning 0.028 rad on a 1.3 m lip: Newton walks away, 0.39, 0.74, 1.07, 1.49, 2.1 m,
and in time the block topples, its kinetic energy doubling about every 0.3 s.)

Only a start that is a solved static equilibrium is settled (the last solve of a stage that
ended standing): a state carried onto a cut geometry is out of balance by design (what the cut
released accelerates) and starts as it is.

All vectors are global arrays on every rank and every reduction is the solver's or the
rotation's, so 1 and 2 ranks take the same iterations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..log import logger
from .static import SolverError

#: the start is settled when the out-of-balance force is below this fraction of the loads ...
RTOL = 1e-10
#: ... or below this fraction of the loads and no longer halving: round-off
ROUNDOFF = 1e-8
#: ... within this many pseudo-steps (each a search of the pairs at the current positions)
MAX_STEPS = 40
#: the mass term that keeps the operator regular, relative to the first time step's
REGULARIZE = 1e-8
#: a pseudo-step that moves a material point further than this fraction of h is no settling
#: into a nearby equilibrium (a motion nothing holds): the start stays u0
MAX_MOVE = 1.0


@dataclass
class Settled:
    """The start the dynamic stage takes: ``u`` and what settling it found."""

    u: np.ndarray
    settled: bool
    steps: int
    residual0: float        # out-of-balance at u0, relative to the loads
    residual: float         # ... at u
    move: float             # largest move of a material point from u0 (m)
    reason: str = ""


def solved_equilibrium(static: dict | None) -> bool:
    """Whether the static stage handed over its last solve, an equilibrium on its own
    geometry (summary.json ``static``): it stood, or max_events stopped it at the first solve
    of its level; not a state carried onto a cut or grown geometry."""
    if not static:
        return False
    if static.get("outcome") == "stands":
        return True
    start = static.get("dynamic_start")
    return (static.get("outcome") == "max_events" and start is not None
            and start.get("events_before") == static.get("events"))


def out_of_balance(stage, u: np.ndarray) -> np.ndarray:
    """f - K u - g(u) + f_C(u): the dynamic model's force out of balance at rest at u, the
    contact pairs found at u in their current states (the contact is left as it was)."""
    solver = stage.solver
    force = stage.f - solver.mult("K", u) - stage.rotation.force(u)[0]
    if stage.contact is not None:
        stage.contact.search(u, np.zeros_like(u))
        force = force + solver.contact_vector(stage.contact.terms(), len(force))
        stage.contact.reset_step()
    return force


def settle(stage) -> Settled:
    """The dynamic model's static equilibrium nearest the stage's start ``stage.u`` (see the
    module's docstring); uses the stage's solver, rotation, contact and material points and
    leaves the contact's states those of the settled start."""
    solver, rotation, contact = stage.solver, stage.rotation, stage.contact
    u0 = stage.u
    scale = float(np.linalg.norm(stage.f)) or 1.0
    r0 = float(np.linalg.norm(out_of_balance(stage, u0))) / scale
    c0 = REGULARIZE / (stage.beta * stage.cfg.time_step ** 2)
    limit = MAX_MOVE * stage.problem.h
    max_it = stage.scene.contact.max_iterations if contact is not None else 30
    u = u0.copy()
    zero = np.zeros_like(u)
    last = np.inf
    for step in range(1, MAX_STEPS + 1):
        if contact is not None:
            contact.search(u, zero)
        rhs = stage.f - solver.mult("K", u)
        g_used = rotation.force(u)[0]
        r = rhs - g_used
        extra = contact.terms() if contact is not None else None
        if extra is not None:
            r = r + solver.contact_vector(extra, len(r))
        res = float(np.linalg.norm(r)) / scale
        logger.debug("  settling the start %d: out of balance %.3g of the loads", step, res)
        if res <= RTOL or _stalled(res, last):
            if contact is not None:
                contact.reset_step()
            return _done(stage, u, True, step - 1, r0, res, "")
        last = res
        du = zero
        before = np.inf
        for it in range(1, max_it + 1):
            extra = contact.terms() if contact is not None else None
            solver.turn(rotation_tangent(rotation, u + du))     # Newton: the exact tangent
            solver.refactor(c0, extra)
            b = rhs - g_used + solver.turn_mult(du)
            if extra is not None:
                b = b + solver.contact_vector(extra, len(b))
            try:
                du = solver.solve(b, extra)
            except SolverError as err:
                return _undone(stage, u0, step, r0, f"the solve failed: {err}")
            changed = contact.update(du) if contact is not None else 0
            g_new = rotation.force(u + du)[0]
            logger.debug("    iteration %d: largest move %.3g m, %d changed, rotation "
                         "correction change %.3g", it, stage.points.largest_move(du), changed,
                         float(np.linalg.norm(g_new - g_used)) / scale)
            if stage.points.largest_move(u + du - u0) > limit:
                break
            change = float(np.linalg.norm(g_new - g_used)) / scale
            steady = change <= RTOL or _stalled(change, before)
            before = change
            g_used = g_new
            if changed == 0 and steady:
                break
        else:
            return _undone(stage, u0, step, r0, f"the open-close and rotation iteration did "
                           f"not settle in {max_it} iterations")
        move = stage.points.largest_move(u + du - u0)
        if move > limit:
            return _undone(stage, u0, step, r0, f"a point would move {move:.3g} m "
                           f"(> {MAX_MOVE} h): no equilibrium near the static one")
        if contact is not None:
            contact.accept(du, breaks=False)
        u = u + du
    return _undone(stage, u0, MAX_STEPS, r0, f"the out-of-balance force is still {res:.3g} of "
                   f"the loads after {MAX_STEPS} pseudo-steps")


def _stalled(now: float, before: float) -> bool:
    """A residual (or change) below ROUNDOFF that did not halve since the last one: the
    iteration stands on the solves' round-off."""
    return now <= ROUNDOFF and now > 0.5 * before


def rotation_tangent(rotation, u: np.ndarray) -> np.ndarray:
    """The rotation correction's tangent (pmm.fem.rotation.correction_tangent) of the rank's
    pieces at u, zero where the correction is left out (turned by less than THETA_MIN)."""
    from ..dynamic_stage import THETA_MIN
    from ..fem.rotation import correction_tangent, rotations
    pu = u.reshape(-1, 2)[rotation.pc].reshape(-1, 6)
    theta = rotations(rotation.grid, rotation.owned_tri, pu, rotation.grad)
    sel = np.flatnonzero(np.abs(theta) > THETA_MIN)
    out = np.zeros((len(pu), 6, 6))
    out[sel] = correction_tangent(rotation.grid, rotation.owned_tri[sel], rotation.X[sel],
                                  pu[sel], rotation.Ke[sel],
                                  (rotation.grad[0][sel], rotation.grad[1][sel]))
    return out


def _untangent(solver) -> None:
    """Leave the solver as the stage built it: no turned tangent (the stage adds its own when
    pieces turn), nothing factored for a time step yet."""
    if solver.K_turn is not None:
        solver.K_turn.destroy()
        solver.K_turn = None
    solver.c0 = None


def _done(stage, u, ok, steps, r0, res, reason) -> Settled:
    _untangent(stage.solver)
    move = stage.points.largest_move(u - stage.u)
    return Settled(u, ok, steps, r0, res, move, reason)


def _undone(stage, u0, steps, r0, reason) -> Settled:
    """Settling failed: the contact starts again from u0 (its first search carries the start
    as the stage does without settling)."""
    _untangent(stage.solver)
    if stage.contact is not None:
        from ..contact.motion import MovingContact
        stage.contact = MovingContact(stage.scene, stage.problem, stage.disc)
    return Settled(u0.copy(), False, steps, r0, r0, 0.0, reason)


def dynamic_start(stage) -> np.ndarray:
    """The displacement the dynamic stage starts from: the settled start when the stage
    starts from a solved static equilibrium (``solved_equilibrium``), else ``stage.u``;
    logged, and a warning in summary.json when settling failed."""
    if not stage.u.any() or not solved_equilibrium(stage.summary.data.get("static")):
        return stage.u
    s = settle(stage)
    if s.settled:
        logger.info("dynamic stage: the start settled into the dynamic model's equilibrium in "
                    "%d pseudo-step(s): out of balance %.3g -> %.3g of the loads, largest "
                    "move %.3g m", s.steps, s.residual0, s.residual, s.move)
    else:
        message = (f"dynamic stage: the static equilibrium is out of balance by {s.residual0:.3g}"
                   f" of the loads in the dynamic model (turned pieces, contact at the current "
                   f"positions) and no equilibrium of it was found nearby ({s.reason}): the "
                   f"stage starts from the static state")
        logger.warning(message)
        stage.summary.warn(message)
    stage.summary.update(dynamic={"start": {"settled": s.settled, "pseudo_steps": s.steps,
                                            "out_of_balance_static": s.residual0,
                                            "out_of_balance": s.residual,
                                            "largest_move": s.move}})
    return s.u
