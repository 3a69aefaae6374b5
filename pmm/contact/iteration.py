"""The open-close iteration: solve with fixed contact states, update them, repeat (DDA)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..discretize import Discretization
from ..problem import Problem
from ..static_assembly import assemble_static
from ..solvers.static import (ExtraElements, NoStaticEquilibrium, SolverError, StaticSolution,
                              solve_static)
from .law import (SLIP, STATE_NAMES, STICK, JointLaw, contact_terms, holding_stiffness, joint_law,
                  update_states)
from .points import ContactPoints, body_contact_points, concat, crack_contact_points


class ContactError(SolverError):
    """The open-close iteration did not settle."""


class SlipMechanism(ContactError, NoStaticEquilibrium):
    """The solve fails with points slipping: the friction cannot hold the bodies."""


@dataclass
class ContactResult:
    solution: StaticSolution
    points: ContactPoints
    state: np.ndarray           # (m,) OPEN / STICK / SLIP
    slip_sign: np.ndarray       # (m,)
    jump: np.ndarray            # (m, 2) u_b - u_a
    iterations: int
    history: list[dict]         # state counts per iteration
    timings: dict[str, float]   # summed over the iterations
    law: JointLaw

    def counts(self) -> dict[str, int]:
        return {name: int(np.sum(self.state == k)) for k, name in enumerate(STATE_NAMES)}


def contact_points(problem: Problem, disc: Discretization) -> ContactPoints:
    return concat([crack_contact_points(problem, disc), body_contact_points(problem, disc)])


def face_pressure(problem: Problem, points: ContactPoints) -> np.ndarray:
    """Pressure in the cracks at the contact points, pushing the faces apart: uniform plus water."""
    p = np.zeros(len(points))
    on_crack = points.crack >= 0
    if not on_crack.any():
        return p
    uniform = np.array([c.pressure for c in problem.cracks])
    wet = np.array([c.water for c in problem.cracks], dtype=bool)
    k = points.crack[on_crack]
    p[on_crack] = uniform[k]
    if problem.water_level is not None:
        head = np.maximum(problem.water_level - points.xy[on_crack, 1], 0.0)
        p[on_crack] += np.where(wet[k], problem.water_unit_weight * head, 0.0)
    return p


def jumps(points: ContactPoints, cover_u: np.ndarray, piece_covers: np.ndarray) -> np.ndarray:
    """g = u_b - u_a (m, 2) at the contact points from all covers' displacements."""
    ua = np.einsum("mk,mkc->mc", points.phi_a, cover_u[piece_covers[points.piece_a]])
    ub = np.einsum("mk,mkc->mc", points.phi_b, cover_u[piece_covers[points.piece_b]])
    return ub - ua


def couplings(points: ContactPoints, disc: Discretization) -> tuple[np.ndarray, np.ndarray]:
    """(owner piece, global covers (m, 6)) of the contact pairs, for the layout."""
    return points.piece_a, np.concatenate([disc.covers.piece_covers[points.piece_a],
                                           disc.covers.piece_covers[points.piece_b]], axis=1)


def solve_with_contact(problem: Problem, disc: Discretization, comm, law: JointLaw,
                       max_iterations: int, log=None, assembly=None,
                       points: ContactPoints | None = None) -> ContactResult:
    """Static solve with contact on the crack faces and body interfaces, to a settled state.

    ``assembly``: the bulk system without face loads (built with the points' couplings), kept
    by the caller; else built here. ``points``: the contact points, if already found."""
    points = contact_points(problem, disc) if points is None else points
    own = assembly is None
    if own:
        assembly = assemble_static(problem, disc, comm, face_loads=False,
                                   couplings=couplings(points, disc))
    try:
        return _iterate(problem, disc, comm, law, max_iterations, log, assembly, points)
    finally:
        if own:
            assembly.destroy()


def _iterate(problem, disc, comm, law, max_iterations, log, assembly, points) -> ContactResult:
    state = np.full(len(points), STICK, dtype=np.int8)      # the faces touch at the start
    sign = np.zeros(len(points))
    pressure = face_pressure(problem, points)
    _, covers = couplings(points, disc)
    history = []
    seen: dict[bytes, int] = {}
    driven: list[list[str]] = [[]]     # per iteration (from 1): the free motions the load drove
    timings = {"assemble": 0.0, "solve": 0.0}
    for it in range(1, max_iterations + 1):
        K, f = contact_terms(points, state, sign, law, pressure)
        extra = ExtraElements(points.piece_a, covers, K, f, holding_stiffness(points, state, law))
        try:
            sol = solve_static(problem, disc, comm, gather_all=True, extra=extra,
                               assembly=assembly, judge=False)
        except SolverError as err:
            symmetric = _symmetric_solver()
            if np.any(state == SLIP) and not isinstance(err, NoStaticEquilibrium) and symmetric:
                raise SolverError(
                    f"with {int(np.sum(state == SLIP))} contact point(s) slipping (open-close "
                    f"iteration {it}) the system is unsymmetric, but {symmetric} assumes a "
                    f"symmetric one, and the solve fails ({err}): use -pc_type lu (pmm's "
                    "default with contact) or -ksp_type gmres") from err
            if np.any(state == SLIP) and not isinstance(err, NoStaticEquilibrium):
                raise SlipMechanism(
                    f"no static equilibrium: with {int(np.sum(state == SLIP))} contact point(s) "
                    f"slipping (open-close iteration {it}) the solve fails ({err}); the friction "
                    "cannot hold the bodies: a dynamic analysis is needed") from err
            raise
        for key in timings:
            timings[key] += sol.timings[key]
        g = jumps(points, sol.all_cover_u, disc.covers.piece_covers)
        new_state, new_sign = update_states(points, state, sign, g, law)
        changed = int(np.sum(new_state != state))
        counts = {name: int(np.sum(new_state == k)) for k, name in enumerate(STATE_NAMES)}
        history.append({"iteration": it, "changed": changed, **counts})
        if log is not None:
            log(it, changed, counts)
        if changed == 0:
            if sol.driven:
                slipping = int(np.sum(state == SLIP))
                raise SlipMechanism(
                    f"no static equilibrium: {'; '.join(sol.driven)}: the contact states settled "
                    f"(open-close iteration {it}, {slipping} point(s) slipping, "
                    f"{int(np.sum(state == STICK))} sticking) and nothing holds this motion "
                    "against the load and the friction: a dynamic analysis is needed",
                    sol.driven)
            return ContactResult(sol, points, state, sign, g, it, history, timings, law)
        key = new_state.tobytes() + np.sign(new_sign).astype(np.int8).tobytes()
        driven.append(sol.driven)
        if key in seen and all(driven[seen[key] + 1:]):   # the states of the cycle
            raise SlipMechanism(
                f"no static equilibrium: {'; '.join(sol.driven)}: the open-close iteration cycles "
                f"(iteration {it} returns to the contact states of iteration {seen[key]}) and in "
                "every state of the cycle nothing holds this motion against the load and the "
                "friction: a dynamic analysis is needed", sol.driven)
        if key in seen:
            slipping = int(np.sum(new_state == SLIP))
            raise ContactError(
                f"the open-close iteration cycles: iteration {it} returns to the contact states of "
                f"iteration {seen[key]} ({slipping} point(s) slipping, {changed} changing)"
                + ("; the friction may not hold the bodies (no static equilibrium: a dynamic "
                   "analysis is needed), or the states oscillate: try another [contact] penalty"
                   if slipping else "; try another [contact] penalty"))
        seen[key] = it
        state, sign = new_state, new_sign
    slipping = int(np.sum(state == SLIP))
    cause = (f"; {slipping} point(s) slip: the friction may not hold the bodies (no static "
             "equilibrium: a dynamic analysis is needed)" if slipping else "")
    raise ContactError(f"the open-close iteration did not settle in {max_iterations} iterations "
                       f"({changed} contact point(s) still changing state){cause}; else raise "
                       "[contact] max_iterations, or check the penalty and the supports")


#: PETSc solvers and preconditioners that take the matrix to be symmetric
SYMMETRIC_ONLY = {"ksp_type": ("cg", "minres", "symmlq", "cr", "pipecg", "pipecr", "groppcg",
                               "nash", "stcg", "gltr", "qcg"),
                  "pc_type": ("cholesky", "icc")}


def _symmetric_solver() -> str | None:
    """The option in force that assumes a symmetric matrix ("-pc_type cholesky"), or None:
    slipping points make the system unsymmetric, so its failure is not a mechanism."""
    from petsc4py import PETSc

    opts = PETSc.Options()
    for name, values in SYMMETRIC_ONLY.items():
        value = opts.getString(name, "")
        if value in values:
            return f"-{name} {value}"
    return None


def scene_law(scene, problem: Problem) -> JointLaw:
    """The joint law of a scene's [joints] and [contact] (penalty from the stiffest material)."""
    j, c = scene.joints, scene.contact
    return joint_law(max(m.young for m in problem.materials), problem.h, c.penalty,
                     j.friction_angle, j.cohesion, j.tensile_strength)
