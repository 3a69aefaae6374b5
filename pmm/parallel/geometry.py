"""Geometry over the ranks: each rank cuts only its window of the grid (pmm.geometry.window).

The node rows are split into contiguous ranges of about equal material (the bodies' width
along each row); rank r cuts its strips and a halo, finds their covers, and numbers them by an
exclusive scan of the owned cover counts, so the numbering is the one a single rank gives. What
needs the whole material is found by small collectives, never by building it: the parts
(pieces joined through shared covers) from each rank's local components joined through the
covers the windows share, the covers' nodes and weak flags (one number per cover), and the
global counts.

Still replicated (one entry per cover, on every rank): the covers' math nodes, their parts and
weak flags, the layout's cover maps. The pieces, their rings, edges and covers are not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..geometry.covers import Covers, build_covers
from ..geometry.fragments import Fragment, fragments_of
from ..geometry.grid import Grid
from ..geometry.pieces import Pieces, build_pieces, piece_range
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

    @property
    def owned(self) -> np.ndarray:
        """(n_owned_pieces,) local ids of the owned pieces."""
        return np.arange(*self.owned_range)

    @property
    def n_parts(self) -> int:
        return len(self.part_body)

    def sum(self, x):
        """The sum over the ranks of a number or array."""
        from mpi4py import MPI
        return self.comm.allreduce(x, op=MPI.SUM)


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


def distributed_geometry(grid: Grid, bodies: list[shapely.Polygon],
                         comm) -> tuple[Pieces, Covers, Split]:
    """This rank's pieces (its window), their covers in the global numbering and the Split.

    The returned Covers has ``piece_covers`` (npieces_local, 3) with global ids and ``node``
    for every cover (replicated), so ``n`` is the global count."""
    rows = split_rows(grid, bodies, comm.size)
    win = window(grid, int(rows[comm.rank]), int(rows[comm.rank + 1]), HALO)
    pieces = build_pieces(grid, bodies, [], strips=(win.s0, win.s1))
    wc = window_covers(grid, build_covers(grid, pieces), win)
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
    pieces = piece_range(pieces, q0, q1)
    covers = Covers(piece_covers=piece_covers[q0:q1], node=node)
    split = Split(comm, win, bounds, (p0, p0 + len(owned)), n_pieces, p_off,
                  cover_part, part_body)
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
    graph = coo_matrix((np.ones(len(p_rows), np.int8), (p_rows, n + cidx)),
                       shape=(n + len(cov),) * 2)
    n_comp, label = connected_components(graph, directed=False)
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
    g = coo_matrix((np.ones(len(same), np.int8), (sk[same], sk[same + 1])), shape=(total, total))
    n_part, part_of_comp = connected_components(g, directed=False)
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

