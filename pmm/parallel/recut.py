"""A growth event on a geometry shared over the ranks, at the cost of what it changes.

Each rank re-cuts its window's triangles that the new segments touch and finds again the covers
of their nodes (pmm.geometry.pieces.recut, pmm.geometry.covers.update_covers, on the window's
own table), as ``recut_window`` does; what the ranks share is then updated, not built again:

- the covers' global numbering: the ranks give the nodes they own whose covers were found
  again, with the new count of each (a few numbers); every rank splices the replicated node
  array and the old-to-new map from them, as one rank's ``update_covers`` does on the whole;
- the rank's table (the window less its outer halo strips) and its owned pieces are runs of
  triangles, found by a search on the triangle ids;
- the loaded and crack-face edges are spliced for the re-cut triangles only
  (pmm.discretize.spliced_edges), the weak flags carried over and found again for the re-found
  covers (each rank its owned ones, gathered);
- the parts (pieces joined through shared covers): a crack only cuts, so a single part stays
  one when the pieces of the re-found nodes' stars are still joined among themselves (every
  path through the changed region goes round it); a rank whose window holds those stars whole
  says so. Otherwise (a cut through, or several parts) they are found again over the windows.

Pure numpy and mpi4py collectives of a few numbers; no Python loop over pieces or covers (the
loops run over the re-cut triangles and re-found nodes).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..geometry.covers import CoverChange, Covers, renumbered, star_pieces, update_covers
from ..geometry.grid import Grid
from ..geometry.pieces import Splice, piece_range, recut, strip_of
from ..geometry.window import node_rows, window_covers
from ..fem.ghost import WEAK_COVER, refound_support


def _strip_start(grid: Grid, strip: int) -> int:
    """The first triangle id of a strip (relative to the grid's first row)."""
    return 2 * int(strip) * (grid.nx - 1)


def _table_splice(splice: Splice, keep: np.ndarray, q0_old: int, q0_new: int, n_old: int,
                  n_new: int) -> Splice:
    """The window's splice restricted to its re-cut triangles ``keep`` (bool) within the rank's
    table (the pieces q0 .. of the window, before and after)."""
    return Splice(splice.tris[keep], splice.lo[keep] - q0_old, splice.hi[keep] - q0_old,
                  splice.count[keep], splice.start[keep] - q0_new, n_old, n_new)


def _star_joined(grid: Grid, pieces, piece_covers: np.ndarray, nodes: np.ndarray) -> bool:
    """Whether the pieces of the stars of ``nodes`` are joined among themselves (through the
    covers they share): one component."""
    star = star_pieces(grid, pieces, nodes)
    if len(star) == 0:
        return True
    cov, inv = np.unique(piece_covers[star].ravel(), return_inverse=True)
    n = len(star)
    rows = np.repeat(np.arange(n), 3)
    graph = coo_matrix((np.ones(3 * n, np.int8), (rows, n + inv.ravel())),
                       shape=(n + len(cov),) * 2)
    return connected_components(graph, directed=False)[0] == 1


def recut_shared(problem, old, segments: list[np.ndarray]):
    """``rediscretize`` of a discretization shared over the ranks without contact pieces (see
    the module's note). Returns (Discretization, stats), equal to pmm.discretize's full
    windowed re-cut."""
    from ..discretize import Discretization, Event, spliced_edges
    from ..fem.ghost import ghost_pairs
    from .geometry import _parts

    grid, split = old.grid, old.split
    comm, win = split.comm, split.win
    cracks = [c.points for c in problem.cracks]
    wp, affected, splice = recut(grid, split.window_pieces, problem.bodies, cracks, segments,
                                 strips=(win.s0, win.s1))
    wcov, change = update_covers(grid, wp, split.window_covers, splice, affected)

    # what each rank gives the others, in one collective: the owned nodes whose covers were
    # found again with their new counts, its owned counts (re-cut triangles and pieces,
    # covers, pieces), whether its carried edges held, and its re-found covers' weak flags
    redo = np.unique(grid.triangle_nodes(affected)) if len(affected) else np.zeros(0, np.int64)
    row = node_rows(grid, redo)
    mine = redo[(row >= win.r0) & (row < win.r1)]
    counts = (np.searchsorted(wcov.node, mine, side="right")
              - np.searchsorted(wcov.node, mine, side="left"))
    on_owned = lambda r: int(np.count_nonzero((r >= win.r0) & (r < win.r1)))  # noqa: E731
    wc = window_covers(grid, wcov, win)
    # the table: the pieces whose covers are all complete (strips [c0, c1 - 1)); the owned
    # ones: strips [r0, r1)
    t0, t1 = (int(np.searchsorted(wp.tri, _strip_start(grid, s))) for s in (win.c0, win.c1 - 1))
    o0, o1 = (int(np.searchsorted(wp.tri, _strip_start(grid, s))) for s in (win.r0, win.r1))
    table = piece_range(wp, t0, t1)
    # the loaded edges of the table, spliced
    q0_old = int(np.searchsorted(split.window_pieces.tri, _strip_start(grid, win.c0)))
    in_table = (splice.tris >= _strip_start(grid, win.c0)) & (
        splice.tris < _strip_start(grid, win.c1 - 1))
    tsplice = _table_splice(splice, in_table, q0_old, t0, len(old.pieces), t1 - t0)
    supports, loads, faces, face_crack, kept = spliced_edges(problem, old, table, tsplice,
                                                             segments)
    # the owned re-found covers' weak flags (every piece of a cover is in its node's star),
    # summed as pmm.fem.ghost.weak_covers sums them
    mine_new = change.refound[(change.refound >= wc.first)
                              & (change.refound < wc.first + wc.n_owned)]
    star = change.star
    support = refound_support(wp, wcov, mine_new, star)
    everyone = comm.allgather((mine, counts, on_owned(strip_of(grid, affected)),
                               on_owned(strip_of(grid, wp.tri[splice.added()])), wc.n_owned,
                               o1 - o0, bool(kept), mine_new - wc.first,
                               support < WEAK_COVER * grid.triangle_area))
    nodes = np.concatenate([e[0] for e in everyone]).astype(np.int64)
    node_counts = np.concatenate([e[1] for e in everyone]).astype(np.int64)
    node, old_to_new, refound, _ = renumbered(old.covers.node, nodes, node_counts)
    stats = {"triangles_recut": sum(e[2] for e in everyone),
             "pieces_recut": sum(e[3] for e in everyone),
             "covers_refound": int(node_counts.sum())}
    bounds = np.concatenate([[0], np.cumsum([e[4] for e in everyone])]).astype(np.int64)
    assert bounds[-1] == len(node)
    offset = int(bounds[comm.rank])
    owned_pieces = np.cumsum([0] + [e[5] for e in everyone])
    n_pieces, p_off = int(owned_pieces[-1]), int(owned_pieces[comm.rank])
    kept = all(e[6] for e in everyone)
    to_global = offset - wc.first           # complete covers: global = local + to_global
    covers = Covers(piece_covers=wcov.piece_covers[t0:t1] + to_global, node=node)
    # weak flags: carried over, the re-found covers' from their owners
    # (the carried covers keep their order: they take every new id but the re-found ones)
    weak = np.zeros(len(node), dtype=bool)
    kept_ids = np.ones(len(node), dtype=bool)
    kept_ids[refound] = False
    weak[kept_ids] = old.weak_cover[old_to_new >= 0]
    for r, e in enumerate(everyone):
        weak[bounds[r] + e[7]] = e[8]

    # the parts: kept when one part stays joined round the re-found nodes, else found again
    rows = node_rows(grid, nodes)
    whole_star = bool(len(nodes) == 0 or (rows.min() - 1 >= win.c0 and rows.max() + 1 < win.c1))
    joined = _star_joined(grid, wp, wcov.piece_covers, nodes) if whole_star else False
    said = [j for w, j in comm.allgather((whole_star, joined)) if w]
    if split.n_parts == 1 and said and said[0]:
        cover_part = np.zeros(len(node), dtype=np.int32)
        part_body = split.part_body
    else:
        cover_part, part_body = _parts(comm, wp, wc.global_ids(offset)[wcov.piece_covers],
                                       np.arange(o0, o1), win, grid, offset, wc.n_owned, p_off,
                                       len(node))

    new_split = replace(split, bounds=bounds, owned_range=(o0 - t0, o1 - t0), n_pieces=n_pieces,
                        piece_offset=p_off, cover_part=cover_part, part_body=part_body,
                        window_pieces=wp, window_covers=wcov, change=None)
    in_t = (star >= t0) & (star < t1)
    event = Event(CoverChange(old_to_new, refound, star[in_t] - t0), kept)
    ghost = ghost_pairs(grid, table, covers, weak)
    return Discretization(grid, table, covers, problem.body_material[table.body], supports,
                          loads, faces, face_crack, event, ghost, weak, new_split), stats
