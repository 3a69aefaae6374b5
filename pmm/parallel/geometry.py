"""Geometry over the ranks: each rank cuts only its window of the grid (pmm.geometry.window).

The node rows are split into contiguous ranges of about equal material (the bodies' width
along each row); rank r cuts its strips and a halo, with the cracks (every rank knows every
crack: they are few and 1-D), finds their covers, and numbers them by an exclusive scan of the
owned cover counts, so the numbering is the one a single rank gives. After a growth event each
rank re-cuts only its window's triangles near the new segments (``recut_window``). What needs
the whole material is found by small collectives, never by building it: the parts (pieces
joined through shared covers) from each rank's local components joined through the covers the
windows share, the covers' nodes and weak flags (one number per cover), and the global
counts. What needs pieces anywhere gets only those: a crack tip's surroundings
(``gather_pieces``, for the criterion) and, with contact, the pieces along the crack faces and
body interfaces (``with_contact_pieces``), which every rank then holds.

Still replicated (one entry per cover, on every rank): the covers' math nodes, their parts and
weak flags, the layout's cover maps; with contact, the face and interface pieces and so the
contact points. The bulk of the pieces, their rings, edges and covers is not. Nor is it held
twice: with contact the rank's table is a copy (the window's pieces with those from afar around
them), and the window's own table, which a re-cut starts from, is then kept only as what the
copy lacks (``WindowRest``: the outer halo strips) and made again when a re-cut needs it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..geometry.covers import CoverChange, Covers, build_covers, update_covers
from ..geometry.fragments import Fragment, fragments_of
from ..geometry.grid import Grid
from ..graphs import connected_components
from ..geometry.pieces import (Pieces, build_pieces, concat_pieces, piece_range, piece_subset,
                               recut, strip_of)
from ..geometry.window import HALO, Window, node_rows, row_split, window, window_covers


@dataclass(frozen=True)
class Split:
    """How the discretization is shared: this rank's window and what ties it to the others.

    Local pieces are those of the window whose three covers the rank knows (owned and halo;
    the outermost halo strips only serve to find the covers); ``owned`` are the owned ones (a
    contiguous range)."""

    comm: object                 # mpi4py communicator
    win: Window
    bounds: np.ndarray           # (size + 1,) owned cover ranges of the ranks
    owned_range: tuple[int, int]  # the owned pieces' local ids are p0 .. p1 - 1
    n_pieces: int                # over every rank
    piece_offset: int            # global id of the first owned piece
    cover_part: np.ndarray       # (ncovers,) int32 part of every cover (a piece's part is its
    # covers')
    part_body: np.ndarray        # (nparts,) body of each part
    window_pieces: Pieces | None = None   # the whole window's table (outer halo strips too)
    window_covers: Covers | None = None   # and its covers (local numbering), for a re-cut
    # (or, when the rank's table is a copy of the window's run with pieces from afar around
    # it, the rest of the window only: ``window_table`` makes the two again from it; neither
    # in a scene of one body without cracks, where nothing re-cuts or gathers pieces)
    rest: WindowRest | None = None
    contact: bool = False        # the pieces contact needs from anywhere are added
    change: object | None = None  # after a re-cut: the covers' CoverChange, global ids (its
    # star in the window's own table)

    @property
    def owned(self) -> np.ndarray:
        """(n_owned_pieces,) local ids of the owned pieces."""
        return np.arange(*self.owned_range)

    @property
    def n_parts(self) -> int:
        return len(self.part_body)

    def window_table(self) -> tuple[Pieces, Covers]:
        """The window's own table (outer halo strips too) and its covers (local numbering),
        as a re-cut takes them: kept, or made again from the rank's table and ``rest``."""
        if self.rest is None:
            return self.window_pieces, self.window_covers
        r = self.rest
        q = slice(r.start, r.start + r.n)
        pieces = concat_pieces([r.below, piece_range(r.table, q.start, q.stop), r.above],
                               r.table.grid)
        run = (r.table_covers[q] - (int(self.bounds[self.comm.rank]) - r.first)).astype(
            r.below_covers.dtype)
        return pieces, Covers(piece_covers=np.concatenate([r.below_covers, run, r.above_covers]),
                              node=r.node)

    def sum(self, x):
        """The sum over the ranks of a number or array."""
        from mpi4py import MPI
        return self.comm.allreduce(x, op=MPI.SUM)


@dataclass(frozen=True)
class WindowRest:
    """What a rank keeps of its window's own table when its table (``table``, the pieces of
    the discretization) is a copy of the window's run of known pieces with pieces from afar
    around it (contact): the run's place in the table, the outer halo strips' pieces on
    either side with their local covers, and the window's cover nodes. The window's table
    (14 MiB at 200k pieces a rank) is then not held twice; a re-cut makes it again
    (``Split.window_table``): local cover = global - (owned offset - ``first``) on the run."""

    table: Pieces                # the rank's table (the same object as the discretization's)
    table_covers: np.ndarray     # (len(table), 3) its global covers (the same array)
    start: int                   # the window's run of known pieces is table[start:start + n]
    n: int
    below: Pieces                # the window's pieces before the run (outer halo strips)
    above: Pieces                # and after it
    below_covers: np.ndarray     # (len(below), 3) their local covers
    above_covers: np.ndarray
    node: np.ndarray             # (n_local,) the window's covers' nodes (local numbering)
    first: int                   # local id of the first owned cover


def _rest(split: Split, pieces: Pieces, piece_covers: np.ndarray, start: int) -> WindowRest:
    """The WindowRest of a split just made (``_shared``: its window table kept whole) whose
    window run starts at ``start`` of the rank's new table ``pieces`` (global covers
    ``piece_covers``): the run of known pieces found as ``_shared`` finds it."""
    wp, local = split.window_pieces, split.window_covers
    wc = window_covers(pieces.grid, local, split.win)
    known = np.flatnonzero(wc.complete[local.piece_covers].all(axis=1))
    q0, q1 = (int(known[0]), int(known[-1]) + 1) if len(known) else (0, 0)
    # copies, not views: a view would keep the whole window table alive
    return WindowRest(pieces, piece_covers, start, q1 - q0, piece_subset(wp, np.arange(q0)),
                      piece_subset(wp, np.arange(q1, len(wp))), local.piece_covers[:q0].copy(),
                      local.piece_covers[q1:].copy(), local.node, wc.first)


#: the arrays of a piece table (pmm.geometry.pieces.Pieces) sent between ranks
_PIECE_FIELDS = ("tri", "body", "area", "centroid", "cut", "ring_xy", "ring_start",
                 "ring_piece", "ring_outer", "geoms", "nodes")


def split_rows(grid: Grid, bodies: list[shapely.Polygon], size: int) -> np.ndarray:
    """Node-row boundaries (size + 1,) of the ranks: about equal material per rank, from the
    bodies' width along the middle of each strip."""
    n_strips = grid.ny - 1
    y = grid.origin[1] + (grid.j0 + np.arange(n_strips) + 0.5) * grid.dy
    xmin = grid.origin[0] + (grid.i0 - 1) * grid.h
    xmax = grid.origin[0] + (grid.i0 + grid.nx + 1) * grid.h
    lines = shapely.linestrings(np.stack([np.stack([np.full(n_strips, xmin), y], -1),
                                          np.stack([np.full(n_strips, xmax), y], -1)], 1))
    width = sum(shapely.length(shapely.intersection(lines, b)) for b in bodies)
    b = row_split(np.asarray(width, float) + 1e-9 * grid.h, size)
    b[-1] = grid.ny                      # the top node row has no strip: the last rank's
    return b


def _index_type(grid: Grid):
    """The smallest integer type that holds every node id of the grid."""
    return np.int32 if 4 * grid.nx * grid.ny < np.iinfo(np.int32).max else np.int64


def _exscan(comm, value: int) -> int:
    from mpi4py import MPI
    out = comm.exscan(int(value), op=MPI.SUM)
    return 0 if out is None else int(out)


def _allgather_concat(comm, a: np.ndarray) -> np.ndarray:
    """The ranks' arrays, concatenated in rank order, on every rank."""
    return np.concatenate(comm.allgather(np.ascontiguousarray(a)))


def distributed_geometry(grid: Grid, bodies: list[shapely.Polygon], comm,
                         cracks: list[np.ndarray] = ()) -> tuple[Pieces, Covers, Split]:
    """This rank's pieces (its window), their covers in the global numbering and the Split.

    The returned Covers has ``piece_covers`` (npieces_local, 3) with global ids and ``node``
    for every cover (replicated), so ``n`` is the global count."""
    rows = split_rows(grid, bodies, comm.size)
    win = window(grid, int(rows[comm.rank]), int(rows[comm.rank + 1]), HALO)
    pieces = build_pieces(grid, bodies, list(cracks), strips=(win.s0, win.s1))
    pieces, covers, split = _shared(grid, comm, win, pieces, build_covers(grid, pieces))
    if not len(cracks) and len(bodies) == 1:
        # nothing re-cuts the window (no crack) and contact gathers no pieces (one body): its
        # covers in local numbering (a second piece_covers, 8 B a cover slot) are not kept
        split = replace(split, window_pieces=None, window_covers=None)
    return pieces, covers, split


def recut_window(grid: Grid, split: Split, bodies: list[shapely.Polygon],
                 cracks: list[np.ndarray],
                 new_segments: list[np.ndarray]) -> tuple[Pieces, Covers, Split, dict]:
    """The shared geometry after cracks grew by ``new_segments``: each rank re-cuts only the
    triangles of its window that the new segments touch and finds again only the covers of
    their nodes (pmm.geometry.pieces.recut, pmm.geometry.covers.update_covers, on the window's
    own table, outer halo strips included), then numbers the covers by the scan of the owned
    counts as a fresh build does: the result is the one-rank rediscretize's, window by window.
    Also the counts redone on the owned strips, summed over the ranks."""
    win = split.win
    window_pieces, window_local = split.window_table()
    pieces, affected, splice = recut(grid, window_pieces, bodies, cracks, new_segments,
                                     strips=(win.s0, win.s1))
    grid = pieces.grid                      # the tips' nodes placed anew
    del window_pieces
    covers, change = update_covers(grid, pieces, window_local, splice, affected)
    # a triangle's pieces are owned where its strip (its lowest node's row) is
    on_owned = lambda rows: int(np.count_nonzero((rows >= win.r0) & (rows < win.r1)))  # noqa: E731
    counts = split.sum(np.array([on_owned(strip_of(grid, affected)),
                                 on_owned(strip_of(grid, pieces.tri[splice.added()])),
                                 on_owned(node_rows(grid, covers.node[change.refound]))]))
    stats = dict(zip(("triangles_recut", "pieces_recut", "covers_refound"), map(int, counts)))
    old_wc = window_covers(grid, window_local, win)
    pieces, covers, new = _shared(grid, split.comm, win, pieces, covers)
    return pieces, covers, replace(new, contact=split.contact, change=_global_change(
        grid, split, old_wc, new, change)), stats


def _global_change(grid: Grid, old: Split, old_wc, new: Split, change) -> CoverChange:
    """The event's CoverChange in the global numbering (old_to_new and the re-found covers
    gathered from each rank's owned ones; a re-found cover stays on its node's row, so with
    its owner), with the star's pieces as ids of the window's own table (``window_star``)."""
    comm = old.comm
    new_wc = window_covers(grid, new.window_covers, new.win)
    new_offset = int(new.bounds[comm.rank])
    to_global = lambda local: np.where(local >= 0, new_offset + local - new_wc.first, -1)  # noqa: E731
    o2n = to_global(change.old_to_new[old_wc.owned])
    refound = change.refound[(change.refound >= new_wc.first)
                             & (change.refound < new_wc.first + new_wc.n_owned)]
    return CoverChange(_allgather_concat(comm, o2n.astype(np.int64)),
                       _allgather_concat(comm, to_global(refound).astype(np.int64)),
                       change.star)


def table_ids(table: Pieces, window_pieces: Pieces, ids: np.ndarray) -> np.ndarray:
    """The ids in a rank's table (the window less its outer halo strips, with contact's
    pieces from afar around it) of window pieces ``ids`` (ascending), those the table holds:
    both are in triangle order and hold every piece of a triangle they hold."""
    ids = np.asarray(ids, dtype=np.int64)
    tri = window_pieces.tri[ids]
    held = np.isin(tri, table.tri)
    ids, tri = ids[held], tri[held]
    return (np.searchsorted(table.tri, tri)
            + ids - np.searchsorted(window_pieces.tri, tri))


def _shared(grid: Grid, comm, win: Window, pieces: Pieces,
            local: Covers) -> tuple[Pieces, Covers, Split]:
    """The window's pieces and covers (local numbering) in the global numbering, with the
    parts over the ranks; the window's own table is kept in the Split for a re-cut."""
    wc = window_covers(grid, local, win)
    offset = _exscan(comm, wc.n_owned)
    ids = wc.global_ids(offset)
    piece_covers = ids[wc.local.piece_covers]
    node = _allgather_concat(comm, wc.local.node[wc.owned].astype(_index_type(grid)))
    bounds = np.concatenate([[0], np.cumsum(comm.allgather(wc.n_owned))]).astype(np.int64)
    strip = node_rows(grid, pieces.nodes.min(axis=1))         # the lowest node's row
    owned = np.flatnonzero((strip >= win.r0) & (strip < win.r1))
    n_pieces = int(comm.allreduce(len(owned)))
    p_off = _exscan(comm, len(owned))
    cover_part, part_body = _parts(comm, pieces, piece_covers, owned, win, grid, offset,
                                   wc.n_owned, p_off, len(node))
    # keep the pieces whose covers are known, a run of triangles: the outermost halo strips
    # only served to find the covers
    known = np.flatnonzero((piece_covers >= 0).all(axis=1))
    q0, q1 = (int(known[0]), int(known[-1]) + 1) if len(known) else (0, 0)
    assert len(known) == q1 - q0 and (len(owned) == 0 or q0 <= owned[0] <= owned[-1] < q1)
    p0 = int(owned[0]) - q0 if len(owned) else 0
    window_pieces = pieces
    pieces = piece_range(pieces, q0, q1)
    covers = Covers(piece_covers=piece_covers[q0:q1], node=node)
    split = Split(comm, win, bounds, (p0, p0 + len(owned)), n_pieces, p_off,
                  cover_part, part_body, window_pieces, local)
    return pieces, covers, split


def _parts(comm, pieces: Pieces, piece_covers: np.ndarray, owned: np.ndarray, win: Window,
           grid: Grid, cover_offset: int, n_owned_covers: int, piece_offset: int,
           n_covers: int) -> tuple[np.ndarray, np.ndarray]:
    """Parts over the ranks: the local components of pieces and covers, joined through the
    covers that several windows hold, numbered in the order of their lowest piece (as
    pmm.geometry.covers.part_labels on one rank). Returns the part of every cover and the
    body of each part."""
    n = len(pieces)
    known = piece_covers >= 0
    cov, cidx = np.unique(piece_covers[known], return_inverse=True)
    p_rows = np.repeat(np.arange(n), 3)[known.ravel()]
    n_comp, label = connected_components(p_rows, n + cidx, n + len(cov))
    comp_offset = _exscan(comm, n_comp)
    total = int(comm.allreduce(n_comp))
    # covers near the window's edges may be held by other ranks too
    crow = node_rows(grid, _cover_nodes(pieces, piece_covers, cov))
    edge = (crow < win.r0 + HALO) | (crow >= win.r1 - HALO)
    shared_c = _allgather_concat(comm, cov[edge])
    shared_k = _allgather_concat(comm, comp_offset + label[n + np.flatnonzero(edge)])
    # the lowest owned piece and the body of each local component
    first = np.full(n_comp, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(first, label[owned], piece_offset + np.arange(len(owned)))
    body = np.full(n_comp, -1, dtype=np.int64)
    body[label[:n]] = pieces.body
    first = _allgather_concat(comm, first)
    body = _allgather_concat(comm, body)
    # join the components that hold the same cover
    order = np.argsort(shared_c, kind="stable")
    sc, sk = shared_c[order], shared_k[order]
    same = np.flatnonzero(sc[1:] == sc[:-1])
    n_part, part_of_comp = connected_components(sk[same], sk[same + 1], total)
    low = np.full(n_part, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(low, part_of_comp, first)
    rank = np.empty(n_part, dtype=np.int64)
    rank[np.argsort(low, kind="stable")] = np.arange(n_part)
    comp_part = rank[part_of_comp]                          # (total,) part of every component
    part_body = np.zeros(n_part, dtype=np.int64)
    part_body[comp_part] = body
    # every cover's part: each rank gives its owned covers'
    mine = np.searchsorted(cov, cover_offset + np.arange(n_owned_covers))
    cover_part = _allgather_concat(
        comm, comp_part[comp_offset + label[n + mine]].astype(np.int32))
    assert len(cover_part) == n_covers
    return cover_part, part_body


def _cover_nodes(pieces: Pieces, piece_covers: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """The node of each cover of ``cov`` (sorted global ids), from the slots that hold it."""
    known = piece_covers.ravel() >= 0
    node = np.empty(len(cov), dtype=np.int64)
    node[np.searchsorted(cov, piece_covers.ravel()[known])] = pieces.nodes.ravel()[known]
    return node


def weak_flags(comm, weak_local: np.ndarray, owned: np.ndarray) -> np.ndarray:
    """(ncovers,) weak flag of every cover, from each rank's owned covers' (local ids)."""
    return _allgather_concat(comm, weak_local[owned])


def fragments(split: Split, pieces: Pieces, covers: Covers, bodies, cracks,
              h: float) -> list[Fragment]:
    """pmm.geometry.fragments.find_fragments over the ranks: the parts' areas and largest
    pieces summed and compared over every rank's owned pieces."""
    P = split.n_parts
    own = split.owned
    part = split.cover_part[covers.piece_covers[own, 0]]
    area = split.sum(np.bincount(part, weights=pieces.area[own], minlength=P))
    big_area = np.full(P, -1.0)
    np.maximum.at(big_area, part, pieces.area[own])
    best = np.full(P, -1, dtype=np.int64)
    hit = pieces.area[own] == big_area[part]
    best[part[hit][::-1]] = own[hit][::-1]            # the first of the largest
    c = np.where(best[:, None] >= 0, pieces.centroid[np.maximum(best, 0)], np.nan)
    everyone = split.comm.allgather((big_area, c))
    areas = np.stack([e[0] for e in everyone])        # (size, P)
    who = np.argmax(areas, axis=0)                    # the lowest rank with the largest
    point = np.stack([everyone[r][1][p] for p, r in enumerate(who)]) if P else np.zeros((0, 2))
    return fragments_of(area, split.part_body, point, bodies, cracks, h)



def gather_pieces(disc, piece_u: np.ndarray, mine: np.ndarray):
    """The owned pieces ``mine`` (ascending local ids) of every rank, with their cover values
    ``piece_u[mine]`` (6 per piece), as one small discretization on every rank: the pieces in
    the global order (the ranks' owned pieces one after the other, so in the order one rank
    has them), their covers (global ids), materials and crack faces. For what needs the
    pieces of a region anywhere (a crack tip's ring): the region is small, the geometry is
    not gathered. Returns (Discretization, piece_u (m, 6))."""
    from ..discretize import Discretization
    from ..fem.edges import Edges
    split = disc.split
    mine = np.asarray(mine, dtype=np.int64)
    pos = np.full(len(disc.pieces), -1, dtype=np.int64)
    pos[mine] = np.arange(len(mine))
    f = np.flatnonzero(pos[disc.faces.piece] >= 0)
    table = piece_subset(disc.pieces, mine)
    parts = split.comm.allgather((
        {k: getattr(table, k) for k in _PIECE_FIELDS},
        disc.covers.piece_covers[mine], disc.material[mine], np.asarray(piece_u)[mine],
        pos[disc.faces.piece[f]], disc.faces.xy[f], disc.face_crack[f]))
    grid = disc.grid
    pieces = concat_pieces([Pieces(grid=grid, **p[0]) for p in parts], grid)
    shift = np.cumsum([0] + [len(p[1]) for p in parts])
    faces = Edges(np.concatenate([p[4] + shift[k] for k, p in enumerate(parts)]),
                  np.concatenate([p[5] for p in parts]).reshape(-1, 2, 2))
    covers = Covers(piece_covers=np.concatenate([p[1] for p in parts]).reshape(-1, 3),
                    node=disc.covers.node)
    view = Discretization(grid, pieces, covers, np.concatenate([p[2] for p in parts]), [], [],
                          faces, np.concatenate([p[6] for p in parts]))
    return view, np.concatenate([p[3] for p in parts]).reshape(-1, 6)


def carried_covers_shared(old, old_piece_u: np.ndarray, new) -> np.ndarray:
    """pmm.snapshot.carried_covers over the ranks: each rank carries the last solved state
    onto its window (the same triangles before and after) and gives its owned covers'
    values; (ncovers_new, 2) on every rank."""
    from ..snapshot import source_pieces
    split = new.split
    src = source_pieces(old, new)
    out = np.zeros((new.covers.n, 2))
    out[new.covers.piece_covers.ravel()] = old_piece_u[src].reshape(-1, 2)
    lo, hi = int(split.bounds[split.comm.rank]), int(split.bounds[split.comm.rank + 1])
    return _allgather_concat(split.comm, out[lo:hi])


def with_contact_pieces(grid: Grid, pieces: Pieces, covers: Covers, split: Split,
                        face_pieces: np.ndarray) -> tuple[Pieces, Covers, Split]:
    """The window with the pieces that contact needs from anywhere added: every rank's owned
    pieces ``face_pieces`` (those with crack faces, or every cut piece between bodies) and
    all pieces of the triangles around them (sharing a node: the partner a contact point
    looks up a tiny offset across a face lies there), gathered onto every rank. Pieces
    outside the window go before and after it, so the table stays in triangle order and
    holds every contact point's two pieces in one rank's order: the contact search
    (pmm.contact) then finds the one-rank points, in the one-rank order, on every rank. These
    are O(crack and interface length) pieces; they are nobody's to assemble here (their
    covers are owned elsewhere)."""
    comm, own = split.comm, split.owned
    mine = np.intersect1d(np.asarray(face_pieces, np.int64), own)
    nodes = np.unique(_allgather_concat(comm, np.unique(pieces.nodes[mine]).astype(np.int64)))
    near = own[np.isin(pieces.nodes[own], nodes).any(axis=1)]
    table = piece_subset(pieces, near)
    everyone = comm.allgather(({k: getattr(table, k) for k in _PIECE_FIELDS},
                               covers.piece_covers[near]))
    win = split.win
    below, above = [], []
    for q, (fields, pc) in enumerate(everyone):
        if q == comm.rank or not len(pc):
            continue
        t = Pieces(grid=grid, **fields)
        strip = strip_of(grid, t.tri)
        for keep, out in ((strip < win.c0, below), (strip >= win.c1 - 1, above)):
            ids = np.flatnonzero(keep)
            if len(ids):
                out.append((piece_subset(t, ids), pc[ids]))
    if not below and not above:
        return pieces, covers, split
    parts = below + [(pieces, covers.piece_covers)] + above
    n_below = sum(len(pc) for _, pc in below)
    pieces = concat_pieces([t for t, _ in parts], grid)
    covers = Covers(piece_covers=np.concatenate([pc for _, pc in parts]), node=covers.node)
    del parts
    p0, p1 = split.owned_range
    # the table is a copy now: the window's own table is not kept beside it, only its rest
    rest = _rest(split, pieces, covers.piece_covers, n_below)
    return pieces, covers, replace(split, owned_range=(p0 + n_below, p1 + n_below),
                                   window_pieces=None, window_covers=None, rest=rest)
