"""Pieces (manifold elements): the parts of math triangles that lie in a body, cut by cracks.

Triangles far from every boundary and crack are classified in bulk (a point-in-polygon test of
their centroids) and stay whole; shapely cuts only the triangles that a body boundary or a crack
touches. A crack is cut out as a strip of half-width ``crack_gap`` (a tiny fraction of h), so a
triangle the crack crosses falls into two polygons while a triangle that holds a tip stays one
piece with a notch: exactly the manifold method's rule that the jump stops at the tip triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .grid import Grid

#: half-width of the strip cut out along a crack, relative to h
CRACK_GAP = 1e-8
#: distance, relative to h, within which a line counts as touching a triangle
TOUCH_TOL = 1e-10
#: pieces smaller than this fraction of a triangle are round-off and dropped
MIN_PIECE = 1e-13


@dataclass(frozen=True)
class Pieces:
    """All pieces, ordered by triangle id. Rings are counter-clockwise, holes clockwise."""

    tri: np.ndarray            # (n,) grid triangle id
    body: np.ndarray           # (n,) body index
    area: np.ndarray           # (n,)
    centroid: np.ndarray       # (n, 2)
    cut: np.ndarray            # (n,) bool: shapely cut it (else it is the whole triangle)
    ring_xy: np.ndarray        # (m, 2) vertices of every ring of every piece
    ring_start: np.ndarray     # (r + 1,) ring k is ring_xy[ring_start[k]:ring_start[k+1]]
    ring_piece: np.ndarray     # (r,) piece of each ring
    ring_outer: np.ndarray     # (r,) bool: the piece's outer ring
    geoms: np.ndarray          # (n,) shapely polygons of cut pieces, None for whole triangles

    def __len__(self) -> int:
        return len(self.tri)

    def outer_rings(self) -> tuple[np.ndarray, np.ndarray]:
        """(points, offsets) of the outer ring of each piece, in piece order."""
        k = np.flatnonzero(self.ring_outer)
        k = k[np.argsort(self.ring_piece[k], kind="stable")]
        starts, ends = self.ring_start[k], self.ring_start[k + 1]
        counts = ends - starts
        offsets = np.concatenate([[0], np.cumsum(counts)])
        idx = np.repeat(starts - offsets[:-1], counts) + np.arange(offsets[-1])
        return self.ring_xy[idx], offsets

    def edges(self, only_cut: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Every ring edge as (piece (e,), xy (e, 2, 2)); the piece lies to the left of each."""
        rings = np.arange(len(self.ring_piece))
        if only_cut:
            rings = rings[self.cut[self.ring_piece]]
        starts, ends = self.ring_start[rings], self.ring_start[rings + 1]
        counts = ends - starts
        first = np.repeat(starts, counts)
        pos = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        a = first + pos
        b = first + (pos + 1) % np.repeat(counts, counts)
        xy = np.stack([self.ring_xy[a], self.ring_xy[b]], axis=1)
        return np.repeat(self.ring_piece[rings], counts), xy


def _segments(lines: list[np.ndarray]) -> np.ndarray:
    """All straight segments (n, 2, 2) of a list of polylines/rings given as point arrays."""
    segs = [np.stack([p[:-1], p[1:]], axis=1) for p in lines if len(p) > 1]
    return np.concatenate(segs) if segs else np.zeros((0, 2, 2))


def triangles_near(grid: Grid, segments: np.ndarray) -> np.ndarray:
    """Ids of grid triangles within about one h of any segment (a superset of those touched)."""
    if len(segments) == 0:
        return np.zeros(0, dtype=np.int64)
    length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    n = np.maximum(1, np.ceil(length / (0.25 * grid.h)).astype(np.int64))
    seg = np.repeat(np.arange(len(segments)), n)
    t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 0.5) / np.repeat(n, n)
    p = segments[seg, 0] + t[:, None] * (segments[seg, 1] - segments[seg, 0])
    j = np.floor((p[:, 1] - grid.origin[1]) / grid.dy).astype(np.int64)
    i = np.floor((p[:, 0] - grid.origin[0]) / grid.h).astype(np.int64)
    di, dj = np.meshgrid(np.arange(-2, 3), np.arange(-1, 2))
    ii = (i[:, None] + di.ravel()[None, :] - grid.i0).ravel()
    jj = (j[:, None] + dj.ravel()[None, :] - grid.j0).ravel()
    ok = (ii >= 0) & (ii < grid.nx - 1) & (jj >= 0) & (jj < grid.ny - 1)
    cells = np.unique(jj[ok] * (grid.nx - 1) + ii[ok])
    return np.concatenate([2 * cells, 2 * cells + 1])


def _orient_rings(xy: np.ndarray, start: np.ndarray, outer: np.ndarray) -> np.ndarray:
    """Reverse the rings whose orientation is wrong: outer counter-clockwise, holes clockwise."""
    counts = np.diff(start)
    ring = np.repeat(np.arange(len(counts)), counts)
    nxt = np.arange(len(xy)) + 1
    last = start[1:] - 1
    nxt[last] = start[:-1]
    cross = xy[:, 0] * xy[nxt, 1] - xy[nxt, 0] * xy[:, 1]
    signed = np.bincount(ring, weights=cross, minlength=len(counts))
    flip = (signed > 0) != outer
    pos = np.arange(len(xy)) - start[ring]
    newpos = np.where(flip[ring], counts[ring] - 1 - pos, pos)
    out = np.empty_like(xy)
    out[start[ring] + newpos] = xy
    return out


def _body_lines(bodies: list[shapely.Polygon]) -> list[np.ndarray]:
    lines = []
    for b in bodies:
        lines.append(np.asarray(b.exterior.coords))
        lines.extend(np.asarray(r.coords) for r in b.interiors)
    return lines


def touched_triangles(grid: Grid, lines: list[np.ndarray]) -> np.ndarray:
    """Ids (sorted) of the triangles that polylines touch.

    Within a round-off distance, not exact intersection: a boundary or crack that lies on a grid
    line must still cut (and so load and support) the triangles on both sides of it.
    """
    if not lines:
        return np.zeros(0, dtype=np.int64)
    near = triangles_near(grid, _segments(lines))
    geom = shapely.multilinestrings([shapely.linestrings(p) for p in lines])
    shapely.prepare(geom)
    return near[shapely.dwithin(geom, shapely.polygons(grid.triangle_xy(near)),
                                TOUCH_TOL * grid.h)]


def cut_triangles(grid: Grid, tris: np.ndarray, bodies: list[shapely.Polygon],
                  cracks: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pieces (polygons, triangle ids, body ids) of the given triangles: each triangle
    intersected with each body, with the cracks' strips cut out."""
    polys = shapely.polygons(grid.triangle_xy(tris))
    gap = None
    if len(cracks):
        gap = shapely.buffer(shapely.multilinestrings([shapely.linestrings(c) for c in cracks]),
                             CRACK_GAP * grid.h, quad_segs=2)
        shapely.prepare(gap)
    geoms, tri, body = [], [], []
    for k, b in enumerate(bodies):
        hit = shapely.intersects(b, polys)
        region = shapely.intersection(polys[hit], b)
        tri_k = tris[hit]
        if gap is not None:
            near_crack = shapely.intersects(gap, region)
            region[near_crack] = shapely.difference(region[near_crack], gap)
        parts, idx = shapely.get_parts(region, return_index=True)
        keep = ((shapely.get_type_id(parts) == 3)
                & (shapely.area(parts) > MIN_PIECE * grid.triangle_area))
        geoms.append(parts[keep])
        tri.append(tri_k[idx[keep]])
        body.append(np.full(keep.sum(), k))
    if not geoms:
        return np.zeros(0, dtype=object), np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(geoms), np.concatenate(tri).astype(np.int64), np.concatenate(body)


def build_pieces(grid: Grid, bodies: list[shapely.Polygon],
                 cracks: list[np.ndarray]) -> Pieces:
    """Cut the grid by the bodies and cracks into pieces."""
    touched = np.unique(touched_triangles(grid, _body_lines(bodies) + list(cracks)))
    # whole triangles: untouched, centroid inside a body
    whole_tri, whole_body = [], []
    for k, b in enumerate(bodies):
        cand = _triangles_in_box(grid, b.bounds)
        cand = cand[~np.isin(cand, touched)]
        c = grid.triangle_xy(cand).mean(axis=1)
        shapely.prepare(b)
        inside = cand[shapely.contains_xy(b, c[:, 0], c[:, 1])]
        whole_tri.append(inside)
        whole_body.append(np.full(len(inside), k))
    cut_geoms, cut_tri, cut_body = cut_triangles(grid, touched, bodies, cracks)
    return _assemble(grid, np.concatenate(whole_tri), np.concatenate(whole_body),
                     cut_tri, cut_body, cut_geoms)


def recut(grid: Grid, pieces: Pieces, bodies: list[shapely.Polygon], cracks: list[np.ndarray],
          new_segments: list[np.ndarray]) -> tuple[Pieces, np.ndarray, np.ndarray]:
    """Pieces after cracks grew by ``new_segments``: only the triangles they touch are cut again.

    Returns the new pieces, the re-cut triangle ids, and for each new piece the index of the
    same piece before (-1 for the re-cut ones).
    """
    affected = np.unique(touched_triangles(grid, list(new_segments)))
    keep = ~np.isin(pieces.tri, affected)
    cut_geoms, cut_tri, cut_body = cut_triangles(grid, affected, bodies, cracks)
    old_whole = np.flatnonzero(keep & ~pieces.cut)
    old_cut = np.flatnonzero(keep & pieces.cut)
    new = _assemble(grid, pieces.tri[old_whole], pieces.body[old_whole],
                    np.concatenate([pieces.tri[old_cut], cut_tri]),
                    np.concatenate([pieces.body[old_cut], cut_body]),
                    np.concatenate([pieces.geoms[old_cut], cut_geoms]))
    # _assemble orders by triangle id, stably: whole, then kept cut, then new cut pieces
    source = np.concatenate([old_whole, old_cut, np.full(len(cut_tri), -1)])
    order = np.argsort(np.concatenate([pieces.tri[old_whole], pieces.tri[old_cut], cut_tri]),
                       kind="stable")
    return new, affected, source[order]


def _triangles_in_box(grid: Grid, box: tuple[float, float, float, float]) -> np.ndarray:
    """Ids of the triangles of the cells that overlap a box."""
    xmin, ymin, xmax, ymax = box
    j_lo = max(int(np.floor((ymin - grid.origin[1]) / grid.dy)) - grid.j0 - 1, 0)
    j_hi = min(int(np.ceil((ymax - grid.origin[1]) / grid.dy)) - grid.j0 + 1, grid.ny - 1)
    i_lo = max(int(np.floor((xmin - grid.origin[0]) / grid.h)) - grid.i0 - 2, 0)
    i_hi = min(int(np.ceil((xmax - grid.origin[0]) / grid.h)) - grid.i0 + 2, grid.nx - 1)
    jj, ii = np.meshgrid(np.arange(j_lo, j_hi), np.arange(i_lo, i_hi), indexing="ij")
    cells = (jj * (grid.nx - 1) + ii).ravel()
    return np.stack([2 * cells, 2 * cells + 1], axis=1).ravel()


def _assemble(grid: Grid, whole_tri, whole_body, cut_tri, cut_body, cut_geoms) -> Pieces:
    """Merge whole and cut pieces into one table sorted by triangle id."""
    nw, nc = len(whole_tri), len(cut_tri)
    tri = np.concatenate([whole_tri, cut_tri])
    order = np.argsort(tri, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))

    whole_xy = grid.triangle_xy(whole_tri)
    area = np.concatenate([np.full(nw, grid.triangle_area), shapely.area(cut_geoms)])
    cen = shapely.centroid(cut_geoms)
    centroid = np.concatenate([whole_xy.mean(axis=1),
                               np.stack([shapely.get_x(cen), shapely.get_y(cen)], -1).reshape(-1, 2)])

    # rings of cut pieces: exterior then holes, closing point dropped
    rings, ring_of = shapely.get_rings(cut_geoms, return_index=True)
    coords, cidx = shapely.get_coordinates(rings, return_index=True)
    n_per = np.bincount(cidx, minlength=len(rings))
    last = np.cumsum(n_per) - 1
    keep = np.ones(len(coords), dtype=bool)
    keep[last] = False
    coords, cidx = coords[keep], cidx[keep]
    cut_start = np.concatenate([[0], np.cumsum(n_per - 1)])
    is_outer = np.ones(len(rings), dtype=bool)
    if len(rings):
        is_outer[1:] = ring_of[1:] != ring_of[:-1]
    coords = _orient_rings(coords, cut_start, is_outer)

    ring_xy = np.concatenate([whole_xy.reshape(-1, 2), coords])
    ring_start = np.concatenate([np.arange(nw) * 3, 3 * nw + cut_start])
    ring_piece = rank[np.concatenate([np.arange(nw), nw + ring_of])]
    ring_outer = np.concatenate([np.ones(nw, dtype=bool), is_outer])

    geoms = np.empty(nw + nc, dtype=object)
    geoms[nw:] = cut_geoms
    return Pieces(
        tri=tri[order], body=np.concatenate([whole_body, cut_body])[order].astype(np.int64),
        area=area[order], centroid=centroid[order],
        cut=np.concatenate([np.zeros(nw, bool), np.ones(nc, bool)])[order],
        ring_xy=ring_xy, ring_start=ring_start, ring_piece=ring_piece, ring_outer=ring_outer,
        geoms=geoms[order])
