"""Contact points: pairs of material points facing each other across a crack or an interface.

Each crack face and each body boundary edge of a piece is sampled at 2 Gauss points. The point
opposite a Gauss point x of piece a is x + r n (n: a's outward normal; r: 3 times the half-width
of the crack's strip, or a tiny offset for a body boundary); the piece b that holds it, if any,
is a's partner there: a grid lookup, never an all-pairs search. Each pair is kept once for a
crack, from the face whose normal points along the crack's left normal. Between bodies both
faces are sampled, each point standing for half its length (as the dynamic stage's search,
pmm.contact.motion, pairs them): a face sampled on one side only leaves the other's piece
unheld where its edge reaches past the first's (a block's corner over a long edge of the body
below), and that piece interpenetrates the static answer by what the dynamic stage's springs
then push back at once. A body's edge is sampled on the part of it that lies on another
body's boundary only, so that the weights add up to the length in contact (an edge that
reaches past a block's corner would else keep or lose half its length at a time). Every pair
between bodies is oriented from the body with the lower index (a the lower body's piece, n its
outward normal).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..discretize import Discretization
from ..fem.edges import Edges, cut_edges, on_segments, split_where_touched
from ..fem.supports import GAUSS_T, GAUSS_W
from ..geometry.grid import barycentric
from ..geometry.pieces import CRACK_GAP
from ..problem import Problem
from ..fracture.tips import pieces_at

#: offset, relative to h, at which a boundary edge looks for a touching body
TOUCH_OFFSET = 2e-8


@dataclass(frozen=True)
class ContactPoints:
    xy: np.ndarray          # (m, 2) on the face of piece a
    piece_a: np.ndarray     # (m,)
    piece_b: np.ndarray     # (m,)
    phi_a: np.ndarray       # (m, 3) shape values of a's triangle at xy
    phi_b: np.ndarray       # (m, 3) shape values of b's triangle at the opposite point
    normal: np.ndarray      # (m, 2) unit, from a towards b
    weight: np.ndarray      # (m,) length the point stands for, m
    crack: np.ndarray       # (m,) crack index, -1 between bodies

    def __len__(self) -> int:
        return len(self.piece_a)

    @property
    def tangent(self) -> np.ndarray:
        return np.stack([-self.normal[:, 1], self.normal[:, 0]], axis=1)

    def jump_operator(self) -> np.ndarray:
        """G (m, 2, 12): g = u_b - u_a from the covers [a's three, b's three] (x, y each)."""
        m = len(self)
        G = np.zeros((m, 2, 12))
        for k in range(3):
            G[:, 0, 2 * k] = -self.phi_a[:, k]
            G[:, 1, 2 * k + 1] = -self.phi_a[:, k]
            G[:, 0, 6 + 2 * k] = self.phi_b[:, k]
            G[:, 1, 6 + 2 * k + 1] = self.phi_b[:, k]
        return G


def gauss_points(edges: Edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss points (2e, 2), their edge (2e,), weights (2e,): the first Gauss point of every
    edge, then the second (both stages' sampling)."""
    x = np.concatenate([edges.xy[:, 0] + t * (edges.xy[:, 1] - edges.xy[:, 0]) for t in GAUSS_T])
    e = np.tile(np.arange(len(edges.piece)), len(GAUSS_T))
    w = np.concatenate([wt * edges.length for wt in GAUSS_W])
    return x, e, w


def _pair(disc: Discretization, edges: Edges, reach: float, crack: np.ndarray) -> ContactPoints:
    """Partners of the Gauss points of ``edges`` at distance ``reach`` along their normals."""
    x, e, w = gauss_points(edges)
    n = edges.normal[e]
    xb = x + reach * n
    b = pieces_at(disc, xb)
    ok = b >= 0
    a = edges.piece[e]
    ok &= b != a
    x, xb, n, w, a, b, e = x[ok], xb[ok], n[ok], w[ok], a[ok], b[ok], e[ok]
    tri = disc.grid.triangle_xy
    return ContactPoints(x, a, b, barycentric(tri(disc.pieces.tri[a]), x),
                         barycentric(tri(disc.pieces.tri[b]), xb), n, w, crack[e])


def crack_contact_points(problem: Problem, disc: Discretization) -> ContactPoints:
    """Pairs across the crack faces (one side of each crack samples, the other answers)."""
    faces = disc.faces
    if len(faces.piece) == 0:
        return _empty()
    mid = 0.5 * (faces.xy[:, 0] + faces.xy[:, 1])
    left = np.zeros(len(mid), dtype=bool)
    for k, c in enumerate(problem.cracks):
        sel = np.flatnonzero(disc.face_crack == k)
        if len(sel) == 0:
            continue
        pts = np.asarray(c.points, float)
        d = pts[1:] - pts[:-1]
        # nearest segment of the crack for each face midpoint
        rel = mid[sel, None, :] - pts[None, :-1, :]
        t = np.clip(np.einsum("msk,sk->ms", rel, d) / np.einsum("sk,sk->s", d, d), 0, 1)
        dist = np.linalg.norm(rel - t[..., None] * d[None], axis=2)
        seg = np.argmin(dist, axis=1)
        left_normal = np.stack([-d[seg, 1], d[seg, 0]], axis=1)
        left[sel] = np.einsum("mk,mk->m", faces.normal[sel], left_normal) > 0
    sampled = faces.subset(left)
    # the opposite face is 2 gap away: look 3 gap away, inside the piece behind it
    return _pair(disc, sampled, 3.0 * CRACK_GAP * problem.h, disc.face_crack[left])


def body_contact_points(problem: Problem, disc: Discretization) -> ContactPoints:
    """Pairs between touching bodies, sampled from both bodies' boundary edges (half weight
    each), oriented from the lower-numbered body."""
    if len(problem.bodies) < 2:
        return _empty()
    parts, touching = body_edges(problem, disc)
    e = parts.subset(touching)
    pts = _pair(disc, e, TOUCH_OFFSET * problem.h, np.full(len(e.piece), -1))
    body = disc.pieces.body
    pts = _subset(pts, body[pts.piece_b] != body[pts.piece_a])
    up = body[pts.piece_a] > body[pts.piece_b]     # sampled on the higher body: turned round
    up2 = up[:, None]
    return replace(pts, piece_a=np.where(up, pts.piece_b, pts.piece_a),
                   piece_b=np.where(up, pts.piece_a, pts.piece_b),
                   phi_a=np.where(up2, pts.phi_b, pts.phi_a),
                   phi_b=np.where(up2, pts.phi_a, pts.phi_b),
                   normal=np.where(up2, -pts.normal, pts.normal), weight=0.5 * pts.weight)


def body_edges(problem: Problem, disc: Discretization) -> tuple[Edges, np.ndarray]:
    """The pieces' body-boundary edges, cut at the ends of the contacts with other bodies
    (pmm.fem.edges.split_where_touched), and which parts lie on another body's boundary.

    The one sampling of body boundaries: the static stage pairs the Gauss points of the
    touching parts (their weights add up to the length in contact, not to whole Gauss halves
    of edges that reach past a block's corner), the dynamic stage's search (pmm.contact.search)
    samples every part at its Gauss points, so at the start it has the static points
    themselves with their weights, and a static equilibrium starts in balance."""
    edges = cut_edges(disc.pieces)
    tol = 1e-9 * problem.h
    segs = _body_boundary_segments(problem)
    on_boundary = edges.subset(on_segments(edges, disc.pieces.body, segs, tol))
    if len(problem.bodies) < 2:
        return on_boundary, np.zeros(len(on_boundary.piece), dtype=bool)
    return split_where_touched(on_boundary, disc.pieces.body, segs, tol)


def _body_boundary_segments(problem: Problem) -> np.ndarray:
    rows = []
    for k, b in enumerate(problem.bodies):
        for r, ring in enumerate([b.exterior, *b.interiors]):
            p = np.asarray(ring.coords)
            rows.append(np.column_stack([np.full(len(p) - 1, k), np.full(len(p) - 1, r),
                                         p[:-1], p[1:]]))
    return np.concatenate(rows)


def _subset(p: ContactPoints, mask: np.ndarray) -> ContactPoints:
    return ContactPoints(p.xy[mask], p.piece_a[mask], p.piece_b[mask], p.phi_a[mask],
                         p.phi_b[mask], p.normal[mask], p.weight[mask], p.crack[mask])


def _empty() -> ContactPoints:
    z = np.zeros(0)
    return ContactPoints(np.zeros((0, 2)), z.astype(np.int64), z.astype(np.int64),
                         np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 2)), z,
                         z.astype(np.int64))


def concat(parts: list[ContactPoints]) -> ContactPoints:
    return ContactPoints(*[np.concatenate([getattr(p, f) for p in parts])
                           for f in ("xy", "piece_a", "piece_b", "phi_a", "phi_b", "normal",
                                     "weight", "crack")])
