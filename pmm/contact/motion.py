"""Contact between moving parts in one time step: penalty springs on the pairs of
pmm.contact.search, Mohr-Coulomb open / stick / slip (pmm.contact.law's springs and signs).

The unknown of a step is the increment du. A pair has the current normal gap g0_n (from the
search) and a shear offset g0_t (the tangential displacement its shear spring has taken since
it stuck, carried from step to step while it sticks; at the friction limit when it slips;
at the start, the tangential jump of the start displacement), so
that in the step g_n = g0_n + Gn du and g_t = g0_t + Gt du, with G the jump operator u_b - u_a
of pmm.contact.points. A closed pair carries sigma_n = -k_n g_n; a sticking one also
tau = -k_s g_t; a slipping one tau = -s (c + tan(phi) sigma_n), s the slip direction.

Each pair has the joint law of its two faces (pmm.contact.law.JointLaw.strength: a crack's
own, the interface's between two bodies, else [joints]) and their springs
(JointLaw.penalty: the softer body's automatic penalty, or the scene's).

Strength once broken: cohesion and tensile strength belong only to the pairs that
touch when the dynamic stage starts (a joint that has not moved yet). A pair that opens or
slips loses both for good (its point is broken: friction only, no tension); pairs that form
later, between parts that met in motion, never have them.

Energies: the penalty energy of the springs, and the friction work (dissipated, positive)
summed over the accepted steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..discretize import Discretization
from ..problem import Problem
from ..solvers.static import ExtraElements
from .iteration import scene_law
from .law import OPEN, SHEAR_RATIO, SLIP, STATE_NAMES, STICK
from .points import ContactPoints
from .search import Boundary, Pairs, boundary, find_pairs
from ..geometry.grid import barycentric

#: the search reaches this multiple of the largest predicted move of the step ...
REACH_MOVES = 3.0
#: ... and at least this fraction of h
REACH_MIN = 0.02
#: ... and at most this fraction of h: three times the furthest a step may move a point
#: (pmm.dynamic_stage.MAX_MOVE; a step predicted further is cut)
REACH_MAX = 0.75
#: the energy-consistent force of a step is settled when the gap it was linearized at is
#: this close to the solve's, relative to the gap's change in the step
NEWTON_RTOL = 1e-8


def _start_ratio(state, sign, g0t, g0n, cohesion, tan_phi, k_n, k_s) -> np.ndarray:
    """Shear over normal force of each pair at a step's start (0 where it carries none)."""
    normal = k_n * np.maximum(-g0n, 0.0)
    shear = np.where(state == STICK, -k_s * g0t,
                     np.where(state == SLIP, -sign * (cohesion + tan_phi * normal), 0.0))
    return np.where(normal > 0, shear / np.where(normal > 0, normal, 1.0), 0.0)


def consistent_normal(k: np.ndarray, g0: np.ndarray, g: np.ndarray,
                      gamma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normal force F (pushing the faces apart) at the end of a time step from the gap g0
    to g of a pair with the penalty spring k (k_n times its weight) and no tensile strength,
    its tangent -dF/dg, and whether it opens or closes in the step (else F = -k min(g, 0)).

    The spring's energy is V(g) = 1/2 k min(g, 0)^2. Newmark's velocity update takes a
    pair's force over a step as (1 - gamma) F0 + gamma F, F0 = -V'(g0) its start force (in
    a_n); for a pair that opens or closes in the step this F makes that mean the discrete
    gradient -(V(g) - V(g0)) / (g - g0) (Gonzalez 1996; for penalty contact Laursen & Chawla
    1997, Armero & Petocz 1998): under average acceleration the step's work on the pair is then
    exactly the spring's energy change. The trapezoid of the true forces instead releases
    1/2 k g0^2 but pays out 1/2 k (-g0) (g - g0) (a landing under average acceleration gains
    most of the impact's energy back), and stores 1/2 k g^2 for 1/2 k (-g) (g0 - g) closing.
    A pair closed (or open) at both ends keeps the spring's own force, which is that discrete
    gradient already for gamma = 1/2: sliding in steady contact is unchanged.
    F is continuous in g where it crosses 0 for gamma = 1/2."""
    F0 = -k * np.minimum(g0, 0.0)
    V0 = 0.5 * k * np.minimum(g0, 0.0) ** 2
    V = 0.5 * k * np.minimum(g, 0.0) ** 2
    closed = g <= 0
    cross = (g0 > 0) != (g > 0)
    d = np.where(cross, g - g0, 1.0)            # |g - g0| >= |g0| + |g| when it crosses
    d = np.where(d == 0.0, 1.0, d)
    mean = -(V - V0) / d
    dmean = -(k * np.minimum(g, 0.0) * d - (V - V0)) / (d * d)
    F = np.where(cross, (mean - (1.0 - gamma) * F0) / gamma, -k * np.minimum(g, 0.0))
    kt = np.where(cross, -dmean / gamma, k * closed)
    return F, kt, cross


@dataclass
class _Active:
    """The pairs of the current step and their trial states."""

    pairs: Pairs
    points: ContactPoints
    covers: np.ndarray          # (m, 6) global covers [a's three, b's three]
    Gn: np.ndarray              # (m, 12)
    Gt: np.ndarray
    g0n: np.ndarray
    g0t: np.ndarray
    cohesion: np.ndarray        # (m,) per pair: the joint's, or 0 once broken
    tan_phi: np.ndarray         # (m,)
    tensile: np.ndarray
    k_n: np.ndarray             # (m,) the pair's springs (pmm.contact.law.JointLaw.penalty)
    k_s: np.ndarray
    state: np.ndarray
    sign: np.ndarray
    g_n: np.ndarray             # after the last solve
    g_t: np.ndarray
    dgt: np.ndarray             # tangential increment of the last solve
    consistent: np.ndarray      # (m,) the normal force is energy-consistent (consistent_normal)
    lin: np.ndarray             # the gaps that force was linearized at (the last solve's)
    f_alg: np.ndarray           # that force as the last solve took it, where ``cross``
    cross: np.ndarray           # (m,) opening or closing in the step (consistent_normal)
    ratio: np.ndarray           # (m,) shear over normal force at the step's start (0: none)
    gamma: float                # Newmark's

    def shear_ratio(self) -> np.ndarray:
        """Per pair, the shear force of the step's end as a multiple of the normal force
        taken, for the pairs that open or close in it (0 for the others): a slipping pair's
        -s tan(phi); one that opens keeps the ratio it started the step with, so that its shear
        is released with its normal force (the shear's mean over the step is that ratio times
        the normal force's, as the trapezoid of the true forces has it)."""
        slip = self.cross & (self.state == SLIP)
        opens = self.cross & (self.state == OPEN)
        return np.where(slip, -self.sign * self.tan_phi, np.where(opens, self.ratio, 0.0))


class MovingContact:
    """Pairs found at every step; per sample point, the state carried between steps."""

    def __init__(self, scene, problem: Problem, disc: Discretization):
        self.law = scene_law(scene, problem)
        self.h = problem.h
        self.disc = disc
        self.pc = disc.covers.piece_covers
        self.bnd: Boundary = boundary(problem, disc)
        s = len(self.bnd)
        self.state = np.full(s, OPEN, dtype=np.int8)      # carried per sample point
        self.sign = np.zeros(s)
        self.g_t = np.zeros(s)
        self.partner = np.full(s, -1, dtype=np.int64)     # part of the edge it touched
        self.strong = None                                # set by the first search
        self.active: _Active | None = None
        self._penalty = 0.0
        self.correction: np.ndarray | None = None     # of the last accepted step (_correction)
        self.body = disc.pieces.body

    # -- a step ---------------------------------------------------------------------------------

    def search(self, u: np.ndarray, pred: np.ndarray, gamma: float | None = None) -> None:
        """The pairs at the positions u (global array), reaching past the step's predicted
        move ``pred``; their states start from the last accepted ones. ``gamma``: Newmark's,
        for a time step; under average acceleration (1/2) its pairs without tensile strength
        take the energy-consistent normal force (``consistent_normal``), else (and in a
        static solve, None) the springs of their states."""
        U = u.reshape(-1, 2)
        b = self.bnd
        # the boundary points' predicted move (a cover's value is no point's: after a step in
        # which pairs opened or closed, a_n holds the faces' whole force again, large on the
        # covers along the faces, and the predictor moves those covers far)
        P = np.einsum("sk,skc->sc", b.phi, pred.reshape(-1, 2)[self.pc[b.piece]])
        move = float(np.sqrt(np.max(np.einsum("sc,sc->s", P, P), initial=0.0)))
        reach = min(max(REACH_MOVES * move, REACH_MIN * self.h), REACH_MAX * self.h)
        pairs = find_pairs(b, U, self.pc, reach)
        s, e = pairs.sample, pairs.edge
        pa, pb = b.piece[s], b.edge_piece[e]
        Xb = b.edge_X[e, 0] + pairs.t[:, None] * (b.edge_X[e, 1] - b.edge_X[e, 0])
        phi_b = barycentric(self.disc.grid.triangle_xy(self.disc.pieces.tri[pb]), Xb)
        # both faces of a contact are sampled, each against the other's edges: each pair
        # stands for half of its point's length, so the interface has the springs k_n, k_s
        pts = ContactPoints(pairs.x, pa, pb, b.phi[s], phi_b, pairs.normal, 0.5 * b.weight[s],
                            b.edge_crack[b.edge[s]])
        G = pts.jump_operator()
        Gn = np.einsum("mak,ma->mk", G, pts.normal)
        Gt = np.einsum("mak,ma->mk", G, pts.tangent)
        covers = np.concatenate([self.pc[pa], self.pc[pb]], axis=1)
        tan, cohesion, tensile = self.law.strength(b.edge_crack[b.edge[s]], b.edge_crack[e],
                                                   self.body[pa], self.body[pb]).T
        k_n = self.law.penalty(self.body[pa], self.body[pb])
        k_s = SHEAR_RATIO * k_n
        if self.strong is None:       # the joints that touch at the start keep their strength
            self.strong = np.zeros(len(b), dtype=bool)
            self.strong[s[pairs.gap <= REACH_MIN * self.h]] = True
            self._carry_start(U, s, e, pairs.gap, Gt, covers, tan, cohesion, k_n, k_s)
        same = self.partner[s] == b.edge_part[e]
        state = np.where(same, self.state[s], OPEN).astype(np.int8)
        state[(state == OPEN) & (pairs.gap <= 0)] = STICK
        g0t = np.where(same & (state != OPEN), self.g_t[s], 0.0)
        sign = np.where(same, self.sign[s], 0.0)
        coh = np.where(self.strong[s], cohesion, 0.0)
        ten = np.where(self.strong[s], tensile, 0.0)
        m = len(s)
        self.active = _Active(pairs, pts, covers, Gn, Gt, pairs.gap.copy(), g0t, coh, tan, ten,
                              k_n, k_s, state, sign, pairs.gap.copy(), g0t.copy(), np.zeros(m),
                              (ten <= 0) & (gamma == 0.5), pairs.gap.copy(), np.zeros(m),
                              np.zeros(m, dtype=bool),
                              _start_ratio(state, sign, g0t, pairs.gap, coh, tan, k_n, k_s),
                              0.5 if gamma is None else gamma)

    def _carry_start(self, U: np.ndarray, s: np.ndarray, e: np.ndarray, gap: np.ndarray,
                     Gt: np.ndarray, covers: np.ndarray, tan: np.ndarray,
                     cohesion: np.ndarray, k_n: np.ndarray, k_s: np.ndarray) -> None:
        """The pairs that touch at the start (gap <= 0) stick, each shear spring stretched by
        the tangential jump of the start displacement u0 (Gt u0 = t . (X_point - X_foot):
        how far the faces slid on each other since the reference configuration), which is
        the offset a static solve's shear spring has at u0. So a static equilibrium starts
        with the shear its springs carried (a point stretched beyond c + sigma_n tan(phi)
        slips at that limit, as it did in the static solve); from rest at u = 0 the offsets
        are 0."""
        touch = gap <= 0
        g_t = np.einsum("mk,mk->m", Gt, U[covers].reshape(-1, 12))
        b = self.bnd
        limit = cohesion + np.maximum(-k_n * gap, 0.0) * tan
        slip = touch & (np.abs(k_s * g_t) > limit)      # beyond the limit: slipping at it
        self.state[s[touch]] = np.where(slip, SLIP, STICK)[touch]
        self.sign[s[slip]] = np.sign(g_t[slip])
        self.partner[s[touch]] = b.edge_part[e[touch]]
        self.g_t[s[touch]] = np.where(slip, np.sign(g_t) * limit / k_s, g_t)[touch]

    def reset_step(self) -> None:
        """The step is taken again (smaller dt): the next search starts from the accepted states."""
        self.active = None

    def terms(self) -> ExtraElements:
        """K (m, 12, 12) and f (m, 12) of the pairs for their trial states: the springs, and
        for the pairs of a time step without tensile strength the energy-consistent normal
        force (``consistent_normal``) linearized at the last solve's gap."""
        A = self.active
        w = A.points.weight
        closed = A.state != OPEN
        stick = A.state == STICK
        dg = A.consistent
        kn, ks = A.k_n * w * (closed & ~dg), A.k_s * w * stick
        F, kt, cross = consistent_normal(A.k_n * w, A.g0n, A.lin, A.gamma)
        kt = np.where(dg, kt, 0.0)
        cross &= dg
        slip = (A.state == SLIP) & ~cross
        A.cross = cross
        r = A.shear_ratio()     # opening or closing: the shear in proportion to the normal force
        K = (kn + kt)[:, None, None] * A.Gn[:, :, None] * A.Gn[:, None, :]
        K += ks[:, None, None] * A.Gt[:, :, None] * A.Gt[:, None, :]
        fr = w * A.sign * A.tan_phi * A.k_n * slip - r * kt
        K -= fr[:, None, None] * A.Gt[:, :, None] * A.Gn[:, None, :]
        # not opening or closing: the spring's own force (the same numbers as the springs')
        fc = F - kt * (A.g0n - A.lin)
        fn = np.where(cross, fc, -(kn + kt) * A.g0n)
        f = fn[:, None] * A.Gn - (ks * A.g0t)[:, None] * A.Gt
        coh = w * A.sign * A.cohesion * (A.state == SLIP)
        ft = np.where(cross, r * fc, fr * A.g0n)
        f += (-coh + ft)[:, None] * A.Gt
        keep = closed | (dg & (kt > 0))
        return ExtraElements(A.points.piece_a[keep], A.covers[keep], K[keep], f[keep])

    def update(self, du: np.ndarray) -> int:
        """New trial states from the increment of the last solve; the number that changed."""
        A = self.active
        g_cov = du.reshape(-1, 2)[A.covers].reshape(-1, 12)
        dgn = np.einsum("mk,mk->m", A.Gn, g_cov)
        dgt = np.einsum("mk,mk->m", A.Gt, g_cov)
        g_n, g_t = A.g0n + dgn, A.g0t + dgt
        # the energy-consistent force as the solve took it; its Newton iteration has settled
        # when the gap it was linearized at is the solve's (to NEWTON_RTOL of the step's change)
        F, kt, cross = consistent_normal(A.k_n * A.points.weight, A.g0n, A.lin, A.gamma)
        A.cross = cross & A.consistent
        A.f_alg = np.where(A.cross, F - kt * (g_n - A.lin), 0.0)
        newton = int(np.sum(A.cross & (np.abs(g_n - A.lin)
                                       > NEWTON_RTOL * np.abs(g_n - A.g0n))))
        A.lin = g_n
        sigma_n = np.where(A.cross, A.f_alg / A.points.weight, -A.k_n * g_n)
        state, sign = A.state, A.sign
        new, new_sign = state.copy(), sign.copy()
        limit = A.cohesion + np.maximum(sigma_n, 0.0) * A.tan_phi
        closing = (state == OPEN) & (g_n < 0)
        closing_slip = closing & (np.abs(A.k_s * dgt) > limit)
        new[closing] = STICK
        new[closing_slip] = SLIP
        new_sign[closing_slip] = np.sign(dgt[closing_slip])
        torn = (state != OPEN) & (sigma_n < -A.tensile)
        new[torn] = OPEN
        slips = (state == STICK) & ~torn & (np.abs(A.k_s * g_t) > limit)
        new[slips] = SLIP
        new_sign[slips] = np.sign(g_t[slips])
        reverse = (state == SLIP) & ~torn & (sign * dgt < 0)
        new[reverse & (limit > 0)] = STICK
        free = reverse & (limit <= 0)
        new_sign[free] = np.sign(dgt[free])
        changed = int(np.sum(new != state)) + newton
        # a point that re-sticks after slipping holds the limit it slipped at
        back = (state == SLIP) & (new == STICK)
        A.g0t = np.where(back, sign * limit / A.k_s, A.g0t)
        A.state, A.sign = new, new_sign
        A.g_n, A.g_t, A.dgt = g_n, g_t, dgt
        return changed

    def accept(self, du: np.ndarray) -> float:
        """Keep the step's states per sample point; returns the friction work of the step."""
        A = self.active
        s = A.pairs.sample
        self.state[:] = OPEN
        self.partner[:] = -1
        self.g_t[:] = 0.0
        closed = A.state != OPEN
        sigma_n = np.where(closed, -A.k_n * A.g_n, 0.0)
        limit = A.cohesion + np.maximum(sigma_n, 0.0) * A.tan_phi
        slip = A.state == SLIP
        w = A.points.weight
        # the work of the shear of the pairs that opened or closed, the mean of its start and
        # end as the step takes them (a slipping one's friction; one that opened releases its
        # shear with its normal force)
        start = A.ratio * A.k_n * w * np.maximum(-A.g0n, 0.0)
        end = A.shear_ratio() * A.f_alg - w * A.sign * A.cohesion * (slip & A.cross)
        work = np.where(A.cross, -0.5 * (start + end) * A.dgt, w * limit * np.abs(A.dgt) * slip)
        stick = A.state == STICK
        self.state[s] = A.state
        self.sign[s] = A.sign
        self.partner[s] = self.bnd.edge_part[A.pairs.edge]
        self.g_t[s] = np.where(stick, A.g_t, np.where(slip, A.sign * limit / A.k_s, 0.0))
        broken = slip | (A.state == OPEN)
        self.strong[s[broken]] = False
        w = A.points.weight
        self._penalty = float(np.sum(0.5 * w * (A.k_n * A.g_n**2 * closed
                                                + A.k_s * A.g_t**2 * stick)))
        self._last = A
        self.active = None
        self.correction = self._correction(A)
        return float(np.sum(work))

    def _correction(self, A: _Active) -> np.ndarray | None:
        """The force (global array) that turns the accepted step's end acceleration, which
        holds the energy-consistent force of the pairs that opened or closed in it, into the
        true one at the step's end (the spring's; none for a pair that opened), so that the
        next step starts from the force the faces carry; None when no pair changed."""
        changed = A.cross
        if not changed.any():
            return None
        true = -A.k_n * A.points.weight * np.minimum(A.g_n, 0.0)
        jump = (true - A.f_alg)[changed]
        jump_t = A.shear_ratio()[changed] * jump
        cov = A.covers[changed]
        dofs = (2 * cov[:, :, None] + np.arange(2)).reshape(len(cov), 12)
        force = jump[:, None] * A.Gn[changed] + jump_t[:, None] * A.Gt[changed]
        return np.bincount(dofs.ravel(), force.ravel(), self.disc.n_dofs)

    # -- what is recorded -----------------------------------------------------------------------

    def penalty_energy(self) -> float:
        return self._penalty

    def counts(self) -> dict[str, int]:
        A = getattr(self, "_last", None)
        if A is None:
            return {name: 0 for name in STATE_NAMES}
        return {name: int(np.sum(A.state == k)) for k, name in enumerate(STATE_NAMES)}

    def result(self, solution=None):
        """The last accepted pairs in the form of the crack-face output (a ContactResult's
        fields: points, jump = g_n n + g_t t, state, slip_sign, law, solution). The points are
        put back at their reference positions, so that the output's ``displacement`` (from
        ``solution``, the current state) warps them like the pieces."""
        A = getattr(self, "_last", None)
        if A is None:
            return None
        from dataclasses import replace
        from types import SimpleNamespace
        p = A.points
        tri = self.disc.grid.triangle_xy(self.disc.pieces.tri[p.piece_a])
        reference = replace(p, xy=np.einsum("mk,mkc->mc", p.phi_a, tri))
        jump = A.g_n[:, None] * p.normal + A.g_t[:, None] * p.tangent
        law = replace(self.law, k_n=A.k_n, k_s=A.k_s, tan_phi=A.tan_phi, cohesion=A.cohesion,
                      tensile=A.tensile)
        return SimpleNamespace(points=reference, jump=jump, state=A.state, slip_sign=A.sign,
                               law=self.law, point_law=law, solution=solution)
