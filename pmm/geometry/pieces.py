"""Pieces (manifold elements): the parts of math triangles that lie in a body, cut by cracks.

Triangles far from every boundary and crack are classified in bulk (a point-in-polygon test of
their centroids) and stay whole; shapely cuts only the triangles that a body boundary or a crack
touches. A crack is cut out as a strip of half-width ``crack_gap`` (a tiny fraction of h), so a
triangle the crack crosses falls into two polygons. A tip sits on a node (the nearest one is
moved onto it, pmm.geometry.tipnodes), so the crack ends at a vertex: the jump reaches the tip.
The triangles round a moved node have their own shape and are always cut.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely

from .grid import Grid
from .tipnodes import changed_triangles, with_tip_nodes

#: half-width of the strip cut out along a crack, relative to h
CRACK_GAP = 1e-8
#: distance, relative to h, within which a line counts as touching a triangle
TOUCH_TOL = 1e-10
#: distance, relative to h, within which a crack touches a triangle: its strip reaches that far,
#: so a triangle the crack misses by less than the gap (a grid row 1e-9 h below it) is cut too
CRACK_TOUCH = CRACK_GAP + TOUCH_TOL
#: pieces smaller than this fraction of a triangle are round-off and dropped
MIN_PIECE = 1e-13


@dataclass(frozen=True)
class Pieces:
    """All pieces, ordered by triangle id.

    Only cut pieces store rings (counter-clockwise outer ring, clockwise holes), in piece
    order; a whole piece is its triangle, whose vertices come from the grid. Each piece keeps
    its triangle's node ids so that nothing downstream needs to derive them again.
    """

    tri: np.ndarray            # (n,) grid triangle id
    body: np.ndarray           # (n,) body index
    area: np.ndarray           # (n,)
    centroid: np.ndarray       # (n, 2)
    cut: np.ndarray            # (n,) bool: shapely cut it (else it is the whole triangle)
    ring_xy: np.ndarray        # (m, 2) vertices of every ring of every cut piece
    ring_start: np.ndarray     # (r + 1,) ring k is ring_xy[ring_start[k]:ring_start[k+1]]
    ring_piece: np.ndarray     # (r,) piece of each ring, non-decreasing
    ring_outer: np.ndarray     # (r,) bool: the piece's outer ring
    geoms: np.ndarray          # (n,) shapely polygons of cut pieces, None for whole triangles
    nodes: np.ndarray          # (n, 3) node ids of each piece's triangle (counter-clockwise)
    grid: Grid                 # the grid the triangle ids refer to

    def __len__(self) -> int:
        return len(self.tri)

    def outer_rings(self) -> tuple[np.ndarray, np.ndarray]:
        """(points, offsets) of the outer ring of each piece, in piece order."""
        n = len(self.tri)
        counts = np.full(n, 3, dtype=np.int64)
        k = np.flatnonzero(self.ring_outer)
        cut_piece = self.ring_piece[k]
        counts[cut_piece] = self.ring_start[k + 1] - self.ring_start[k]
        offsets = np.concatenate([[0], np.cumsum(counts)])
        pts = np.empty((offsets[-1], 2))
        whole = np.flatnonzero(~self.cut)
        pos = (offsets[whole][:, None] + np.arange(3)).ravel()
        pts[pos] = self.grid.node_xy(self.nodes[whole]).reshape(-1, 2)
        if len(k):
            starts, c = self.ring_start[k], counts[cut_piece]
            src = np.repeat(starts, c) + _ramp(c)
            pts[np.repeat(offsets[cut_piece], c) + _ramp(c)] = self.ring_xy[src]
        return pts, offsets

    def edges(self, only_cut: bool = True,
              of: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Every ring edge as (piece (e,), xy (e, 2, 2)); the piece lies to the left of each.

        Cut pieces' edges come in piece order (ring by ring); with ``only_cut=False`` the
        whole triangles' edges follow. ``of`` (sorted piece ids) limits them to those pieces."""
        rings = None
        if of is not None:
            of = np.asarray(of, dtype=np.int64)
            r0 = np.searchsorted(self.ring_piece, of, side="left")
            r1 = np.searchsorted(self.ring_piece, of, side="right")
            rings = np.repeat(r0, r1 - r0) + _ramp(r1 - r0)
        starts = self.ring_start[:-1] if rings is None else self.ring_start[rings]
        counts = np.diff(self.ring_start) if rings is None else self.ring_start[rings + 1] - starts
        first = np.repeat(starts, counts)
        pos = _ramp(counts)
        a = first + pos
        b = first + (pos + 1) % np.repeat(counts, counts)
        piece = np.repeat(self.ring_piece if rings is None else self.ring_piece[rings], counts)
        xy = np.stack([self.ring_xy[a], self.ring_xy[b]], axis=1)
        if not only_cut:
            whole = np.flatnonzero(~self.cut) if of is None else of[~self.cut[of]]
            txy = self.grid.node_xy(self.nodes[whole])
            wxy = np.stack([txy, np.roll(txy, -1, axis=1)], axis=2).reshape(-1, 2, 2)
            piece = np.concatenate([piece, np.repeat(whole, 3)])
            xy = np.concatenate([xy, wxy])
        return piece, xy


def piece_range(pieces: Pieces, q0: int, q1: int) -> Pieces:
    """The pieces q0 .. q1 - 1 (a run of triangles), renumbered from 0, with their rings
    (views of the table where the ids need no change)."""
    r0, r1 = np.searchsorted(pieces.ring_piece, [q0, q1], side="left")
    v0, v1 = pieces.ring_start[r0], pieces.ring_start[r1]
    q = slice(q0, q1)
    return Pieces(tri=pieces.tri[q], body=pieces.body[q], area=pieces.area[q],
                  centroid=pieces.centroid[q], cut=pieces.cut[q], ring_xy=pieces.ring_xy[v0:v1],
                  ring_start=pieces.ring_start[r0:r1 + 1] - v0,
                  ring_piece=pieces.ring_piece[r0:r1] - q0, ring_outer=pieces.ring_outer[r0:r1],
                  geoms=pieces.geoms[q], nodes=pieces.nodes[q], grid=pieces.grid)


def piece_subset(pieces: Pieces, ids: np.ndarray) -> Pieces:
    """The pieces ``ids`` (ascending), renumbered from 0, with their rings."""
    ids = np.asarray(ids, dtype=np.int64)
    r0 = np.searchsorted(pieces.ring_piece, ids, side="left")
    r1 = np.searchsorted(pieces.ring_piece, ids, side="right")
    rings = np.repeat(r0, r1 - r0) + _ramp(r1 - r0)
    counts = pieces.ring_start[rings + 1] - pieces.ring_start[rings]
    return Pieces(tri=pieces.tri[ids], body=pieces.body[ids], area=pieces.area[ids],
                  centroid=pieces.centroid[ids], cut=pieces.cut[ids],
                  ring_xy=pieces.ring_xy[np.repeat(pieces.ring_start[rings], counts)
                                         + _ramp(counts)].reshape(-1, 2),
                  ring_start=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
                  ring_piece=np.repeat(np.arange(len(ids)), r1 - r0),
                  ring_outer=pieces.ring_outer[rings], geoms=pieces.geoms[ids],
                  nodes=pieces.nodes[ids], grid=pieces.grid)


def concat_pieces(tables: list[Pieces], grid: Grid) -> Pieces:
    """Piece tables one after the other (each renumbered after the ones before)."""
    n = np.cumsum([0] + [len(t) for t in tables])
    v = np.cumsum([0] + [len(t.ring_xy) for t in tables])
    geoms = np.empty(int(n[-1]), dtype=object)
    if len(tables):
        geoms[:] = list(np.concatenate([t.geoms for t in tables]))
    cat = (lambda key, shape: np.concatenate([getattr(t, key) for t in tables])
           if tables else np.zeros(shape))
    return Pieces(tri=cat("tri", 0).astype(np.int64), body=cat("body", 0).astype(np.int64),
                  area=cat("area", 0), centroid=cat("centroid", (0, 2)).reshape(-1, 2),
                  cut=cat("cut", 0).astype(bool), ring_xy=cat("ring_xy", (0, 2)).reshape(-1, 2),
                  ring_start=np.concatenate([[0]] + [t.ring_start[1:] + v[k]
                                                     for k, t in enumerate(tables)]).astype(np.int64),
                  ring_piece=np.concatenate([np.zeros(0, np.int64)] + [t.ring_piece + n[k] for k, t
                                                                       in enumerate(tables)]),
                  ring_outer=cat("ring_outer", 0).astype(bool), geoms=geoms,
                  nodes=cat("nodes", (0, 3)).astype(np.int64).reshape(-1, 3), grid=grid)


def _ramp(counts: np.ndarray) -> np.ndarray:
    """0..c-1 for each count c, concatenated."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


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
    # relative to each ring's first vertex: far from the origin (1e9 m) the products of
    # absolute coordinates would swamp the area (and so the orientation) in round-off
    rel = xy - xy[start[ring]]
    cross = rel[:, 0] * rel[nxt, 1] - rel[nxt, 0] * rel[:, 1]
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


def touched_triangles(grid: Grid, lines: list[np.ndarray], tol: float = TOUCH_TOL,
                      strips: tuple[int, int] | None = None) -> np.ndarray:
    """Ids (sorted) of the triangles that polylines touch (of the strips [s0, s1) only, when
    ``strips`` is given).

    Within a round-off distance, not exact intersection: a boundary or crack that lies on a grid
    line must still cut (and so load and support) the triangles on both sides of it.
    """
    if not lines:
        return np.zeros(0, dtype=np.int64)
    near = triangles_near(grid, _segments(lines))
    if strips is not None:
        near = near[_in_strips(grid, near, strips)]
    geom = shapely.multilinestrings([shapely.linestrings(p) for p in lines])
    shapely.prepare(geom)
    return near[shapely.dwithin(geom, shapely.polygons(grid.triangle_xy(near)), tol * grid.h)]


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


def crack_touched_triangles(grid: Grid, cracks: list[np.ndarray],
                            strips: tuple[int, int] | None = None) -> np.ndarray:
    """Ids (sorted) of the triangles that the cracks' strips touch (see CRACK_TOUCH)."""
    return np.unique(touched_triangles(grid, list(cracks), CRACK_TOUCH, strips))


def strip_of(grid: Grid, tris: np.ndarray) -> np.ndarray:
    """The strip (row of cells, relative to the grid's first row) of each triangle id."""
    return (np.asarray(tris) // 2) // (grid.nx - 1)


def _in_strips(grid: Grid, tris: np.ndarray, strips: tuple[int, int]) -> np.ndarray:
    s = strip_of(grid, tris)
    return (s >= strips[0]) & (s < strips[1])


def build_pieces(grid: Grid, bodies: list[shapely.Polygon], cracks: list[np.ndarray],
                 strips: tuple[int, int] | None = None) -> Pieces:
    """Cut the grid by the bodies and cracks into pieces; with ``strips`` (s0, s1), only the
    triangles of the strips s0 <= s < s1 (a rank's share of the grid): each triangle is cut on
    its own, so these pieces are exactly those of a whole build that lie in the strips, in the
    same order."""
    s0, s1 = (0, grid.ny - 1) if strips is None else (max(strips[0], 0),
                                                       min(strips[1], grid.ny - 1))
    s1 = max(s0, s1)
    touched = np.union1d(touched_triangles(grid, _body_lines(bodies), strips=(s0, s1)),
                         crack_touched_triangles(grid, cracks, strips=(s0, s1)))
    # the triangles around a moved node (a crack tip's) have their own shape: cut them
    moved = grid.moved_triangles
    touched = np.union1d(touched, moved[_in_strips(grid, moved, (s0, s1))])
    first = 2 * s0 * (grid.nx - 1)          # the strips' triangles are first .. first + n - 1
    is_touched = np.zeros(2 * (s1 - s0) * (grid.nx - 1), dtype=bool)
    is_touched[touched - first] = True
    # whole triangles: untouched, centroid inside a body
    whole_tri, whole_body, whole_nodes, whole_cen = [], [], [], []
    for k, b in enumerate(bodies):
        cand = _triangles_in_box(grid, b.bounds, (s0, s1))
        cand = cand[~is_touched[cand - first]]
        nodes = grid.triangle_nodes(cand)
        c = grid.node_xy(nodes).mean(axis=1)
        shapely.prepare(b)
        inside = shapely.contains_xy(b, c[:, 0], c[:, 1])
        whole_tri.append(cand[inside])
        whole_body.append(np.full(int(inside.sum()), k))
        whole_nodes.append(nodes[inside])
        whole_cen.append(c[inside])
    cut_geoms, cut_tri, cut_body = cut_triangles(grid, touched, bodies, cracks)
    return _assemble(grid, np.concatenate(whole_tri), np.concatenate(whole_body),
                     np.concatenate(whole_nodes), np.concatenate(whole_cen),
                     cut_tri, cut_body, cut_geoms)


@dataclass(frozen=True)
class Splice:
    """How a re-cut changed the piece table: the pieces of triangle ``tris[k]`` were
    old[lo[k]:hi[k]] and are new[start[k]:start[k] + count[k]]; all other pieces are carried
    over in order, shifted."""

    tris: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray
    start: np.ndarray
    n_old: int
    n_new: int

    def shift(self, old: np.ndarray) -> np.ndarray:
        """New ids of carried-over old piece ids."""
        delta = np.concatenate([[0], np.cumsum(self.count - (self.hi - self.lo))])
        return old + delta[np.searchsorted(self.hi, old, side="right")]

    def removed(self) -> np.ndarray:
        """Old ids of the pieces of the re-cut triangles."""
        return np.concatenate([np.arange(a, b) for a, b in zip(self.lo, self.hi)]
                              + [np.zeros(0, np.int64)])

    def added(self) -> np.ndarray:
        """New ids of the pieces of the re-cut triangles."""
        return np.concatenate([np.arange(a, a + c) for a, c in zip(self.start, self.count)]
                              + [np.zeros(0, np.int64)])

    def apply(self, old: np.ndarray, new: np.ndarray, in_place: bool = False) -> np.ndarray:
        """The new table of a per-piece array: ``old`` with each re-cut triangle's rows
        replaced by its block of ``new`` (rows of the new pieces, in order).

        ``in_place``: ``old`` is not used again, so the new table is written into the array it
        is a view of when that has room (``with_room``): the longest carried run stays where
        it is, the others move by the net count inserted before them, no fresh memory; else
        it is made in a new array with room (for the next events)."""
        if in_place:
            return _spliced_in_place(old, self, new)
        parts, prev, off = [], 0, 0
        for a, b, c in zip(self.lo, self.hi, self.count):
            parts.append(old[prev:a])
            parts.append(new[off:off + c])
            prev, off = b, off + c
        parts.append(old[prev:])
        return np.concatenate(parts)

    def old_ranges(self, tris: np.ndarray, new_lo: np.ndarray,
                   new_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The old piece ranges of the triangles ``tris`` (sorted), from their new ranges
        [new_lo, new_hi): a carried triangle's pieces moved by the net count inserted before
        it, a re-cut one's are (lo, hi). For finding old pieces once the old table is gone
        (an in-place re-cut)."""
        tris = np.asarray(tris, np.int64)
        k = np.searchsorted(self.tris, tris)
        delta = np.concatenate([[0], np.cumsum(self.count - (self.hi - self.lo))])
        olo, ohi = new_lo - delta[k], new_hi - delta[k]
        if len(self.tris):
            kk = np.minimum(k, len(self.tris) - 1)
            recut = self.tris[kk] == tris
            olo[recut], ohi[recut] = self.lo[kk[recut]], self.hi[kk[recut]]
        return olo, ohi

    @property
    def source(self) -> np.ndarray:
        """Old id of each new piece, -1 for the re-cut ones."""
        src = self.apply(np.arange(self.n_old), np.full(int(self.count.sum()), -1))
        return src


def room(n: int) -> int:
    """Spare rows kept at either end of a table of ``n`` rows that events splice in place."""
    return n // 128 + 1024


def with_room(a: np.ndarray, n_before: int | None = None) -> np.ndarray:
    """A copy of ``a`` (rows along the first axis) as a view of a longer array, with ``room``
    spare rows before and after it (``n_before`` before, when given)."""
    spare = room(len(a))
    before = spare if n_before is None else n_before
    buf = np.empty((len(a) + before + spare,) + a.shape[1:], dtype=a.dtype)
    out = buf[before:before + len(a)]
    out[...] = a
    return out


def copy_with_room(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` that keeps the room around it (the whole array it is a view of copied):
    what a later in-place splice of the copy finds is what it would find in ``a``."""
    place = _place(a)
    if place is None:
        return a.copy()
    base = place[0].copy()
    return base[place[1]:place[1] + len(a)]


def copy_pieces(pieces: Pieces) -> Pieces:
    """A copy of a table (its per-piece arrays with their room, see copy_with_room) that an
    in-place re-cut may take while ``pieces`` stays as it is."""
    return replace(pieces, **{k: copy_with_room(getattr(pieces, k)) for k in
                              ("tri", "body", "area", "centroid", "cut", "geoms", "nodes")})


def rows_for(old: np.ndarray, n: int, in_place: bool) -> np.ndarray:
    """An array of ``n`` rows shaped like ``old``'s to write a new table into: with
    ``in_place`` (``old`` is not used again) the rows of the array ``old`` is a view of,
    from where ``old`` starts, when they fit; else a new array with room."""
    place = _place(old) if in_place else None
    if place is not None and place[1] + n <= len(place[0]):
        return place[0][place[1]:place[1] + n]
    spare = room(n)
    return np.empty((n + 2 * spare,) + old.shape[1:], dtype=old.dtype)[spare:spare + n]


def _place(a: np.ndarray) -> tuple[np.ndarray, int] | None:
    """(the array ``a`` is a view of, the row ``a`` starts at) when ``a`` is a run of whole
    rows of a C-contiguous array, else None."""
    base = a.base
    if (not isinstance(base, np.ndarray) or base.dtype != a.dtype or base.ndim != a.ndim
            or base.shape[1:] != a.shape[1:] or not base.flags.c_contiguous
            or not a.flags.c_contiguous):
        return None
    row = a.itemsize * int(np.prod(a.shape[1:], dtype=np.int64))
    at, rest = divmod(a.ctypes.data - base.ctypes.data, row) if row else (0, 0)
    return (base, int(at)) if rest == 0 and 0 <= at <= len(base) - len(a) else None


def _spliced_in_place(old: np.ndarray, splice: Splice, new: np.ndarray) -> np.ndarray:
    """``splice.apply(old, new)`` written into the array ``old`` is a view of (see
    Splice.apply). The carried runs keep their order, so moving those that go down first,
    from the lowest, then those that go up, from the highest, never overwrites a run not yet
    moved."""
    n_old, n_new = len(old), splice.n_new
    place = _place(old)
    ends = np.concatenate([[0], splice.hi])                        # run j: old [a_j, b_j)
    starts = np.concatenate([splice.lo, [n_old]])
    shift = np.concatenate([[0], np.cumsum(splice.count - (splice.hi - splice.lo))])
    longest = int(np.argmax(starts - ends))
    if place is not None:
        base, at = place
        to = at - int(shift[longest])                   # the new table's first row
        if to < 0 or to + n_new > len(base):
            place = None
    if place is None:                                   # no room: a new array with room
        parts = splice.apply(old, new)
        return with_room(parts)
    moves = [(int(a) + at, int(b) + at, int(a) + to + int(d))
             for a, b, d in zip(ends, starts, shift) if b > a and int(a) + to + d != a + at]
    down = [m for m in moves if m[2] < m[0]]
    up = [m for m in moves if m[2] > m[0]][::-1]
    for a, b, d in down + up:
        base[d:d + b - a] = base[a:b]                   # numpy copies through overlap
    off = 0
    for s, c in zip(splice.start, splice.count):
        base[to + int(s):to + int(s) + int(c)] = new[off:off + int(c)]
        off += int(c)
    return base[to:to + n_new]


def recut(grid: Grid, pieces: Pieces, bodies: list[shapely.Polygon], cracks: list[np.ndarray],
          new_segments: list[np.ndarray], strips: tuple[int, int] | None = None,
          in_place: bool = False) -> tuple[Pieces, np.ndarray, Splice]:
    """Pieces after cracks grew by ``new_segments``: only the triangles they touch are cut again.

    The touch test is the one a build from scratch uses, so the result is the same. Returns the new pieces, the re-cut triangle ids and the splice of the piece table.
    Carried-over pieces are copied slice by slice, nothing is derived again. With ``strips``
    (s0, s1), ``pieces`` are those of the strips s0 <= s < s1 (``build_pieces(...,
    strips=)``), and only their triangles are cut again. ``in_place``: ``pieces`` are not used
    again, so the per-piece arrays take the new table (Splice.apply), no fresh memory.
    """
    old_grid, grid = pieces.grid, with_tip_nodes(grid, bodies, cracks)
    affected = crack_touched_triangles(grid, list(new_segments), strips)
    # the stars of the tip nodes that moved change shape (pmm.geometry.tipnodes)
    reshaped = changed_triangles(old_grid, grid)
    if strips is not None:
        reshaped = reshaped[_in_strips(grid, reshaped, strips)]
    affected = np.union1d(affected, reshaped)
    # what a build from scratch cuts is cut, the rest of them are whole triangles
    cut = _touched_among(grid, affected, bodies, cracks)
    cut_geoms, cut_tri, cut_body = cut_triangles(grid, affected[cut], bodies, cracks)
    w_tri, w_body, w_nodes, w_cen = _whole_triangles(grid, affected[~cut], bodies)
    nw = len(w_tri)
    order = np.argsort(np.concatenate([w_tri, cut_tri]), kind="stable")
    new_tri = np.concatenate([w_tri, cut_tri])[order]
    new_body = np.concatenate([w_body, cut_body]).astype(np.int64)[order]
    new_cut = (order >= nw)
    cut_order = order[new_cut] - nw                         # the cut rows, in the new order
    cut_geoms, cut_tri, cut_body = cut_geoms[cut_order], cut_tri[cut_order], cut_body[cut_order]
    lo = np.searchsorted(pieces.tri, affected, side="left")
    hi = np.searchsorted(pieces.tri, affected, side="right")
    count = (np.searchsorted(new_tri, affected, side="right")
             - np.searchsorted(new_tri, affected, side="left"))
    start = lo + np.concatenate([[0], np.cumsum(count - (hi - lo))[:-1]])
    splice = Splice(affected, lo, hi, count, start, len(pieces),
                    len(pieces) + int(count.sum() - (hi - lo).sum()))
    nc = len(cut_tri)
    cen = shapely.centroid(cut_geoms)
    cen = np.stack([shapely.get_x(cen), shapely.get_y(cen)], -1).reshape(-1, 2)
    new_cen = np.empty((len(new_tri), 2))
    new_cen[new_cut] = cen
    new_cen[~new_cut] = w_cen[order[~new_cut]]
    new_area = np.full(len(new_tri), grid.triangle_area)
    new_area[new_cut] = shapely.area(cut_geoms)
    new_ids = splice.added()[new_cut]

    # rings: the carried-over cut pieces' rings (renumbered) merged with the new ones
    rp = pieces.ring_piece
    r_lo, r_hi = np.searchsorted(rp, lo, side="left"), np.searchsorted(rp, hi, side="left")
    keep = np.ones(len(rp), dtype=bool)
    for a, b in zip(r_lo, r_hi):
        keep[a:b] = False
    kept = np.flatnonzero(keep)
    counts = np.diff(pieces.ring_start)[kept]
    kept_xy = pieces.ring_xy[np.repeat(pieces.ring_start[kept], counts) + _ramp(counts)]
    new_xy, new_start, new_ring_of, new_outer = _cut_rings(cut_geoms)
    ring_xy, ring_start, ring_piece, ring_outer = _merge_rings(
        [(kept_xy, np.concatenate([[0], np.cumsum(counts)]), splice.shift(rp[kept]),
          pieces.ring_outer[kept]),
         (new_xy, new_start, new_ids[new_ring_of], new_outer)])

    geoms_new = np.empty(len(new_tri), dtype=object)
    geoms_new[np.flatnonzero(new_cut)] = list(cut_geoms)
    apply = lambda old, rows: splice.apply(old, rows, in_place)  # noqa: E731
    new = Pieces(
        tri=apply(pieces.tri, new_tri),
        body=apply(pieces.body, new_body),
        area=apply(pieces.area, new_area),
        centroid=apply(pieces.centroid, new_cen),
        cut=apply(pieces.cut, new_cut),
        ring_xy=ring_xy, ring_start=ring_start, ring_piece=ring_piece, ring_outer=ring_outer,
        geoms=apply(pieces.geoms, geoms_new),
        nodes=apply(pieces.nodes, grid.triangle_nodes(new_tri).reshape(-1, 3)),
        grid=grid)
    return new, affected, splice


def _touched_among(grid: Grid, tris: np.ndarray, bodies: list[shapely.Polygon],
                   cracks: list[np.ndarray]) -> np.ndarray:
    """(n,) bool: which of the triangles ``tris`` a build from scratch cuts (a body's boundary
    or a crack touches it, or it has a moved node)."""
    hit = grid.is_moved_triangle(tris)
    if len(tris) == 0:
        return hit
    polys = shapely.polygons(grid.triangle_xy(tris))
    for lines, tol in ((_body_lines(bodies), TOUCH_TOL), (list(cracks), CRACK_TOUCH)):
        if lines:
            geom = shapely.multilinestrings([shapely.linestrings(p) for p in lines])
            hit |= shapely.dwithin(geom, polys, tol * grid.h)
    return hit


def _whole_triangles(grid: Grid, tris: np.ndarray, bodies: list[shapely.Polygon]):
    """(tri, body, nodes, centroid) of the untouched triangles ``tris`` whose centroid lies in
    a body, body by body (as ``build_pieces`` finds them)."""
    out_tri, out_body, out_nodes, out_cen = [], [], [], []
    nodes = grid.triangle_nodes(tris).reshape(-1, 3)
    c = grid.node_xy(nodes).mean(axis=1).reshape(-1, 2)
    for k, b in enumerate(bodies):
        inside = shapely.contains_xy(b, c[:, 0], c[:, 1])
        out_tri.append(tris[inside])
        out_body.append(np.full(int(inside.sum()), k))
        out_nodes.append(nodes[inside])
        out_cen.append(c[inside])
    return (np.concatenate(out_tri + [np.zeros(0, np.int64)]).astype(np.int64),
            np.concatenate(out_body + [np.zeros(0, np.int64)]).astype(np.int64),
            np.concatenate(out_nodes + [np.zeros((0, 3), np.int64)]).astype(np.int64),
            np.concatenate(out_cen + [np.zeros((0, 2))]))


def _triangles_in_box(grid: Grid, box: tuple[float, float, float, float],
                      strips: tuple[int, int] = (0, 1 << 62)) -> np.ndarray:
    """Ids (ascending) of the triangles of the cells that overlap a box (in the strips
    [s0, s1))."""
    xmin, ymin, xmax, ymax = box
    j_lo = max(int(np.floor((ymin - grid.origin[1]) / grid.dy)) - grid.j0 - 1, 0, strips[0])
    j_hi = min(int(np.ceil((ymax - grid.origin[1]) / grid.dy)) - grid.j0 + 1, grid.ny - 1,
               strips[1])
    j_hi = max(j_hi, j_lo)
    i_lo = max(int(np.floor((xmin - grid.origin[0]) / grid.h)) - grid.i0 - 2, 0)
    i_hi = min(int(np.ceil((xmax - grid.origin[0]) / grid.h)) - grid.i0 + 2, grid.nx - 1)
    jj, ii = np.meshgrid(np.arange(j_lo, j_hi), np.arange(i_lo, i_hi), indexing="ij")
    cells = (jj * (grid.nx - 1) + ii).ravel()
    return np.stack([2 * cells, 2 * cells + 1], axis=1).ravel()


def _cut_rings(geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rings of polygons: (xy, start, polygon of each ring, outer?) with exterior then holes,
    closing point dropped, outer rings counter-clockwise and holes clockwise."""
    rings, ring_of = shapely.get_rings(geoms, return_index=True)
    coords, cidx = shapely.get_coordinates(rings, return_index=True)
    n_per = np.bincount(cidx, minlength=len(rings))
    last = np.cumsum(n_per) - 1
    keep = np.ones(len(coords), dtype=bool)
    keep[last] = False
    coords = coords[keep]
    start = np.concatenate([[0], np.cumsum(n_per - 1)]).astype(np.int64)
    is_outer = np.ones(len(rings), dtype=bool)
    if len(rings):
        is_outer[1:] = ring_of[1:] != ring_of[:-1]
    return _orient_rings(coords, start, is_outer), start, ring_of.astype(np.int64), is_outer


def _merge_rings(parts):
    """Concatenate ring tables (xy, start, piece, outer) and order the rings by piece, stably."""
    xy = np.concatenate([p[0] for p in parts]).reshape(-1, 2)
    counts = np.concatenate([np.diff(p[1]) for p in parts]).astype(np.int64)
    piece = np.concatenate([p[2] for p in parts]).astype(np.int64)
    outer = np.concatenate([p[3] for p in parts]).astype(bool)
    starts = np.concatenate([[0], np.cumsum(counts)])
    order = np.argsort(piece, kind="stable")
    c = counts[order]
    xy = xy[np.repeat(starts[:-1][order], c) + _ramp(c)]
    return xy, np.concatenate([[0], np.cumsum(c)]), piece[order], outer[order]


def _assemble(grid: Grid, whole_tri, whole_body, whole_nodes, whole_cen,
              cut_tri, cut_body, cut_geoms) -> Pieces:
    """Merge whole and cut pieces into one table sorted by triangle id (cut pieces of one
    triangle in the order given)."""
    if len(whole_tri) > 1 and np.any(np.diff(whole_tri) < 0):
        o = np.argsort(whole_tri, kind="stable")
        whole_tri, whole_body, whole_nodes, whole_cen = (whole_tri[o], whole_body[o],
                                                         whole_nodes[o], whole_cen[o])
    o = np.argsort(cut_tri, kind="stable")
    cut_tri, cut_body, cut_geoms = cut_tri[o], cut_body[o], cut_geoms[o]
    nw, nc = len(whole_tri), len(cut_tri)
    n = nw + nc
    # a triangle is either whole or cut: merge by insertion points
    cpos = np.searchsorted(whole_tri, cut_tri) + np.arange(nc)
    is_cut = np.zeros(n, dtype=bool)
    is_cut[cpos] = True
    wpos = ~is_cut

    def merged(w, c, dtype=None):
        out = np.empty((n,) + np.shape(w)[1:], dtype=dtype or np.result_type(w, c))
        out[wpos] = w
        out[cpos] = c
        return out

    cen = shapely.centroid(cut_geoms)
    cut_cen = np.stack([shapely.get_x(cen), shapely.get_y(cen)], -1).reshape(-1, 2)
    ring_xy, ring_start, ring_of, ring_outer = _cut_rings(cut_geoms)
    geoms = np.empty(n, dtype=object)
    geoms[cpos] = cut_geoms
    return Pieces(
        tri=merged(whole_tri, cut_tri, np.int64),
        body=merged(whole_body, cut_body, np.int64),
        area=merged(np.full(nw, grid.triangle_area), shapely.area(cut_geoms), float),
        centroid=merged(whole_cen.reshape(-1, 2), cut_cen, float),
        cut=is_cut,
        ring_xy=ring_xy, ring_start=ring_start, ring_piece=cpos[ring_of], ring_outer=ring_outer,
        geoms=geoms, nodes=merged(whole_nodes.reshape(-1, 3),
                                  grid.triangle_nodes(cut_tri).reshape(-1, 3), np.int64),
        grid=grid)
