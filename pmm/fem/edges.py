"""Boundary edges of pieces: which lie on a selected body boundary, which on a crack face.

Only cut pieces have edges on a boundary or a crack (whole triangles touch neither). An edge is
taken when both its ends lie within a tolerance of the target; on a selected part of a boundary
it is clipped to that part. Each keeps its piece and the piece's outward unit normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.pieces import CRACK_GAP, Pieces


@dataclass(frozen=True)
class Edges:
    """Straight edges on the boundary of pieces (the piece on the left of a -> b)."""

    piece: np.ndarray     # (m,)
    xy: np.ndarray        # (m, 2, 2)

    @property
    def length(self) -> np.ndarray:
        return np.linalg.norm(self.xy[:, 1] - self.xy[:, 0], axis=1)

    @property
    def normal(self) -> np.ndarray:
        """Outward unit normals (m, 2)."""
        d = self.xy[:, 1] - self.xy[:, 0]
        return np.stack([d[:, 1], -d[:, 0]], -1) / self.length[:, None]

    def subset(self, mask: np.ndarray) -> "Edges":
        return Edges(self.piece[mask], self.xy[mask])

    @staticmethod
    def concat(parts: list["Edges"]) -> "Edges":
        if not parts:
            return Edges(np.zeros(0, np.int64), np.zeros((0, 2, 2)))
        return Edges(np.concatenate([p.piece for p in parts]), np.concatenate([p.xy for p in parts]))


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points p (n, 2) to segments a-b (n, 2) or (2,)."""
    d = b - a
    L2 = np.maximum(np.sum(d * d, axis=-1), np.finfo(float).tiny)
    t = np.clip(np.sum((p - a) * d, axis=-1) / L2, 0.0, 1.0)
    q = a + t[..., None] * d
    return np.linalg.norm(p - q, axis=-1)


def cut_edges(pieces: Pieces) -> Edges:
    """All ring edges of cut pieces, zero-length ones dropped."""
    piece, xy = pieces.edges(only_cut=True)
    e = Edges(piece, xy)
    return e.subset(e.length > 0)


def on_segments(edges: Edges, body: np.ndarray, segments: np.ndarray, tol: float) -> np.ndarray:
    """Mask of edges lying on any of the (k, 6) segments [body, ring, x0, y0, x1, y1] of their body."""
    mask = np.zeros(len(edges.piece), dtype=bool)
    eb = body[edges.piece]
    for s in segments:
        a, b = s[2:4], s[4:6]
        near = ((point_segment_distance(edges.xy[:, 0], a, b) < tol)
                & (point_segment_distance(edges.xy[:, 1], a, b) < tol))
        mask |= near & (eb == int(s[0]))
    return mask


def clip_to_segments(edges: Edges, body: np.ndarray, segments: np.ndarray, tol: float) -> Edges:
    """The parts of the edges that lie on the (k, 6) segments [body, ring, x0, y0, x1, y1].

    An edge on a segment's line (both ends within ``tol`` of it) is clipped to the segment, so
    a load or support acts on exactly the selected part of a boundary, wherever the grid cuts
    it and however short the part is. Clipped edges keep their orientation and piece, in piece
    order (stable); an edge overlapping several segments gives one part per segment. The
    (edge, segment) pairs to test are those within ``tol`` of each other (a tree query), so a
    boundary of many segments costs no more than a short one per edge."""
    import shapely

    segments = np.asarray(segments, float).reshape(-1, 6)
    p_all, q_all = segments[:, 2:4], segments[:, 4:6]
    seg_len = np.hypot(*(q_all - p_all).T)
    real = np.flatnonzero(seg_len > 0.0)
    if len(edges.piece) == 0 or len(real) == 0:
        return Edges(np.zeros(0, np.int64), np.zeros((0, 2, 2)))
    tree = shapely.STRtree(shapely.linestrings(np.stack([p_all[real], q_all[real]], axis=1)))
    e, j = tree.query(shapely.linestrings(edges.xy), predicate="dwithin", distance=2.0 * tol)
    j = real[j]
    o = np.lexsort((j, e))                     # by edge, then by segment: the edges' order
    e, j = e[o], j[o]
    p, length = p_all[j], seg_len[j]
    u = (q_all[j] - p) / length[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    a, b = edges.xy[e, 0], edges.xy[e, 1]
    dot = lambda x, y: np.einsum("mk,mk->m", x, y)  # noqa: E731
    on_line = ((body[edges.piece[e]] == segments[j, 0].astype(np.int64))
               & (np.abs(dot(a - p, n)) <= tol) & (np.abs(dot(b - p, n)) <= tol))
    ta, tb = dot(a - p, u), dot(b - p, u)
    lo = np.maximum(np.minimum(ta, tb), 0.0)
    hi = np.minimum(np.maximum(ta, tb), length)
    keep = on_line & (hi - lo > tol)
    span = np.where(keep, tb - ta, 1.0)
    s_lo, s_hi = (lo - ta) / span, (hi - ta) / span   # in the edge's own parameter
    s0 = np.minimum(s_lo, s_hi)[:, None]
    s1 = np.maximum(s_lo, s_hi)[:, None]
    x0 = np.where(s0 <= 0.0, a, a + s0 * (b - a))     # unclipped ends stay exact
    x1 = np.where(s1 >= 1.0, b, a + s1 * (b - a))
    k = np.flatnonzero(keep)
    return Edges(edges.piece[e[k]], np.stack([x0[k], x1[k]], axis=1))


#: face edges whose middle is closer than this (relative to h) to a crack's end are left out
END_ZONE = 1e-6


def crack_faces(edges: Edges, cracks: list[np.ndarray], h: float) -> tuple[Edges, np.ndarray]:
    """The edges that are crack faces (both ends within reach of the crack's polyline), and
    the index of the crack each lies on (the first, where several qualify). Only the (edge,
    segment) pairs within reach of each other are measured (a tree query): a jointed mass of
    many cracks costs about as much as their faces."""
    import shapely

    reach = 2.0 * CRACK_GAP * h
    best = np.full(len(edges.piece), -1)
    if len(edges.piece) and cracks:
        a = np.concatenate([np.asarray(pts, float)[:-1] for pts in cracks])
        b = np.concatenate([np.asarray(pts, float)[1:] for pts in cracks])
        crack = np.repeat(np.arange(len(cracks)), [len(pts) - 1 for pts in cracks])
        tree = shapely.STRtree(shapely.linestrings(np.stack([a, b], axis=1)))
        e, g = tree.query(shapely.linestrings(edges.xy), predicate="dwithin", distance=reach)
        d0 = point_segment_distance(edges.xy[e, 0], a[g], b[g])
        d1 = point_segment_distance(edges.xy[e, 1], a[g], b[g])
        key = e * len(cracks) + crack[g]            # (edge, crack): nearest segment per end
        keys, inverse = np.unique(key, return_inverse=True)
        m0 = np.full(len(keys), np.inf)
        m1 = np.full(len(keys), np.inf)
        np.minimum.at(m0, inverse, d0)
        np.minimum.at(m1, inverse, d1)
        ok = keys[(m0 < reach) & (m1 < reach)]      # sorted: by edge, then by crack
        edge_of, first = np.unique(ok // len(cracks), return_index=True)
        best[edge_of] = ok[first] % len(cracks)
        best[_at_an_end(edges, best, cracks, END_ZONE * h)] = -1
    on = best >= 0
    return edges.subset(on), best[on]


def _at_an_end(edges: Edges, crack_of: np.ndarray, cracks: list[np.ndarray],
               zone: float) -> np.ndarray:
    """(e,) bool: edges whose middle lies within ``zone`` of an end of their crack: the strip's
    cap and the slivers of face where the strip meets the triangles round a tip on a node
    (pmm.geometry.tipnodes), some 1e-8 h long. They carry no load worth the name, and a
    contact point there would pair the pieces on either side of the tip."""
    out = np.zeros(len(crack_of), dtype=bool)
    sel = np.flatnonzero(crack_of >= 0)
    if not len(sel):
        return out
    mid = 0.5 * (edges.xy[sel, 0] + edges.xy[sel, 1])
    k = crack_of[sel]
    for end in (0, -1):
        p = np.array([np.asarray(c, float)[end] for c in cracks])
        d = mid - p[k]
        out[sel] |= np.einsum("ij,ij->i", d, d) < zone * zone
    return out


def split_where_touched(edges: Edges, body: np.ndarray, segments: np.ndarray,
                        tol: float) -> tuple[Edges, np.ndarray]:
    """The edges cut where another body's (k, 6) segments [body, ring, x0, y0, x1, y1] begin
    and end on them, and which parts lie on such a segment (touching, (p,) bool).

    A body's edge that reaches past the end of a contact (a long edge under a block's corner)
    becomes its part on the other body's boundary and its parts off it; each part keeps the
    edge's piece and orientation, the parts of an edge follow each other along it (edges in
    their order) and add up to it; an edge no other body touches stays whole (however short).
    Contact ends within ``tol`` of the edge's ends are snapped to them, and the edge's own
    ends stay exact. The
    (edge, segment) pairs to test come from a tree query, as in ``clip_to_segments``."""
    import shapely

    segments = np.asarray(segments, float).reshape(-1, 6)
    n = len(edges.piece)
    p_all, q_all = segments[:, 2:4], segments[:, 4:6]
    seg_len = np.hypot(*(q_all - p_all).T)
    real = np.flatnonzero(seg_len > 0.0)
    if n == 0 or len(real) == 0:
        return edges, np.zeros(n, dtype=bool)
    tree = shapely.STRtree(shapely.linestrings(np.stack([p_all[real], q_all[real]], axis=1)))
    e, j = tree.query(shapely.linestrings(edges.xy), predicate="dwithin", distance=2.0 * tol)
    j = real[j]
    p, length = p_all[j], seg_len[j]
    u = (q_all[j] - p) / length[:, None]
    nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
    a, b = edges.xy[e, 0], edges.xy[e, 1]
    dot = lambda x, y: np.einsum("mk,mk->m", x, y)  # noqa: E731
    on_line = ((body[edges.piece[e]] != segments[j, 0].astype(np.int64))
               & (np.abs(dot(a - p, nrm)) <= tol) & (np.abs(dot(b - p, nrm)) <= tol))
    ta, tb = dot(a - p, u), dot(b - p, u)
    lo = np.maximum(np.minimum(ta, tb), 0.0)
    hi = np.minimum(np.maximum(ta, tb), length)
    keep = on_line & (hi - lo > tol)
    e, ta, tb, lo, hi = e[keep], ta[keep], tb[keep], lo[keep], hi[keep]
    span = tb - ta
    s_lo, s_hi = (lo - ta) / span, (hi - ta) / span      # in the edge's own parameter
    L = edges.length
    def snap(s: np.ndarray) -> np.ndarray:
        return np.where(s * L[e] <= tol, 0.0, np.where((1.0 - s) * L[e] <= tol, 1.0, s))

    c0, c1 = snap(np.minimum(s_lo, s_hi)), snap(np.maximum(s_lo, s_hi))
    # the cuts of every edge in order along it: its ends and the contacts' ends on it
    # (a contact's cut within tol of the one before it is dropped, never an edge's own end)
    be = np.concatenate([np.arange(n), np.arange(n), e, e])
    bs = np.concatenate([np.zeros(n), np.ones(n), c0, c1])
    own = np.arange(len(be)) < 2 * n
    o = np.lexsort((~own, bs, be))
    be, bs, own = be[o], bs[o], own[o]
    dup = np.zeros(len(be), dtype=bool)
    dup[1:] = (be[1:] == be[:-1]) & ((bs[1:] - bs[:-1]) * L[be[1:]] <= tol) & ~own[1:]
    be, bs = be[~dup], bs[~dup]
    k = np.flatnonzero(be[1:] == be[:-1])               # a part from cut k to cut k + 1
    pe, s0, s1 = be[k], bs[k], bs[k + 1]
    A, B = edges.xy[pe, 0], edges.xy[pe, 1]
    x0 = np.where((s0 <= 0.0)[:, None], A, A + s0[:, None] * (B - A))
    x1 = np.where((s1 >= 1.0)[:, None], B, A + s1[:, None] * (B - A))
    # a part touches when its middle lies in a contact's span on its edge
    start = np.searchsorted(pe, np.arange(n))
    count = np.bincount(pe, minlength=n)
    rep = count[e]
    first = np.repeat(start[e], rep)
    offset = np.arange(int(rep.sum())) - np.repeat(np.cumsum(rep) - rep, rep)
    part = first + offset
    mid = 0.5 * (s0[part] + s1[part])
    inside = (mid >= np.repeat(c0, rep)) & (mid <= np.repeat(c1, rep))
    touching = np.zeros(len(pe), dtype=bool)
    touching[part[inside]] = True
    return Edges(edges.piece[pe], np.stack([x0, x1], axis=1)), touching
