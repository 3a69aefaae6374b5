"""The manifold discretization of a Problem: grid, pieces, covers and the loaded edges."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .fem.edges import Edges, clip_to_segments, crack_faces, cut_edges
from .fem.ghost import WEAK_COVER, ghost_pairs, updated_weak_covers, weak_covers
from .geometry.covers import (CoverChange, Covers, build_covers, count_parts, part_labels,
                              update_covers)
from .geometry.grid import Grid, grid_covering
from .geometry.pieces import Pieces, Splice, build_pieces, recut, triangles_near
from .geometry.tipnodes import with_tip_nodes
from .problem import Problem


@dataclass(frozen=True)
class Event:
    """What a growth event changed, for reusing the previous assembly: the covers (their
    renumbering, the ones found again, the pieces of their stars) and whether every other
    piece kept its loaded edges (else the assembly must be redone in full)."""

    covers: CoverChange
    edges_kept: bool


@dataclass(frozen=True)
class Discretization:
    grid: Grid
    pieces: Pieces
    covers: Covers
    material: np.ndarray               # (npieces,) material index
    supports: list[Edges]              # per Problem.dirichlet
    loads: list[Edges]                 # per Problem.neumann
    faces: Edges                       # crack faces
    face_crack: np.ndarray             # (nfaces,) crack index of each face
    event: Event | None = None         # set by rediscretize: what changed since ``old``
    ghost: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    # (k, 2) ghost-penalty pairs (weak piece, neighbour): see pmm.fem.ghost
    weak_cover: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))   # (ncovers,)
    # set when the geometry is shared over the ranks (pmm.parallel.geometry): then ``pieces``
    # are this rank's window (with contact, and the face pieces from afar before and after
    # it, in triangle order), ``covers.piece_covers`` hold global cover ids and
    # ``covers.node`` every cover's node; ``event`` is in the global numbering, its star's
    # pieces the rank's
    split: object | None = None

    @property
    def n_dofs(self) -> int:
        return 2 * self.covers.n

    @property
    def n_pieces(self) -> int:
        """Pieces over every rank."""
        return len(self.pieces) if self.split is None else self.split.n_pieces

    def owned_run(self) -> tuple[int, int, int] | None:
        """On a shared geometry: the owned pieces' run and where its last strip starts, the
        only owned pieces with covers above the owned range (``build_layout``'s ``owned``);
        None on one rank."""
        if self.split is None:
            return None
        from .parallel.layout import owned_run
        return owned_run(self.pieces.tri, self.split.owned_range,
                         2 * (self.split.win.r1 - 1) * (self.grid.nx - 1))

    def n_parts(self) -> int:
        """Separate parts of the material (pieces joined through shared covers)."""
        return count_parts(self.covers) if self.split is None else self.split.n_parts

    def piece_parts(self) -> np.ndarray:
        """The part of each (local) piece."""
        if self.split is None:
            return part_labels(self.covers)
        return self.split.cover_part[self.covers.piece_covers[:, 0]]   # a piece's covers' part


def boundary_tolerance(problem: Problem) -> float:
    """How close an edge must be to a boundary segment to lie on it: far below any sliver."""
    xmin, ymin, xmax, ymax = problem.bounds
    return 1e-12 * max(np.hypot(xmax - xmin, ymax - ymin), abs(xmin), abs(xmax), abs(ymin),
                       abs(ymax), problem.h)


def discretize(problem: Problem, comm=None, contact: bool = False) -> Discretization:
    """Cut the grid by the bodies and cracks, find the covers and the loaded edges.

    With ``comm`` (mpi4py) of more than one rank, each rank cuts only its window of the grid
    (pmm.parallel.geometry), cracks included (every rank knows every crack); the covers keep
    the numbering one rank gives. What needs pieces anywhere gathers them: the tips'
    surroundings (pmm.fracture.tips) and, with ``contact``, the pieces along the cracks and
    between bodies (pmm.parallel.geometry.with_contact_pieces), which every rank then holds."""
    grid = with_tip_nodes(grid_covering(problem.bounds, problem.h, problem.origin),
                          problem.bodies, [c.points for c in problem.cracks])
    if comm is not None and comm.size > 1:
        return _distributed(problem, grid, comm, contact)
    pieces = build_pieces(grid, problem.bodies, [c.points for c in problem.cracks])
    return _with_edges(problem, grid, pieces, build_covers(grid, pieces))


def _distributed(problem: Problem, grid: Grid, comm, contact: bool) -> Discretization:
    """The rank's window of the discretization, with the crack faces of its pieces."""
    from .parallel.geometry import distributed_geometry
    cracks = [c.points for c in problem.cracks]
    pieces, covers, split = distributed_geometry(grid, problem.bodies, comm, cracks)
    return _window_edges(problem, grid, pieces, covers, replace(split, contact=contact))


def _distributed_again(problem: Problem, old: Discretization, new_segments: list[np.ndarray],
                       in_place: bool = False) -> tuple[Discretization, dict[str, int]]:
    """``rediscretize`` of a shared discretization: each rank re-cuts its window's triangles
    near the new segments (pmm.parallel.geometry.recut_window); the edges, weak flags and
    ghost-penalty pairs of the window are found again. The ``event`` says what changed in the
    global numbering, for patching the distributed system."""
    from .parallel.recut import recut_shared, recut_shared_contact
    segments = [np.asarray(s, float) for s in new_segments]
    # what the ranks share updated, not built again (with contact, the pieces from afar
    # gathered again)
    if old.split.contact:
        return recut_shared_contact(problem, old, segments)
    return recut_shared(problem, old, segments, in_place)


def _distributed_again_full(problem: Problem, old: Discretization, segments: list[np.ndarray]
                            ) -> tuple[Discretization, dict[str, int]]:
    """The windowed re-cut with what the ranks share built again from the windows (the
    contact pieces gathered anew); the same result as pmm.parallel.recut.recut_shared."""
    from .parallel.geometry import recut_window, table_ids
    pieces, covers, split, stats = recut_window(
        old.grid, old.split, problem.bodies, [c.points for c in problem.cracks], segments)
    disc = _window_edges(problem, pieces.grid, pieces, covers, split)
    change = split.change
    star = table_ids(disc.pieces, split.window_pieces, change.star)
    # the re-cut triangles are among those near the segments
    kept = _carried_edges_kept(old, disc, triangles_near(old.grid,
                                                         np.asarray(segments).reshape(-1, 2, 2)))
    event = Event(CoverChange(change.old_to_new, change.refound, star), kept)
    return replace(disc, event=event, split=replace(disc.split, change=None)), stats


def _carried_edges_kept(old: Discretization, new: Discretization, near: np.ndarray) -> bool:
    """Whether every owned piece away from the re-cut triangles ``near`` kept its supported,
    loaded and crack-face edges (over the ranks): then a patch of the system is exact."""
    def away(disc: Discretization, edges: Edges) -> np.ndarray:
        own = np.zeros(len(disc.pieces), dtype=bool)
        own[disc.split.owned] = True
        sel = own[edges.piece] & ~np.isin(disc.pieces.tri[edges.piece], near)
        return edges.xy[sel]
    same = all(np.array_equal(away(old, a), away(new, b))
               for a, b in zip(old.supports + old.loads + [old.faces],
                               new.supports + new.loads + [new.faces]))
    return new.split.sum(int(not same)) == 0


def _window_edges(problem: Problem, grid: Grid, pieces: Pieces, covers: Covers,
                  split) -> Discretization:
    """The supported, loaded and crack-face edges, weak flags and ghost-penalty pairs of a
    rank's window (pmm.parallel.geometry)."""
    from .parallel.geometry import weak_flags, with_contact_pieces
    comm = split.comm
    cracks = [c.points for c in problem.cracks]
    edges = cut_edges(pieces)
    if split.contact and (cracks or len(problem.bodies) > 1):
        # what contact searches: the faces' pieces, or every cut piece between bodies
        face = (np.flatnonzero(pieces.cut) if len(problem.bodies) > 1 else
                np.unique(crack_faces(edges, cracks, problem.h)[0].piece))
        pieces, covers, split = with_contact_pieces(grid, pieces, covers, split, face)
        edges = cut_edges(pieces)
    tol = boundary_tolerance(problem)
    supports = [clip_to_segments(edges, pieces.body, d.segments, tol) for d in problem.dirichlet]
    loads = [clip_to_segments(edges, pieces.body, n.segments, tol) for n in problem.neumann]
    faces, face_crack = crack_faces(edges, cracks, problem.h)
    # weak covers: the owned ones' flags (their stars are in the window), shared
    lo, hi = int(split.bounds[comm.rank]), int(split.bounds[comm.rank + 1])
    local_weak = _owned_weak(grid, pieces, covers.piece_covers, lo, hi)
    weak = weak_flags(comm, local_weak, np.arange(hi - lo))
    ghost = ghost_pairs(grid, pieces, covers, weak)
    return Discretization(grid, pieces, covers, problem.body_material[pieces.body], supports,
                          loads, faces, face_crack, None, ghost, weak, split)


def rediscretize(problem: Problem, old: Discretization, new_segments: list[np.ndarray],
                 in_place: bool = False) -> tuple[Discretization, dict[str, int]]:
    """The discretization after cracks grew by ``new_segments`` (each (2, 2)): only the
    triangles they touch are re-cut and only the covers of those triangles' nodes re-found.
    Equal to ``discretize(problem)``; also says how much was redone.

    A discretization shared over the ranks is cut again window by window
    (pmm.parallel.geometry.recut_window); its ``event`` is in the global numbering, so the
    distributed system is patched as after a one-rank event.

    ``in_place``: ``old`` is not used again (the static stage drops it), so on the shared
    geometry without contact its tables take the new ones (pmm.parallel.recut.recut_shared):
    no fresh memory per piece. Elsewhere it changes nothing."""
    if old.split is not None:
        return _distributed_again(problem, old, new_segments, in_place)
    pieces, affected, splice = recut(old.grid, old.pieces, problem.bodies,
                                     [c.points for c in problem.cracks], new_segments)
    covers, change = update_covers(pieces.grid, pieces, old.covers, splice, affected)
    stats = {"triangles_recut": len(affected), "pieces_recut": int(splice.count.sum()),
             "covers_refound": len(change.refound)}
    return _with_new_edges(problem, old, pieces, covers, splice, new_segments, change), stats


def _owned_weak(grid: Grid, pieces: Pieces, piece_covers: np.ndarray, lo: int,
                hi: int) -> np.ndarray:
    """Weak flags (hi - lo,) of the covers lo..hi-1, summed as ``weak_covers`` sums them (the
    same pieces in the same order, so the same round-off)."""
    support = np.zeros(hi - lo)
    for k in range(3):
        c = piece_covers[:, k]
        sel = (c >= lo) & (c < hi)
        support += np.bincount(c[sel] - lo, weights=pieces.area[sel], minlength=hi - lo)
    return support < WEAK_COVER * grid.triangle_area


def _with_edges(problem: Problem, grid: Grid, pieces: Pieces, covers: Covers) -> Discretization:
    """Attach the supported, loaded and crack-face edges (only cut pieces have any)."""
    cracks = [c.points for c in problem.cracks]
    edges = cut_edges(pieces)
    tol = boundary_tolerance(problem)
    supports = [clip_to_segments(edges, pieces.body, d.segments, tol) for d in problem.dirichlet]
    loads = [clip_to_segments(edges, pieces.body, n.segments, tol) for n in problem.neumann]
    faces, face_crack = crack_faces(edges, cracks, problem.h)
    weak = weak_covers(grid, pieces, covers)
    return Discretization(grid, pieces, covers, problem.body_material[pieces.body], supports,
                          loads, faces, face_crack, None,
                          ghost_pairs(grid, pieces, covers, weak), weak)


def _with_new_edges(problem: Problem, old: Discretization, pieces: Pieces, covers: Covers,
                    splice: Splice, new_segments: list[np.ndarray],
                    change: CoverChange) -> Discretization:
    """The discretization after a re-cut: the loaded edges spliced (``spliced_edges``), the
    weak flags found again for the re-found covers, the ghost-penalty pairs."""
    supports, loads, faces, face_crack, kept_same = spliced_edges(problem, old, pieces, splice,
                                                                  new_segments)
    grid = pieces.grid
    weak = updated_weak_covers(grid, pieces, covers, old.weak_cover, change.old_to_new,
                               change.refound, change.star)
    return Discretization(grid, pieces, covers, problem.body_material[pieces.body], supports,
                          loads, faces, face_crack, Event(change, kept_same),
                          ghost_pairs(grid, pieces, covers, weak), weak)


def spliced_edges(problem: Problem, old: Discretization, pieces: Pieces, splice: Splice,
                  new_segments: list[np.ndarray]) -> tuple:
    """The loaded edges after a re-cut (``pieces`` and ``splice`` of ``old.pieces``): the old
    ones carried over, except those of the pieces of the triangles near the new segments,
    which are found again (a crack face of a carried piece can only appear within round-off of
    a new segment). Returns (supports, loads, faces, face_crack, whether every carried piece
    whose edges were found again kept them)."""
    grid = old.grid
    near = np.unique(np.concatenate([triangles_near(grid, np.asarray(new_segments, float)
                                                    .reshape(-1, 2, 2)), splice.tris]))
    lo = np.searchsorted(pieces.tri, near, side="left")
    hi = np.searchsorted(pieces.tri, near, side="right")
    redo = np.concatenate([np.arange(a, b) for a, b in zip(lo, hi)] + [np.zeros(0, np.int64)])
    redo = redo[pieces.cut[redo]]
    # old pieces of those triangles (their edges are dropped): the carried ones and the re-cut
    # (from the splice: a re-cut in place has taken the old table)
    ranges = np.stack(splice.old_ranges(near, lo, hi), axis=1)

    def carried(edges: Edges) -> Edges:
        # edges come in piece order; drop the ranges of the old pieces found again
        e0 = np.searchsorted(edges.piece, ranges[:, 0], side="left")
        e1 = np.searchsorted(edges.piece, ranges[:, 1], side="left")
        keep = np.ones(len(edges.piece), dtype=bool)
        for a, b in zip(e0, e1):
            keep[a:b] = False
        return Edges(splice.shift(edges.piece[keep]), edges.xy[keep])

    def merged(a: Edges, b: Edges) -> tuple[Edges, np.ndarray]:
        piece = np.concatenate([a.piece, b.piece])
        order = np.argsort(piece, kind="stable")
        return Edges(piece[order], np.concatenate([a.xy, b.xy])[order]), order

    piece, xy = pieces.edges(only_cut=True, of=redo)
    edges = Edges(piece, xy)
    edges = edges.subset(edges.length > 0)
    tol = boundary_tolerance(problem)
    supports = [merged(carried(old_e), clip_to_segments(edges, pieces.body, d.segments, tol))[0]
                for d, old_e in zip(problem.dirichlet, old.supports)]
    loads = [merged(carried(old_e), clip_to_segments(edges, pieces.body, n.segments, tol))[0]
             for n, old_e in zip(problem.neumann, old.loads)]
    new_faces, new_crack = crack_faces(edges, [c.points for c in problem.cracks], problem.h)
    # carried faces keep their crack ids
    e0 = np.searchsorted(old.faces.piece, ranges[:, 0], side="left")
    e1 = np.searchsorted(old.faces.piece, ranges[:, 1], side="left")
    fkeep = np.ones(len(old.faces.piece), dtype=bool)
    for a, b in zip(e0, e1):
        fkeep[a:b] = False
    kept_faces = Edges(splice.shift(old.faces.piece[fkeep]), old.faces.xy[fkeep])
    faces, order = merged(kept_faces, new_faces)
    face_crack = np.concatenate([old.face_crack[fkeep], new_crack])[order]
    # carried pieces whose edges were found again must have kept them (round-off cases aside):
    # membership by search in the sorted ids and disjoint ranges (no table over all pieces)
    added = (splice.start, splice.start + splice.count)
    carried_redo = redo[~_in_ranges(redo, *added)]
    kept_same = all(
        np.count_nonzero(_in_sorted(new_e.piece, carried_redo))
        == np.count_nonzero(_in_ranges(old_e.piece, ranges[:, 0], ranges[:, 1])
                            & ~_in_ranges(old_e.piece, splice.lo, splice.hi))
        for new_e, old_e in zip(supports + loads + [faces], old.supports + old.loads + [old.faces]))
    return supports, loads, faces, face_crack, kept_same


def _in_ranges(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each of ``x`` lies in one of the ranges [lo, hi) (sorted, disjoint)."""
    k = np.searchsorted(lo, x, side="right") - 1
    return (k >= 0) & (x < np.asarray(hi)[np.maximum(k, 0)]) if len(lo) else np.zeros(
        np.shape(x), dtype=bool)


def _in_sorted(x: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Whether each of ``x`` is one of ``ids`` (sorted)."""
    if not len(ids):
        return np.zeros(np.shape(x), dtype=bool)
    return ids[np.minimum(np.searchsorted(ids, x), len(ids) - 1)] == x
