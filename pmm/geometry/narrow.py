"""Features of a body narrower than the mesh can resolve: needles, slits, thin walls and necks.

Pure geometry (shapely and numpy). A feature is narrow where a vertex of a ring lies closer
than ``width`` to an edge of the same body that the boundary reaches from it only the long way
round (along the ring, more than ``ARC_FACTOR * width`` away: a needle's two sides, a slit's two
walls), or to an edge of another ring of the body without touching it (a wall between a hole
and the boundary). A short edge or a blunt corner is not narrow: its vertices are close along
the ring too. Such features cut the math triangles into pieces of round-off size, which the
manifold method drops or leaves unattached, so the scene is refused instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

#: a vertex-edge pair closer than width is narrow when the ring runs at least this many widths
#: between them
ARC_FACTOR = 10.0


@dataclass(frozen=True)
class NarrowFeature:
    """The narrowest place found: a vertex, its distance to the facing edge, and the rings."""

    point: tuple[float, float]
    width: float
    ring: int          # ring of the vertex (0 = boundary, k = hole k)
    other_ring: int    # ring of the facing edge


def _ring_arrays(rings: list[np.ndarray]):
    """Vertices (n, 2), ring id, position in the ring, each ring's start, length and cumulative
    arc length at each vertex."""
    pts = np.concatenate(rings)
    ring = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
    start = np.concatenate([[0], np.cumsum([len(r) for r in rings])])
    pos = np.arange(len(pts)) - start[ring]
    nxt = np.where(pos + 1 == np.diff(start)[ring], start[ring], np.arange(len(pts)) + 1)
    seg = np.linalg.norm(pts[nxt] - pts, axis=1)
    arc = np.zeros(len(pts))
    for k in range(len(rings)):                     # a few rings per body
        a, b = start[k], start[k + 1]
        arc[a:b] = np.concatenate([[0.0], np.cumsum(seg[a:b - 1])])
    perimeter = np.bincount(ring, weights=seg, minlength=len(rings))
    return pts, ring, nxt, seg, arc, perimeter


def narrowest_feature(rings: list, width: float) -> NarrowFeature | None:
    """The narrowest feature thinner than ``width`` of a body with these rings (outer first,
    each an (n, 2) array without the closing point), or None."""
    rings = [np.asarray(r, dtype=float).reshape(-1, 2) for r in rings]
    pts, ring, nxt, seg, arc, perimeter = _ring_arrays(rings)
    edges = shapely.linestrings(np.stack([pts, pts[nxt]], axis=1))
    tree = shapely.STRtree(edges)
    v, e = tree.query(shapely.points(pts), predicate="dwithin", distance=width)
    keep = (v != e) & (v != nxt[e])                  # not the edge's own ends
    v, e = v[keep], e[keep]
    if len(v) == 0:
        return None
    a, b = pts[e], pts[nxt[e]]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", pts[v] - a, d) / np.maximum(seg[e] ** 2, 1e-300), 0, 1)
    dist = np.linalg.norm(pts[v] - (a + t[:, None] * d), axis=1)
    same = ring[v] == ring[e]
    along = np.abs(arc[e] + t * seg[e] - arc[v])
    along = np.minimum(along, perimeter[ring[v]] - along)
    narrow = np.where(same, along > ARC_FACTOR * width, dist > 0.0) & (dist < width)
    if not np.any(narrow):
        return None
    k = np.flatnonzero(narrow)[np.argmin(dist[narrow])]
    return NarrowFeature((float(pts[v[k], 0]), float(pts[v[k], 1])), float(dist[k]),
                         int(ring[v[k]]), int(ring[e[k]]))

