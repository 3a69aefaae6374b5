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

from ..geometry.covers import (CoverChange, Covers, carried_by_node, renumbered, star_pieces,
                               update_covers)
from ..geometry.grid import Grid
from ..geometry.pieces import (Splice, copy_pieces, copy_with_room, piece_range, recut,
                               rows_for, strip_of)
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
    return one_component(np.repeat(np.arange(n), 3), n + inv.ravel(), n + len(cov))


def one_component(a: np.ndarray, b: np.ndarray, n: int) -> bool:
    """Whether the graph on vertices 0 .. n - 1 with the edges (a[k], b[k]) is connected:
    the edges hook each root onto the lower of the two, the roots' paths are halved until
    every vertex points at its root, until no edge joins two roots (a few rounds on the small
    graphs of an event; no sparse matrix built)."""
    if n <= 1:
        return True
    root = np.arange(n)
    while True:
        ra, rb = root[a], root[b]
        if np.array_equal(ra, rb):
            break
        np.minimum.at(root, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:
            up = root[root]
            if np.array_equal(up, root):
                break
            root = up
    return bool((root == 0).all())


def recut_shared(problem, old, segments: list[np.ndarray], in_place: bool = False):
    """``rediscretize`` of a discretization shared over the ranks without contact pieces (see
    the module's note). Returns (Discretization, stats), equal to pmm.discretize's full
    windowed re-cut. ``in_place``: ``old`` is not used again: its window table, the window's
    covers and the table's global covers take the new ones (pmm.geometry.pieces.Splice.apply),
    so that an event writes no fresh memory per piece."""
    disc, stats, _ = _recut_run(problem, old, segments, in_place)
    return disc, stats


def recut_shared_contact(problem, old, segments: list[np.ndarray]):
    """``rediscretize`` of a shared discretization whose tables hold the pieces contact needs
    from afar (pmm.parallel.geometry.with_contact_pieces): the window's run is re-cut and what
    the ranks share updated as without contact (``recut_shared``, on the old table's run and
    its edges); the pieces from afar are then gathered again (O(crack length) pieces) and
    only their edges found, those of the run carried over. Returns (Discretization, stats),
    equal to pmm.discretize's full windowed re-cut with contact."""
    from ..discretize import Event, boundary_tolerance
    from ..fem.edges import Edges, clip_to_segments, crack_faces
    from ..fem.ghost import ghost_pairs
    from .geometry import table_ids, with_contact_pieces

    disc, stats, window_star = _recut_run(problem, _old_run(old), segments)
    split = disc.split
    cracks = [c.points for c in problem.cracks]
    if not (cracks or len(problem.bodies) > 1):
        return disc, stats
    face = (np.flatnonzero(disc.pieces.cut) if len(problem.bodies) > 1
            else np.unique(disc.faces.piece))
    pieces, covers, big = with_contact_pieces(disc.grid, disc.pieces, disc.covers, split, face)
    n_below = big.owned_range[0] - split.owned_range[0]
    n_run = len(disc.pieces)
    # the edges: the run's carried over (shifted), those of the pieces from afar found
    afar = np.concatenate([np.arange(n_below), np.arange(n_below + n_run, len(pieces))])
    afar = afar[pieces.cut[afar]]
    piece, xy = pieces.edges(only_cut=True, of=afar)
    edges = Edges(piece, xy)
    edges = edges.subset(edges.length > 0)
    tol = boundary_tolerance(problem)

    def joined(run_edges: Edges, found: Edges) -> Edges:
        lo = found.piece < n_below
        return Edges.concat([found.subset(lo), Edges(run_edges.piece + n_below, run_edges.xy),
                             found.subset(~lo)])

    supports = [joined(e, clip_to_segments(edges, pieces.body, d.segments, tol))
                for d, e in zip(problem.dirichlet, disc.supports)]
    loads = [joined(e, clip_to_segments(edges, pieces.body, n.segments, tol))
             for n, e in zip(problem.neumann, disc.loads)]
    found, found_crack = crack_faces(edges, cracks, problem.h)
    lo = found.piece < n_below
    faces = joined(disc.faces, found)
    face_crack = np.concatenate([found_crack[lo], disc.face_crack, found_crack[~lo]])
    star = table_ids(pieces, split.window_pieces, window_star)
    event = Event(replace(disc.event.covers, star=star), disc.event.edges_kept)
    ghost = ghost_pairs(disc.grid, pieces, covers, disc.weak_cover)
    return replace(disc, pieces=pieces, covers=covers,
                   material=problem.body_material[pieces.body], supports=supports, loads=loads,
                   faces=faces, face_crack=face_crack, event=event, ghost=ghost,
                   split=big), stats


def copied(disc):
    """A copy of a shared discretization without contact pieces that an in-place re-cut
    (``recut_shared(..., in_place=True)``) may take while ``disc`` stays as it is: its window
    table, window covers and table covers copied with their room, the table views of the
    copied window table."""
    split = disc.split
    wp = copy_pieces(split.window_pieces)
    tri = disc.pieces.tri
    q0 = (tri.ctypes.data - split.window_pieces.tri.ctypes.data) // tri.itemsize if len(tri) else 0
    wcov = Covers(piece_covers=copy_with_room(split.window_covers.piece_covers),
                  node=split.window_covers.node)
    return replace(disc, pieces=piece_range(wp, q0, q0 + len(disc.pieces)),
                   covers=Covers(piece_covers=copy_with_room(disc.covers.piece_covers),
                                 node=disc.covers.node),
                   split=replace(split, window_pieces=wp, window_covers=wcov))


def _old_run(old):
    """A shared discretization with contact's pieces from afar restricted to its window's run
    of known pieces (edges and covers too), its Split holding the window's own table again:
    what the re-cut without contact takes."""
    from ..fem.edges import Edges
    split = old.split
    if split.rest is None:
        return old
    a, b = split.rest.start, split.rest.start + split.rest.n

    def on_run(e):
        sel = (e.piece >= a) & (e.piece < b)
        return Edges(e.piece[sel] - a, e.xy[sel]), sel

    faces, in_run = on_run(old.faces)
    wp, wc = split.window_table()
    p0, p1 = split.owned_range
    return replace(old, pieces=piece_range(old.pieces, a, b),
                   covers=Covers(piece_covers=old.covers.piece_covers[a:b], node=old.covers.node),
                   material=old.material[a:b], supports=[on_run(e)[0] for e in old.supports],
                   loads=[on_run(e)[0] for e in old.loads], faces=faces,
                   face_crack=old.face_crack[in_run],
                   split=replace(split, owned_range=(p0 - a, p1 - a), window_pieces=wp,
                                 window_covers=wc, rest=None))


def _recut_run(problem, old, segments: list[np.ndarray], in_place: bool = False):
    """recut_shared, also returning the star of the event in the window's own table."""
    from ..discretize import Discretization, Event, spliced_edges
    from ..fem.ghost import ghost_pairs
    from .geometry import _parts

    grid, split = old.grid, old.split
    comm, win = split.comm, split.win
    cracks = [c.points for c in problem.cracks]
    # read from the old window table before a re-cut in place takes it
    q0_old = int(np.searchsorted(split.window_pieces.tri, _strip_start(grid, win.c0)))
    wp, affected, splice = recut(grid, split.window_pieces, problem.bodies, cracks, segments,
                                 strips=(win.s0, win.s1), in_place=in_place)
    grid = wp.grid                          # the tips' nodes placed anew
    wcov, change = update_covers(grid, wp, split.window_covers, splice, affected, in_place)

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
    # whether one part stays one round the re-found nodes, said by a rank whose window holds
    # their stars whole: its own re-found nodes are then all of them, which it gives too
    rows = node_rows(grid, redo)
    whole_star = bool(len(redo) == 0 or (rows.min() - 1 >= win.c0 and rows.max() + 1 < win.c1))
    joined = (_star_joined(grid, wp, wcov.piece_covers, redo)
              if whole_star and split.n_parts == 1 else False)
    everyone = comm.allgather((mine, counts, on_owned(strip_of(grid, affected)),
                               on_owned(strip_of(grid, wp.tri[splice.added()])), wc.n_owned,
                               o1 - o0, bool(kept), mine_new - wc.first,
                               support < WEAK_COVER * grid.triangle_area,
                               (whole_star, joined, redo)))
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
    table_covers = rows_for(old.covers.piece_covers, t1 - t0, in_place)
    np.add(wcov.piece_covers[t0:t1], to_global, out=table_covers)
    covers = Covers(piece_covers=table_covers, node=node)
    # weak flags: carried over, the re-found covers' from their owners
    # (the carried covers keep their order: they take every new id but the re-found ones)
    weak = carried_by_node(old.weak_cover, old.covers.node, nodes, node_counts, False)
    for r, e in enumerate(everyone):
        weak[bounds[r] + e[7]] = e[8]

    # the parts: kept when one part stays joined round the re-found nodes, else found again
    said = [j for w, j, r in (e[9] for e in everyone) if w and np.array_equal(r, nodes)]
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
                          loads, faces, face_crack, event, ghost, weak, new_split), stats, star
