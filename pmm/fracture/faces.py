"""Tractions on crack faces, as the interaction integral and the criteria need them.

Two sources act on a face: the pressure in the crack (uniform plus water below its level, in
every contact state: effective stress) and, where the faces touch, the contact springs of the
converged open-close state (normal compression and the stick or friction shear). The springs
are known at the contact points only; along the crack they are interpolated in arc length. The
points within END_SKIP h of a crack's end are left out and the traction there is held at the
next one's: next to a tip the faces belong to the tip's own triangle or touch it, the jump
there is not the crack's, and those springs carry only a fraction of the contact stress that
the material transmits around the tip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely



#: contact points this close to a crack's end (in h) do not set the face traction
END_SKIP = 1.5
#: half-width of the moving average of the spring tractions along the crack (in h)
SMOOTH_H = 1.0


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
    (global components) acting on the face on the crack's left (the right face takes minus it);
    ``closed`` (k,) whether the point touches."""

    s: np.ndarray
    left: np.ndarray
    closed: np.ndarray
    weight: np.ndarray | None = None    # (k,) length each point stands for
    window: float = 0.0                 # half-width of the moving average, m

    def at(self, s: np.ndarray) -> np.ndarray:
        """Traction on the left face (m, 2) at arc lengths s: the weighted mean of the points
        within ``window`` (the penalty tractions alternate from point to point by tens of
        percent, and the tip's end weighs most in the integrals), held at the mean of the last
        2 window beyond the ends."""
        s = np.asarray(s, float)
        if len(self.s) == 0:
            return np.zeros((len(s), 2))
        w = np.ones(len(self.s)) if self.weight is None else self.weight
        lo_end, hi_end = self.s[0] + self.window, self.s[-1] - self.window
        q = np.clip(s, lo_end, hi_end) if lo_end < hi_end else np.full(len(s), 0.5 * (lo_end + hi_end))
        cw = np.concatenate([[0.0], np.cumsum(w)])
        ct = np.vstack([np.zeros((1, 2)), np.cumsum(w[:, None] * self.left, axis=0)])
        lo = np.searchsorted(self.s, q - self.window, side="left")
        hi = np.searchsorted(self.s, q + self.window, side="right")
        empty = hi <= lo
        hi = np.where(empty, np.minimum(lo + 1, len(self.s)), hi)
        lo = np.where(empty, hi - 1, lo)
        return (ct[hi] - ct[lo]) / np.maximum(cw[hi] - cw[lo], np.finfo(float).tiny)[:, None]

    def closed_near(self, s: float, reach: float) -> bool:
        """Whether the contact point nearest to arc length s (within reach) is closed."""
        if len(self.s) == 0:
            return False
        k = int(np.argmin(np.abs(self.s - s)))
        return bool(abs(self.s[k] - s) <= reach and self.closed[k])


def spring_tractions(contact) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_n (m,), tau_b (m,)) carried by the springs of a ContactResult: the compression
    -k_n g_n and the shear traction on face b along t (stick: -k_s g_t; slip: against the slip,
    c + tan(phi) sigma_n); zero at open points."""
    from ..contact.law import OPEN, SLIP, STICK     # contact needs fracture's point lookup

    law, state, p = contact.law, contact.state, contact.points
    g_n = np.einsum("mk,mk->m", contact.jump, p.normal)
    g_t = np.einsum("mk,mk->m", contact.jump, p.tangent)
    sigma = np.where(state != OPEN, -law.k_n * g_n, 0.0)
    tau = np.where(state == STICK, -law.k_s * g_t,
                   np.where(state == SLIP, -contact.slip_sign
                            * (law.cohesion + law.tan_phi * np.maximum(sigma, 0.0)), 0.0))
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
    inner = (s > END_SKIP * problem.h) & (s < line.length - END_SKIP * problem.h)
    if np.any(inner):
        sel, s, on_b, n = sel[inner], s[inner], on_b[inner], n[inner]
    w = pts.weight[sel]
    left_normal = _left_normals(np.asarray(problem.cracks[crack].points, float), s)
    b_left = np.einsum("mk,mk->m", n, left_normal) > 0
    left = np.where(b_left[:, None], on_b, -on_b)
    order = np.argsort(s, kind="stable")
    return ContactTractions(s[order], left[order], (contact.state[sel] != OPEN)[order],
                            w[order], SMOOTH_H * problem.h)


def _left_normals(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Left unit normals (m, 2) of a polyline at arc lengths s."""
    d = np.diff(points, axis=0)
    L = np.linalg.norm(d, axis=1)
    seg = np.clip(np.searchsorted(np.cumsum(L), s, side="left"), 0, len(L) - 1)
    u = d[seg] / L[seg, None]
    return np.stack([-u[:, 1], u[:, 0]], axis=1)
