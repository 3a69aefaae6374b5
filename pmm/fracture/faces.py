"""Tractions on crack faces, as the interaction integral and the criteria need them.

Two sources act on a face: the pressure in the crack (uniform plus water below its level, in
every contact state: effective stress) and, where the faces touch, the contact springs of the
converged open-close state (normal compression and the stick or friction shear). The springs
are known at the contact points only; along the crack they are fitted in arc length
(``ContactTractions.at``). The points within END_SKIP h of a tip are left out and the
traction there is the line of the next ones extended: the tip triangle's nodes keep their
covers whole across the crack, and their stars reach 2 h from the tip, so the jump there is
not the crack's, and those springs carry a fraction of the contact stress (down to 0.1 of it
at h/4 from the tip, 1.5 of it at 1 h) that the material transmits around the tip. (Their
overshoot reaches 3 h: with 3 h the closed friction crack of BENCHMARKS 12 at h = a/40 has
K_II -0.3 %, with 1.5 h +1.7 %; a crack 8 to 20 h long keeps 1.5 h, as 3 h leaves too little of
it: the closed cracks of the slope story and of the inclined crack at h = a/5 came out with
K_I > 0.) A crack's end on a body's boundary is no tip: its points are kept.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely



#: contact points this close to a tip (in h) do not set the face traction
END_SKIP = 3.0
#: ... but at most this fraction of the crack's length, and at least END_SKIP_MIN h: a crack
#: only 10 to 20 h long keeps its closed faces' trend (the closed cracks of the slope story)
END_SKIP_CRACK = 0.1
END_SKIP_MIN = 1.5
#: half-width of the hat-weighted mean of the spring tractions along the crack (in h): two
#: periods of their up/down alternation from edge to edge
SMOOTH_H = 2.0
#: a kink sharper than this (degrees) ends a straight run of the crack: the fit of the springs'
#: tractions stays on one run (a plane at another angle carries other tractions of the same
#: stress: the shear kinks of a closed tip turn the crack by 70 degrees)
RUN_KINK_DEG = 15.0
#: an end's slope is carried beyond the last point only when the points it is fitted on (with
#: weight) span this many times the distance it is carried: BENCHMARKS 12 kinked (a 0.3 a last
#: segment, h = a/20: 3 h of springs, 3 h to the tip) read K_II 0.77 and 1.49 of the reference
#: with the slope (70 and 30 degree kinks), 0.35 and 0.30 without; examples/slope_dry.toml's
#: closed run (1.3-1.5 m of weighted points, 0.7 m to the tip) keeps its trend with depth
SLOPE_SPAN = 1.5


def face_pressure(problem, crack: int, xy: np.ndarray) -> np.ndarray:
    """Pressure (m,) on the faces of a crack at points xy: uniform plus water below its level."""
    c = problem.cracks[crack]
    p = np.full(len(xy), float(c.pressure))
    if c.water and problem.water_level is not None:
        p += problem.water_unit_weight * np.maximum(problem.water_level - xy[:, 1], 0.0)
    return p


@dataclass(frozen=True)
class ContactTractions:
    """Spring tractions of one crack's contact points, along the crack.

    ``s`` (k,) arc length from the crack's first point (sorted); ``left`` (k, 2) the traction
    (global components, or local ones with ``polyline``) acting on the face on the crack's left (the right face takes minus it);
    ``closed`` (k,) whether the point touches."""

    s: np.ndarray
    left: np.ndarray
    closed: np.ndarray
    weight: np.ndarray | None = None    # (k,) length each point stands for
    window: float = 0.0                 # half-width of the hat of the fit, m
    #: the crack's polyline: when given, ``left`` holds the components along the left normal
    #: and along the crack at each point, fitted so, and ``at`` turns them back at s (a fit
    #: of global components across a kink would carry one segment's direction onto the next)
    polyline: np.ndarray | None = None
    #: arc lengths of the kinks that split the crack into straight runs (``straight_runs``):
    #: the traction at s is fitted on the points of its own run only (on all of them where
    #: its run has none)
    runs: np.ndarray | None = None
    #: (start, end) arc lengths of the stretch the points stand for (their run, or the whole
    #: crack), out to which ``at`` may be asked: how far an end's slope is carried
    span: tuple[float, float] | None = None

    def at(self, s: np.ndarray) -> np.ndarray:
        """Traction on the left face (m, 2) at arc lengths s, fitted on each run's own points
        (``_fit``)."""
        s = np.asarray(s, float)
        if self.runs is None or len(self.runs) == 0 or len(self.s) == 0:
            return self._fit(s)
        point_run = np.searchsorted(self.runs, self.s, side="right")
        query_run = np.searchsorted(self.runs, s, side="right")
        bounds = np.concatenate([[self.span[0] if self.span else -np.inf], self.runs,
                                 [self.span[1] if self.span else np.inf]])
        out = np.zeros((len(s), 2))
        for run in np.unique(query_run):
            q = query_run == run
            mine = point_run == run
            if not mine.any():
                out[q] = self._fit(s[q])
                continue
            sm = self.s[mine]
            lo = bounds[run] if np.isfinite(bounds[run]) else sm[0]
            hi = bounds[run + 1] if np.isfinite(bounds[run + 1]) else sm[-1]
            part = replace(self, s=sm, left=self.left[mine], closed=self.closed[mine],
                           weight=None if self.weight is None else self.weight[mine], runs=None,
                           span=(float(lo), float(hi)))
            out[q] = part._fit(s[q])
        return out

    def _fit(self, s: np.ndarray) -> np.ndarray:
        """Traction on the left face (m, 2) at arc lengths s: the straight line fitted to the
        points within ``window`` of s, weighted by their length and a hat falling from 1 at s
        to 0 at s +- window, taken at s; beyond the ends, the value of the last window's line
        at its centre, extended with the slope of the last 2 window's line.

        Why a hat: the penalty tractions alternate from face edge to face edge (the grid's up
        and down triangles along the crack, +-7 % in the middle, tens of percent near a tip),
        and a flat window holds a whole edge more or less of one kind depending on where it
        stands: its mean next to the two tips of the closed crack of BENCHMARKS 12 (h = a/20)
        was 1.030 and 0.947 of sigma, the hat's 0.996-0.998; the tip's end weighs most in the
        integrals. Why extended: the contact stress of a crack in the ground grows with depth,
        and the end's value held flat is the one some h short of the tip (K_I of the closed
        edge crack of BENCHMARKS 19 at h = a/10, of the water-only value: 3.2 % with the flat
        mean held, -9.0 % with the hat's held from 3 h, -0.1 % extended); the slope from twice the window (at most half the points' span, at least the window), as
        the window's own swings with the alternation, and from the closed points next to the
        end up to the first open one, where they span one window at least (else flat), and
        the end's value too from those where open points fall in its window: a line or a mean
        through the faces' open-to-closed turn is no trend (the dry slope's crack,
        examples/slope_dry.toml at h = 0.5, is open from 0.2 to 1.7 m of its 4 m: a line
        through both sides of that gap took K_II to -15 kPa m^0.5 and grew the crack; from
        the closed side alone K_I, K_II are -0.8, -3.0 kPa m^0.5: it stays shut). The end's
        level moves from the window's line to its closed run's in the measure of the hat weight
        that run holds (1 where no open point falls in the window, 0 for a run of the end point
        alone, which lies on the hat's edge): the end point had switched the whole level by
        lying, by round-off, just inside or on the window's edge (the mirrored closed kinked
        crack of the wing test read K_II 14471 and -14225 Pa m^0.5 on the same contact
        solution). A lone closed point next to the tip's skipped stretch is a spring at the
        faces' open-to-closed turn or one of the alternation's closed edges, not the stretch's
        trend: its value, carried flat over 1-1.5 m to the tip, had moved the two-layer slope's
        K_II (tests/test_outside5_layers.py, 13 m of water) from -2164 to -9898 Pa m^0.5."""
        s = np.asarray(s, float)
        if len(self.s) == 0:
            return np.zeros((len(s), 2))
        W = max(self.window, np.finfo(float).tiny)
        c = self._centre(s, W)
        level, _ = self._line(c, W)
        W2 = float(np.clip(0.5 * (self.s[-1] - self.s[0]), W, 2 * W))
        # each end from the closed points it reaches without crossing an open one: its slope,
        # and its level where open points fall in the end's window
        shut = np.flatnonzero(~self.closed)
        order = np.arange(len(self.s))
        low = order < (shut[0] if len(shut) else len(self.s))
        high = order > (shut[-1] if len(shut) else -1)
        ends = np.array([self.s[0] + W2, self.s[-1] - W2])
        # a slope carried beyond the points must come from SLOPE_SPAN times the span it is
        # carried over: the up/down alternation of a few points makes the slope of a short
        # run's end (a kink's 3 h step with 1.5-3 h of it skipped) anything
        lo_end, hi_end = self.span if self.span is not None else (self.s[0], self.s[-1])
        _, slope_low = self._line(ends[:1], W2, low, max(W, SLOPE_SPAN * (self.s[0] - lo_end)))
        _, slope_high = self._line(ends[1:], W2, high,
                                   max(W, SLOPE_SPAN * (hi_end - self.s[-1])))
        w = np.ones(len(self.s)) if self.weight is None else self.weight
        for run, centre, side, u in ((low, self.s[0] + W, s < c, self.s - self.s[0]),
                                     (high, self.s[-1] - W, s > c, self.s[-1] - self.s)):
            if not (len(shut) and run.any() and np.any(side)):
                continue
            # the end's window is the hat about centre; its weights measured from the end point
            # itself (u = 0 exactly there: no round-off decides whether the end point counts)
            hat = w * np.clip(np.minimum(u, 2 * W - u) / W, 0.0, None)
            total = hat.sum()
            held = hat[run].sum() / total if total > 0 else 0.0
            if held > 0:
                run_level, _ = self._line(np.array([centre]), W, run)
                level = np.where(side[:, None], level + held * (run_level - level), level)
        slope = np.where((s < c)[:, None], slope_low, np.where((s > c)[:, None], slope_high, 0.0))
        value = level + slope * (s - c)[:, None]
        if self.polyline is None:
            return value
        normal = left_normals(self.polyline, s)
        along = np.stack([normal[:, 1], -normal[:, 0]], axis=1)
        return value[:, :1] * normal + value[:, 1:] * along

    def _centre(self, s: np.ndarray, W: float) -> np.ndarray:
        """s kept at least W inside the points' span (the middle of a span shorter than 2 W)."""
        lo, hi = self.s[0] + W, self.s[-1] - W
        return np.clip(s, lo, hi) if lo < hi else np.full(len(s), 0.5 * (lo + hi))

    def _line(self, c: np.ndarray, W: float, use: np.ndarray | None = None,
              min_span: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(value (m, 2) at c, slope (m, 2)) of the line fitted to the points within W of each
        c, weighted by length times the hat 1 - |s - c| / W (a lone point: its value, flat);
        only the points ``use`` (all if None), and flat where those span less than min_span."""
        w = np.ones(len(self.s)) if self.weight is None else self.weight
        if use is not None:
            w = np.where(use, w, 0.0)
        lo = np.searchsorted(self.s, c - W, side="left")
        hi = np.searchsorted(self.s, c + W, side="right")
        hi = np.maximum(hi, np.minimum(lo + 1, len(self.s)))
        lo = np.minimum(lo, hi - 1)
        count = hi - lo                        # the (query, point) pairs, flattened
        q = np.repeat(np.arange(len(c)), count)
        i = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + lo[q]
        d = self.s[i] - c[q]
        k = w[i] * np.maximum(1.0 - np.abs(d) / W, 0.0)
        k = np.where(np.bincount(q, k, len(c))[q] > 0, k, w[i])
        S0, S1, S2 = (np.bincount(q, k * d**j, len(c)) for j in range(3))
        F0, F1 = (np.stack([np.bincount(q, k * d**j * self.left[i, a], len(c))
                            for a in range(2)], 1) for j in range(2))
        det = S0 * S2 - S1**2
        ok = det > 1e-12 * np.maximum(S0 * S2, np.finfo(float).tiny)
        if min_span > 0:
            used = k > 0
            first = np.full(len(c), np.inf)
            last = np.full(len(c), -np.inf)
            np.minimum.at(first, q[used], self.s[i[used]])
            np.maximum.at(last, q[used], self.s[i[used]])
            ok &= last - first >= min_span
        slope = np.where(ok[:, None], (S0[:, None] * F1 - S1[:, None] * F0)
                         / np.where(ok, det, 1.0)[:, None], 0.0)
        return (F0 - slope * S1[:, None]) / np.maximum(S0, np.finfo(float).tiny)[:, None], slope

    def closed_near(self, s: float, reach: float) -> bool:
        """Whether the contact point nearest to arc length s (within reach) is closed."""
        if len(self.s) == 0:
            return False
        k = int(np.argmin(np.abs(self.s - s)))
        return bool(abs(self.s[k] - s) <= reach and self.closed[k])


def spring_tractions(contact) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_n (m,), tau_b (m,)) carried by the springs of a ContactResult: the compression
    -k_n g_n and the shear traction on face b along t (stick: -k_s g_t; slip: against the slip,
    c + tan(phi) sigma_n with the signed sigma_n, as the system's friction has it
    (pmm.contact.law.contact_terms): a tension within the tensile strength lowers it); zero at
    open points. The crack-face output (pmm.snapshot) reports these."""
    from ..contact.law import OPEN, SLIP, STICK     # contact needs fracture's point lookup

    law, state, p = contact.point_law, contact.state, contact.points
    g_n = np.einsum("mk,mk->m", contact.jump, p.normal)
    g_t = np.einsum("mk,mk->m", contact.jump, p.tangent)
    sigma = np.where(state != OPEN, -law.k_n * g_n, 0.0)
    tau = np.where(state == STICK, -law.k_s * g_t,
                   np.where(state == SLIP, -contact.slip_sign
                            * (law.cohesion + law.tan_phi * sigma), 0.0))
    return sigma, tau


def crack_contact_tractions(problem, contact, crack: int) -> ContactTractions:
    """The spring tractions of ``contact`` on the faces of one crack."""
    from ..contact.law import OPEN

    pts = contact.points
    sel = np.flatnonzero(pts.crack == crack)
    if len(sel) == 0:
        return ContactTractions(np.zeros(0), np.zeros((0, 2)), np.zeros(0, bool))
    sigma, tau = spring_tractions(contact)
    n, t = pts.normal[sel], pts.tangent[sel]
    on_b = sigma[sel, None] * n + tau[sel, None] * t          # traction on face b (side +n)
    line = shapely.LineString(np.asarray(problem.cracks[crack].points, float))
    s = shapely.line_locate_point(line, shapely.points(pts.xy[sel]))
    first_tip, last_tip = crack_ends_inside(problem, crack)
    skip = max(min(END_SKIP * problem.h, END_SKIP_CRACK * line.length), END_SKIP_MIN * problem.h)
    inner = ((s > skip) | (not first_tip)) & ((s < line.length - skip) | (not last_tip))
    runs = straight_runs(np.asarray(problem.cracks[crack].points, float))
    run = np.searchsorted(runs, s, side="right")
    for end in (run.min(initial=0), run.max(initial=0)):
        # a tip's run shorter than the skip keeps its own points: better the springs next to
        # the tip than a fit carried over from a plane at another angle
        mine = run == end
        if mine.any() and not np.any(inner & mine):
            inner |= mine
    if np.any(inner):
        sel, s, on_b, n = sel[inner], s[inner], on_b[inner], n[inner]
    w = pts.weight[sel]
    left_normal = left_normals(np.asarray(problem.cracks[crack].points, float), s)
    b_left = np.einsum("mk,mk->m", n, left_normal) > 0
    left = np.where(b_left[:, None], on_b, -on_b)
    along = np.stack([left_normal[:, 1], -left_normal[:, 0]], axis=1)
    local = np.stack([np.einsum("mk,mk->m", left, left_normal),
                      np.einsum("mk,mk->m", left, along)], axis=1)
    order = np.argsort(s, kind="stable")
    return ContactTractions(s[order], local[order], (contact.state[sel] != OPEN)[order],
                            w[order], SMOOTH_H * problem.h,
                            np.asarray(problem.cracks[crack].points, float), runs,
                            (0.0, float(line.length)))


def straight_runs(points: np.ndarray) -> np.ndarray:
    """Arc lengths (k,) of a polyline's vertices where it kinks by more than RUN_KINK_DEG."""
    d = np.diff(points, axis=0)
    L = np.linalg.norm(d, axis=1)
    if len(L) < 2:
        return np.zeros(0)
    u = d / np.maximum(L, np.finfo(float).tiny)[:, None]
    turn = np.degrees(np.abs(np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0],
                                        np.einsum("sk,sk->s", u[:-1], u[1:]))))
    return np.cumsum(L)[:-1][turn > RUN_KINK_DEG]


def crack_ends_inside(problem, crack: int) -> np.ndarray:
    """(2,) whether the crack's first and last points lie strictly inside a body (more than
    1e-6 h from every boundary): tips, where the jump dies in the tip's triangle and the elastic
    strain is singular; an end on the boundary is a mouth."""
    pts = np.asarray(problem.cracks[crack].points, float)
    ends = shapely.points(pts[[0, -1]])
    tol = 1e-6 * problem.h
    inside = np.zeros(2, dtype=bool)
    for body in problem.bodies:
        inside |= shapely.contains(body, ends) & (shapely.distance(body.boundary, ends) > tol)
    return inside


def left_normals(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Left unit normals (m, 2) of a polyline at arc lengths s."""
    d = np.diff(points, axis=0)
    L = np.linalg.norm(d, axis=1)
    seg = np.clip(np.searchsorted(np.cumsum(L), s, side="left"), 0, len(L) - 1)
    u = d[seg] / L[seg, None]
    return np.stack([-u[:, 1], u[:, 0]], axis=1)
