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
touch when the dynamic stage starts (a joint that has not moved yet) and whose bond did not
part in the static stage (``inherit_parted``). A pair that opens or slips (further than
SLIPPED h in a step) loses both for good (its point is broken: friction only, no tension);
pairs that form later, between parts that met in motion, never have them.
A pair held at its slip limit that a step moves by round-off has not slipped, and the
settling of the start (pmm.solvers.dynamic_start) breaks no bond: a block the static stage
holds by cohesion with its corners at the slip limit would else lose them at once and unzip.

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
from .warm import parted_samples
from ..geometry.grid import barycentric

#: the search reaches this multiple of the largest predicted move of the step ...
REACH_MOVES = 3.0
#: ... and at least this fraction of h
REACH_MIN = 0.02
#: a slipping pair's slip in a step, relative to h, beyond which it has slipped (its bond
#: breaks): below it, round-off of a pair held at its limit
SLIPPED = 1e-9
#: changes between open and closed in one step's open-close iteration after which a point
#: stays closed for the rest of it
CYCLE_FLIPS = 4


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
    lam: float                  # the friction's normal stress: fc0 + lam sigma_n (lag)
    fc0: np.ndarray             # (m,) its part carried from the step before
    flips: np.ndarray           # (m,) changes between open and closed in this step
    sig0: np.ndarray            # (m,) the friction's normal stress carried (held while open)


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
        self.parted = np.zeros(s, dtype=bool)   # bonds parted in the static stage (inherit_parted)
        self.active: _Active | None = None
        self._penalty = 0.0
        self.body = disc.pieces.body
        self.sigma = np.zeros(s)        # the normal stress friction takes, carried per point
        self.lag = scene.dynamic.friction_lag if scene.dynamic is not None else 0.0

    # -- a step ---------------------------------------------------------------------------------

    def search(self, u: np.ndarray, pred: np.ndarray, dt: float | None = None) -> None:
        """The pairs at the positions u (global array), reaching past the step's predicted
        move ``pred``; their states start from the last accepted ones."""
        U = u.reshape(-1, 2)
        move = float(np.max(np.linalg.norm(pred.reshape(-1, 2), axis=1), initial=0.0))
        reach = max(REACH_MOVES * move, REACH_MIN * self.h)
        b = self.bnd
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
            self.strong &= ~self.parted
            self._carry_start(U, s, e, pairs.gap, Gt, covers, tan,
                              np.where(self.parted[s], 0.0, cohesion), k_n, k_s)
        same = self.partner[s] == b.edge_part[e]
        state = np.where(same, self.state[s], OPEN).astype(np.int8)
        state[(state == OPEN) & (pairs.gap <= 0)] = STICK
        g0t = np.where(same & (state != OPEN), self.g_t[s], 0.0)
        sign = np.where(same, self.sign[s], 0.0)
        coh = np.where(self.strong[s], cohesion, 0.0)
        ten = np.where(self.strong[s], tensile, 0.0)
        m = len(s)
        lam = 1.0 if dt is None or self.lag <= 0 else dt / (self.lag + dt)
        sig0 = np.where(same, self.sigma[s], 0.0)
        fc0 = (1.0 - lam) * sig0
        self.active = _Active(pairs, pts, covers, Gn, Gt, pairs.gap.copy(), g0t, coh, tan, ten,
                              k_n, k_s, state, sign, pairs.gap.copy(), g0t.copy(), np.zeros(m),
                              lam, fc0, np.zeros(m, dtype=np.int64), sig0)

    def inherit_parted(self, points: ContactPoints | None, parted: np.ndarray | None) -> None:
        """The bonds that parted in the static stage (its contact ``points`` and their
        ``parted`` mask, of the solve the stage starts from) stay parted: the sample points
        on their faces (pmm.contact.warm.parted_samples) start with friction only."""
        if points is None or parted is None or self.strong is not None:
            return
        b = self.bnd
        d = b.edge_X[b.edge, 1] - b.edge_X[b.edge, 0]
        n = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
        self.parted = parted_samples(points, parted, b.X, n, b.edge_crack[b.edge], self.h)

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
        self.sigma[s[touch]] = np.maximum(-k_n * gap, 0.0)[touch]

    def reset_step(self) -> None:
        """The step is taken again (smaller dt): the next search starts from the accepted states."""
        self.active = None

    def terms(self) -> ExtraElements:
        """K (m, 12, 12) and f (m, 12) of the pairs for their trial states."""
        A = self.active
        w = A.points.weight
        closed = A.state != OPEN
        stick = A.state == STICK
        slip = A.state == SLIP
        kn, ks = A.k_n * w * closed, A.k_s * w * stick
        K = kn[:, None, None] * A.Gn[:, :, None] * A.Gn[:, None, :]
        K += ks[:, None, None] * A.Gt[:, :, None] * A.Gt[:, None, :]
        fr = w * A.sign * A.tan_phi * A.lam * A.k_n * slip
        K -= fr[:, None, None] * A.Gt[:, :, None] * A.Gn[:, None, :]
        f = -(kn * A.g0n)[:, None] * A.Gn - (ks * A.g0t)[:, None] * A.Gt
        f += (-(w * A.sign * (A.cohesion + A.tan_phi * A.fc0) * slip)
              + fr * A.g0n)[:, None] * A.Gt
        return ExtraElements(A.points.piece_a[closed], A.covers[closed], K[closed], f[closed])

    def update(self, du: np.ndarray) -> int:
        """New trial states from the increment of the last solve; the number that changed."""
        A = self.active
        g_cov = du.reshape(-1, 2)[A.covers].reshape(-1, 12)
        dgn = np.einsum("mk,mk->m", A.Gn, g_cov)
        dgt = np.einsum("mk,mk->m", A.Gt, g_cov)
        g_n, g_t = A.g0n + dgn, A.g0t + dgt
        sigma_n = -A.k_n * g_n
        state, sign = A.state, A.sign
        new, new_sign = state.copy(), sign.copy()
        limit = A.cohesion + np.maximum(A.fc0 + A.lam * sigma_n, 0.0) * A.tan_phi
        closing = (state == OPEN) & (g_n < 0)
        closing_slip = closing & (np.abs(A.k_s * dgt) > limit)
        new[closing] = STICK
        new[closing_slip] = SLIP
        new_sign[closing_slip] = np.sign(dgt[closing_slip])
        # with a friction lag, a point that went open and closed again twice in this step's
        # iteration stays closed: its gap cycles about zero (1e-10 m on the wet incline) as
        # the friction it carries from its history comes and goes with its state
        torn = (state != OPEN) & (sigma_n < -A.tensile)
        if self.lag > 0:
            torn &= A.flips < CYCLE_FLIPS
        new[torn] = OPEN
        slips = (state == STICK) & ~torn & (np.abs(A.k_s * g_t) > limit)
        new[slips] = SLIP
        new_sign[slips] = np.sign(g_t[slips])
        reverse = (state == SLIP) & ~torn & (sign * dgt < 0)
        new[reverse & (limit > 0)] = STICK
        free = reverse & (limit <= 0)
        new_sign[free] = np.sign(dgt[free])
        changed = int(np.sum(new != state))
        A.flips += (new == OPEN) != (state == OPEN)
        # a point that re-sticks after slipping holds the limit it slipped at
        back = (state == SLIP) & (new == STICK)
        A.g0t = np.where(back, sign * limit / A.k_s, A.g0t)
        A.state, A.sign = new, new_sign
        A.g_n, A.g_t, A.dgt = g_n, g_t, dgt
        return changed

    def accept(self, du: np.ndarray, breaks: bool = True) -> float:
        """Keep the step's states per sample point; returns the friction work of the step.
        A bonded pair that opened, or slipped further than SLIPPED h in the step, loses its
        bond (a pair at its slip limit that the step moved by round-off has not slipped);
        ``breaks`` False: no bond breaks (the settling of the start, pmm.solvers.dynamic_start,
        which is no motion)."""
        A = self.active
        s = A.pairs.sample
        self.state[:] = OPEN
        self.partner[:] = -1
        self.g_t[:] = 0.0
        self.sigma[:] = 0.0
        closed = A.state != OPEN
        sigma_n = np.where(closed, -A.k_n * A.g_n, 0.0)
        sigma_f = A.fc0 + A.lam * sigma_n
        limit = A.cohesion + np.maximum(sigma_f, 0.0) * A.tan_phi
        slip = A.state == SLIP
        stick = A.state == STICK
        self.state[s] = A.state
        self.sign[s] = A.sign
        self.partner[s] = self.bnd.edge_part[A.pairs.edge]
        self.sigma[s] = np.where(closed, sigma_f, A.sig0)
        self.g_t[s] = np.where(stick, A.g_t, np.where(slip, A.sign * limit / A.k_s, 0.0))
        broken = (slip & (A.sign * A.dgt > SLIPPED * self.h)) | (A.state == OPEN)
        if breaks:
            self.strong[s[broken]] = False
        w = A.points.weight
        self._penalty = float(np.sum(0.5 * w * (A.k_n * A.g_n**2 * closed
                                                + A.k_s * A.g_t**2 * stick)))
        self._last = A
        self.active = None
        return float(np.sum(w * limit * np.abs(A.dgt) * slip))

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
