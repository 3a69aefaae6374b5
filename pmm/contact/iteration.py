"""The open-close iteration: solve with fixed contact states, update them, repeat (DDA)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..discretize import Discretization
from ..fem.tractions import crack_water
from ..problem import Problem
from ..static_assembly import assemble_static
from ..solvers.static import (ExtraElements, KeptSolver, NoStaticEquilibrium, SolverError,
                              StaticSolution, solve_static)
from .law import (OPEN, SLIP, STATE_NAMES, STICK, JointLaw, against_motion, contact_terms,
                  friction_resists, holding_stiffness, joint_law, law_excess, update_states)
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
    law: JointLaw               # the scene's (the default strength)
    point_law: JointLaw | None = None   # the strength of each point (its crack's, or bodies')
    parted: np.ndarray | None = None    # (m,) points whose bond has parted (this solve or before)

    def counts(self) -> dict[str, int]:
        return {name: int(np.sum(self.state == k)) for k, name in enumerate(STATE_NAMES)}


#: contact points standing for less face than this (relative to h) are left out
SLIVER = 1e-6


def contact_points(problem: Problem, disc: Discretization) -> ContactPoints:
    """The static contact points, without those of face slivers (shorter than SLIVER h, some
    1e-8 h where a crack's strip passes a grid node): they carry nothing, but their gaps, set
    by the covers of the slivers of piece round them, swing by 1e-4 m between states, and
    their states flip the iteration round in cycles."""
    points = concat([crack_contact_points(problem, disc), body_contact_points(problem, disc)])
    keep = points.weight >= SLIVER * problem.h
    if keep.all():
        return points
    return ContactPoints(*(getattr(points, f.name)[keep] for f in fields(ContactPoints)))


def face_pressure(problem: Problem, points: ContactPoints) -> np.ndarray:
    """Pressure in the cracks at the contact points, pushing the faces apart: uniform plus water
    (pmm.fem.tractions.crack_water: standing, or seeping to a drained exit)."""
    p = np.zeros(len(points))
    on_crack = points.crack >= 0
    if not on_crack.any():
        return p
    uniform = np.array([c.pressure for c in problem.cracks])
    wet = np.array([c.water for c in problem.cracks], dtype=bool)
    k = points.crack[on_crack]
    p[on_crack] = uniform[k]
    if problem.water_level is not None:
        for c in np.unique(k[wet[k]]):
            sel = np.flatnonzero(points.crack == c)
            p[sel] += crack_water(problem, int(c)).pressure(points.xy[sel])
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
                       points: ContactPoints | None = None, start=None,
                       parted: np.ndarray | None = None) -> ContactResult:
    """Static solve with contact on the crack faces and body interfaces, to a settled state.

    ``assembly``: the bulk system without face loads (built with the points' couplings), kept
    by the caller; else built here. ``points``: the contact points, if already found.
    ``start``: the (state, slip sign) to start from (pmm.contact.warm), else all closed.
    ``parted``: (m,) the points whose bond parted in an earlier solve (pmm.contact.warm's
    carried_parted): friction only from the start."""
    points = contact_points(problem, disc) if points is None else points
    own = assembly is None
    if own:
        assembly = assemble_static(problem, disc, comm, face_loads=False,
                                   couplings=couplings(points, disc))
    point_law = law.at_points(points, disc.pieces.body)     # each point's crack or bodies
    kept = KeptSolver()     # one pattern over the iterations: only numeric factorizations
    try:
        result = _iterate(problem, disc, comm, point_law, max_iterations, log, assembly, points,
                          kept, start, parted)
        result.law = law
        return result
    finally:
        kept.destroy()
        if own:
            assembly.destroy()


def _iterate(problem, disc, comm, law, max_iterations, log, assembly, points, kept,
             start=None, parted=None) -> ContactResult:
    state = np.full(len(points), STICK, dtype=np.int8)      # the faces touch at the start
    sign = np.zeros(len(points))
    if start is not None:
        state, sign = np.array(start[0], dtype=np.int8), np.array(start[1], float)
    pressure = face_pressure(problem, points)
    history = []
    solved: dict[bytes, int] = {}      # the contact states solved, and their place in tried
    tried: list[Tried] = []            # what each iteration's solve says about its states
    timings = {"assemble": 0.0, "solve": 0.0}
    careful = False                    # after a cycle: only the worst point changes
    weakened = np.zeros(len(points), dtype=bool)    # points whose bond parted
    if parted is not None and np.any(parted):       # in an earlier solve: it does not heal
        weakened = np.asarray(parted, dtype=bool) & _bonded(law)
        law = _bond_broken(law, weakened)
    carried = weakened.copy()
    turns = np.zeros(len(points), dtype=np.int64)   # times each point opened or closed
    for it in range(1, max_iterations + 1):
        sol = None          # the last iteration's (its gathered solution) not beside this solve
        sol = _solve_states(problem, disc, comm, law, assembly, points, state, sign, pressure, it,
                            kept)
        for key in timings:
            timings[key] += sol.timings[key]
        g = jumps(points, sol.all_cover_u, disc.covers.piece_covers)
        judged = _judge_states(points, disc, law, it, state, sign, g, sol)
        if judged.driven and judged.resisted:
            raise SlipMechanism(
                f"no static equilibrium: {'; '.join(sol.driven)}: in the contact states of "
                f"open-close iteration {it} ({int(np.sum(state == SLIP))} point(s) slipping, "
                f"{int(np.sum(state == STICK))} sticking) the load drives this motion against "
                "the full friction of every point it slides: the joints cannot hold it: a "
                "dynamic analysis is needed", sol.driven)
        if judged.driven and not judged.resisted:
            # the pinned solve's gaps do not say which way the body goes: its motion does
            new_state, new_sign = against_motion(points, state, sign, judged.motion_jump, law)
            changed = int(np.sum((new_state != state) | (np.sign(new_sign) != np.sign(sign))))
        else:
            new_state, new_sign = update_states(points, state, sign, g, law)
            changed = int(np.sum(new_state != state))
        judged.proposal = (new_state, new_sign)
        if not judged.driven:
            turns += (new_state == OPEN) != (state == OPEN)
            parting = _parting(law, turns, weakened)
            if parting.any():
                law = _bond_broken(law, parting)
                weakened |= parting
                solved, tried = {}, []      # a new law: the states solved say nothing of it
        if changed and careful and not judged.driven:
            new_state, new_sign = _worst_change(judged)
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
            new_parted = weakened & ~carried
            if new_parted.any():
                before = (f"; {int(carried.sum())} parted in earlier solves" if carried.any()
                          else "")
                sol.warnings.append(
                    f"contact: {int(new_parted.sum())} point(s) opened and closed again in the "
                    f"open-close iteration ({_where(problem, disc, points, new_parted)}): their "
                    "bond parted, and they settled without cohesion or tensile strength (at zero "
                    "normal traction a bonded point's shear strength drops from c to 0 as it "
                    f"opens, so its states flip for ever); settled in iteration {it}; they stay "
                    f"parted in the later solves of the static stage{before}")
            if careful:
                sol.warnings.append(
                    f"contact: the open-close iteration cycled (iteration {careful}); changing "
                    f"one point at a time from there it settled in iteration {it}")
            return ContactResult(sol, points, state, sign, g, it, history, timings, law, law,
                                 weakened)
        solved[_key(state, sign)] = len(tried)
        tried.append(judged)
        back = solved.get(_key(new_state, new_sign))
        if back is not None and not judged.driven:
            cycle = tried[back:]
            best = min(cycle, key=lambda t: t.excess)
            parted = _parted(cycle, new_state) & (law.cohesion + law.tensile > 0)
            if best.excess > ADMISSIBLE_TOL and not careful and best.point_excess is not None:
                # a cycle: from here on only the point that breaks the law most changes (an
                # active-set step), from the cycle's state that breaks it least
                careful = it
                new_state, new_sign = _worst_change(best)
                solved, tried, back = {}, [], None
            elif best.excess > ADMISSIBLE_TOL and parted.any():
                # points that open and close in turn: their bond has broken (as in the dynamic
                # stage, a pair that opens loses cohesion and tensile strength): friction only
                law = _bond_broken(law, parted)
                weakened |= parted
                solved, tried, back = {}, [], None
        if back is not None:
            return _settle_cycle(problem, disc, comm, law, assembly, points, pressure,
                                 tried[back:], tried[back].iteration, it, history, timings, log,
                                 weakened, kept)
        state, sign = new_state, new_sign
    slipping = int(np.sum(state == SLIP))
    cause = (f", {slipping} slipping (slipping points alone prove no mechanism: a motion that "
             "the load drives against the full friction is reported as no static equilibrium)"
             if slipping else "")
    raise ContactError(f"the open-close iteration did not settle in {max_iterations} iterations "
                       f"({changed} contact point(s) still changing state{cause}); raise "
                       "[contact] max_iterations, or check the penalty and the supports; "
                       "a dynamic analysis (analysis.dynamic = \"on\") decides")


#: a cycling open-close iteration's state is taken as an equilibrium when no point breaks the
#: joint law by more than this fraction of the mean contact compression
ADMISSIBLE_TOL = 1e-3


@dataclass
class Tried:
    """One iteration's contact states and what its solve said of them."""
    iteration: int
    state: np.ndarray
    sign: np.ndarray
    driven: list[str]       # the free motions the load drove
    resisted: bool          # ... against the full friction of the points it slides
    excess: float           # the largest break of the joint law / the traction scale
    motion_jump: np.ndarray | None = None   # (m, 2) the jumps of the driven motion
    point_excess: np.ndarray | None = None  # (m,) each point's break of the law (Pa)
    proposal: tuple | None = None           # the (state, sign) its solve's gaps ask for


def _worst_change(t: Tried) -> tuple[np.ndarray, np.ndarray]:
    """Iteration ``t``'s states with only the point that breaks the joint law most changed as
    its solve asks (ties: all of them). Where flipping every point at once cycles (faces at a
    near-zero gap, slipping and sticking in turn), one flip at a time finds the settled state
    if the cycle hides one."""
    new_state, new_sign = t.proposal
    change = (new_state != t.state) | (np.sign(new_sign) != np.sign(t.sign))
    e = np.where(change, t.point_excess, -1.0)
    keep = change & (e >= e.max(initial=0.0))
    if not keep.any():
        return new_state, new_sign
    return np.where(keep, new_state, t.state).astype(np.int8), np.where(keep, new_sign, t.sign)


#: a point with cohesion or tensile strength that has opened and closed this many times in
#: one open-close iteration has its bond parted (twice open and closed again: four; two or
#: three change the answers of iterations that settle anyway)
PARTING_TURNS = 4


def _parting(law: JointLaw, turns: np.ndarray, weakened: np.ndarray) -> np.ndarray:
    """(m,) the points whose bond parts now: opened and closed PARTING_TURNS times, with a bond
    to lose. A bonded point at zero normal traction has shear strength c closed and none open:
    where the shear it carries closed makes it open and the shear it sheds open makes it
    close, no state keeps the law; parted (as in the dynamic stage, a pair that opens loses
    its cohesion and tensile strength) it keeps friction only, and the states settle."""
    return (turns >= PARTING_TURNS) & ~weakened & _bonded(law)


def _bonded(law: JointLaw) -> np.ndarray:
    """(m,) the points with a bond to lose (cohesion or tensile strength)."""
    return (np.asarray(law.cohesion) + np.asarray(law.tensile)) > 0


def _parted(cycle: list[Tried], next_state: np.ndarray) -> np.ndarray:
    """(m,) the points open in some state of a cycle and closed in another."""
    states = np.stack([t.state for t in cycle] + [next_state])
    return np.any(states == OPEN, axis=0) & np.any(states != OPEN, axis=0)


def _bond_broken(law: JointLaw, mask: np.ndarray) -> JointLaw:
    """The per-point law with no cohesion nor tensile strength at the points ``mask``."""
    cohesion = np.where(mask, 0.0, law.cohesion)
    tensile = np.where(mask, 0.0, law.tensile)
    return replace(law, cohesion=cohesion, tensile=tensile)


def _key(state: np.ndarray, sign: np.ndarray) -> bytes:
    return state.tobytes() + np.sign(sign).astype(np.int8).tobytes()


def _solve_states(problem, disc, comm, law, assembly, points, state, sign, pressure, it,
                  kept: KeptSolver | None = None):
    """The static solve with the contact points in fixed states (the driven free motions left
    for the caller to judge)."""
    _, covers = couplings(points, disc)
    K, f = contact_terms(points, state, sign, law, pressure)
    extra = ExtraElements(points.piece_a, covers, K, f, holding_stiffness(points, state, law))
    try:
        return solve_static(problem, disc, comm, gather_all=True, extra=extra,
                            assembly=assembly, judge=False, kept=kept)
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


def _judge_states(points, disc, law, it, state, sign, g, sol) -> Tried:
    """Iteration ``it``'s states judged by its solve: the motion driven, and whether against
    the full friction; else how far the answer breaks the joint law."""
    if sol.driven:
        gv = jumps(points, sol.driven_u, disc.covers.piece_covers)
        return Tried(it, state, sign, sol.driven, friction_resists(points, state, sign, gv),
                     np.inf, gv)
    excess, scale = law_excess(points, state, sign, g, law)
    with np.errstate(over="ignore"):    # every point open, no strength: scale is the tiny floor
        return Tried(it, state, sign, [], False, float(excess.max(initial=0.0)) / scale,
                     point_excess=excess)


def _settle_cycle(problem, disc, comm, law, assembly, points, pressure, cycle: list[Tried],
                  back: int, it: int, history, timings, log,
                  parted: np.ndarray | None = None,
                  kept: KeptSolver | None = None) -> ContactResult:
    """The open-close iteration returns to the states solved in iteration ``back``: the states
    of iterations back..it repeat, and none drove a motion against the full friction (that is
    no static equilibrium, raised where found). By mechanics: the state that breaks the joint
    law least, when it does so by no more than ADMISSIBLE_TOL, is a static equilibrium:
    answered (solved again) with a warning; else a ContactError naming the points that flip."""
    head = (f"the open-close iteration cycles (the contact states after iteration {it} are "
            f"those solved in iteration {back})")
    best = min(cycle, key=lambda t: t.excess)
    flips = np.any([t.state != cycle[0].state for t in cycle]
                   + [np.sign(t.sign) != np.sign(cycle[0].sign) for t in cycle], axis=0)
    if best.excess <= ADMISSIBLE_TOL:
        sol = _solve_states(problem, disc, comm, law, assembly, points, best.state, best.sign,
                            pressure, it + 1, kept)
        for key in timings:
            timings[key] += sol.timings[key]
        g = jumps(points, sol.all_cover_u, disc.covers.piece_covers)
        counts = {name: int(np.sum(best.state == k)) for k, name in enumerate(STATE_NAMES)}
        history.append({"iteration": it + 1, "changed": 0, **counts})
        if log is not None:
            log(it + 1, 0, counts)
        where = _where(problem, disc, points, flips)
        sol.warnings.append(
            f"contact: {head} over {int(np.sum(flips))} point(s) ({where}); "
            f"the states of iteration {best.iteration} are taken: they break the joint law by at "
            f"most {best.excess:.2g} of the mean contact compression (a static equilibrium within "
            f"{ADMISSIBLE_TOL:g})")
        return ContactResult(sol, points, best.state, best.sign, g, it + 1, history, timings, law,
                             law, np.zeros(len(points), bool) if parted is None else parted)
    driven = [t for t in cycle if t.driven]
    why = (f"; in iteration {driven[0].iteration} the load drives {driven[0].driven[0]}, but "
           "not against the full friction (some points slip the other way), so this proves "
           "no mechanism" if driven else "")
    raise ContactError(
        f"{head}: {int(np.sum(flips))} point(s) flip ({_where(problem, disc, points, flips)}), "
        f"and no state of the cycle is an equilibrium (the least break of the joint law is "
        f"{best.excess:.2g} of the mean contact compression, above {ADMISSIBLE_TOL:g}){why}; "
        "try another [contact] penalty or mesh.size, or the friction angle is near the limit "
        "of the slope: a dynamic analysis (analysis.dynamic = \"on\") decides")


def _where(problem: Problem, disc: Discretization, points: ContactPoints,
           mask: np.ndarray) -> str:
    """Where the points ``mask`` lie: on which cracks and between which bodies, and their box."""
    names = problem.body_names
    body = disc.pieces.body
    parts = []
    for k in np.unique(points.crack[mask & (points.crack >= 0)]):
        parts.append(f"crack {int(k)}")      # as summary.json indexes them, from 0
    between = mask & (points.crack < 0)
    if between.any():
        pairs = np.unique(np.stack([body[points.piece_a[between]],
                                    body[points.piece_b[between]]], 1), axis=0)
        for a, b in pairs:
            na = names[a] if a < len(names) else f"body{a}"
            nb = names[b] if b < len(names) else f"body{b}"
            parts.append(f"the joint between '{na}' and '{nb}'")
    lo, hi = points.xy[mask].min(axis=0), points.xy[mask].max(axis=0)
    return (", ".join(parts) + f", x {lo[0]:.4g} to {hi[0]:.4g}, y {lo[1]:.4g} to "
            f"{hi[1]:.4g}")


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
    """The joint law of a scene's [joints] and [contact] (automatic penalty per pair of faces
    from the softer body's material),
    with the cracks' own laws and the [[interfaces]] between bodies."""
    j, c = scene.joints, scene.contact
    names = [b.name for b in scene.bodies]
    pairs = [(names.index(i.bodies[0]), names.index(i.bodies[1]), i.joints)
             for i in scene.interfaces]
    return joint_law(max(m.young for m in problem.materials), problem.h, c.penalty,
                     j.friction_angle, j.cohesion, j.tensile_strength,
                     cracks=[k.joints for k in scene.cracks], interfaces=pairs,
                     bodies=len(names),
                     body_young=[problem.materials[m].young for m in problem.body_material])
