"""The distributed static system after a growth event, patched instead of assembled again.

Each rank keeps its owned rows of the assembled matrix as PETSc keeps them (the diagonal block
with local columns, the off-diagonal block with global ones) and its part of the right-hand side
(``OwnedRows``). An event renumbers the covers (``old_to_new``: monotone, -1 for the covers found
again) and moves the ownership ranges with the new count. The rows further than the band (the
widest element, in cover ids) from the ranges' ends and from the covers found again have only
diagonal-block entries, all shifted with their row: they are copied in a few long runs, one
offset added to each run's columns. Of the rows within the band, those with only diagonal-block
entries, none on a cover found again and all within the new range are moved too, in runs whose
columns are renumbered through the map where they shift unevenly (a row whose columns straddle
the covers found again). The others (the rows coupled to the event's covers, those with
off-diagonal entries near the ends, and the few that changed rank, sent by their old owner)
are built again: blocks between two unchanged covers keep their values (the same elements gave
them), blocks on a cover the event changed are the sums of the elements given, and room is made
(zeros) for new couplings. The ranks exchange rows only when one changes rank, which every rank
decides alike from the replicated map and the ranks' ranges (never on a geometry shared over
the ranks, whose ranges follow the ranks' strips): then one collective per patch, the failure
agreement. The matrix is made on these arrays as they are (no preallocation pass, no
insertion). The element contributions come from the caller (numpy only).

When the previous system is not used again (the static stage drops it), the event writes the
new rows into its arrays (``in_place``): the longest run stays where it is, the others are
moved in memory, and the arrays keep some room at both ends for the next events. A failure on
any rank raises the same ``PatchError`` on every rank.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Callable

import numpy as np
from petsc4py import PETSc
from scipy.sparse import csr_matrix

from .layout import cover_ranges
from .petsc import BS, element_dofs


@dataclass
class OwnedRows:
    """A rank's owned rows of the assembled system, covers [lo, hi) (scalar rows BS * (hi - lo)),
    split as PETSc keeps them: the diagonal block (columns local to the range) and the
    off-diagonal one (global columns), each CSR with sorted columns, and the right-hand side.
    ``band``: no entry joins two covers further apart, but those of the wide couplings
    (``wide_covers``, built again at every event); the rows far from the range's ends have no
    off-diagonal entries. ``d_idx`` and ``d_val`` may be views, from ``room_at`` on, of
    longer arrays (``room_idx``, ``room_val``), so that a later event can patch them in place."""

    lo: int
    hi: int
    d_ptr: np.ndarray
    d_idx: np.ndarray
    d_val: np.ndarray
    o_ptr: np.ndarray
    o_idx: np.ndarray
    o_val: np.ndarray
    rhs: np.ndarray
    band: int
    room_idx: np.ndarray | None = None
    room_val: np.ndarray | None = None
    room_at: int = 0
    moved: tuple = ()      # the event's runs (new from, to; old from, to) of owned covers
    bounds: np.ndarray | None = None    # every rank's cover range (size + 1,), when known
    shared: list | None = None      # every rank's ``share(rows)`` (patch_rows), rank order

    def buffers(self) -> tuple[np.ndarray, np.ndarray]:
        """The arrays the diagonal block's columns and values sit at the start of."""
        return (self.d_idx if self.room_idx is None else self.room_idx,
                self.d_val if self.room_val is None else self.room_val)

    def copy(self) -> OwnedRows:
        """A deep copy (with the same spare room)."""
        idx, val = (b.copy() for b in self.buffers())
        a, b = self.room_at, self.room_at + len(self.d_idx)
        return OwnedRows(self.lo, self.hi, self.d_ptr.copy(), idx[a:b], val[a:b],
                         self.o_ptr.copy(), self.o_idx.copy(), self.o_val.copy(),
                         self.rhs.copy(), self.band, idx, val, a, self.moved, self.bounds)

    def csr(self, n_covers: int) -> csr_matrix:
        """The rows with global columns (to compare systems)."""
        n = len(self.d_ptr) - 1
        r = np.arange(n)
        rows = np.concatenate([np.repeat(r, np.diff(self.d_ptr)),
                               np.repeat(r, np.diff(self.o_ptr))])
        cols = np.concatenate([self.d_idx.astype(np.int64) + BS * self.lo, self.o_idx])
        return csr_matrix((np.concatenate([self.d_val, self.o_val]), (rows, cols)),
                          shape=(n, BS * n_covers))


def split_rows(lo: int, hi: int, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
               rhs: np.ndarray, band: int) -> OwnedRows:
    """OwnedRows of rows in CSR with global columns (sorted in each row). The off-diagonal
    entries are few (rows near the range's ends): the diagonal block is the rest, kept in the
    long stretches between them."""
    c0, c1 = BS * lo, BS * hi
    opos = np.flatnonzero((indices < c0) | (indices >= c1))
    o_cnt = np.bincount(np.searchsorted(indptr, opos, side="right") - 1,
                        minlength=len(indptr) - 1)
    o_ptr = np.concatenate([[0], np.cumsum(o_cnt)]).astype(PETSc.IntType)
    d_ptr = (np.asarray(indptr) - o_ptr).astype(PETSc.IntType)
    brk = np.flatnonzero(np.diff(opos) > 1) + 1       # runs of consecutive off entries
    starts = np.concatenate([opos[:1], opos[brk]])
    ends = np.concatenate([opos[brk - 1] + 1, opos[-1:] + 1])
    keep_a = np.concatenate([[0], ends])
    keep_b = np.concatenate([starts, [len(indices)]])
    d_idx = np.concatenate([indices[a:b] for a, b in zip(keep_a, keep_b)]).astype(PETSc.IntType)
    d_idx -= c0
    d_val = np.concatenate([data[a:b] for a, b in zip(keep_a, keep_b)])
    return OwnedRows(lo, hi, d_ptr, d_idx, d_val, o_ptr, indices[opos].astype(PETSc.IntType),
                     data[opos], rhs, band)


def owned_rows(A: PETSc.Mat, b: PETSc.Vec, band: int) -> OwnedRows:
    """The owned rows of an assembled matrix and vector (copies; one pass over the entries)."""
    lo, hi = (r // BS for r in A.getOwnershipRange())
    indptr, indices, data = A.getValuesCSR()
    rows = split_rows(lo, hi, indptr, indices, data, b.getArray(readonly=True).copy(), band)
    rows.bounds = np.asarray(A.getOwnershipRanges(), dtype=np.int64) // BS
    return rows


def serial_rows(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, rhs: np.ndarray,
                band: int, room: tuple | None = None) -> OwnedRows:
    """OwnedRows of a one-rank system's CSR and right-hand side (shared, no copy). ``room``:
    (indices', data', offset) when ``indices`` and ``data`` are views into those longer arrays
    from offset on (pmm.parallel.pattern.scalar_csr), which an event then patches in place."""
    n = (len(indptr) - 1) // BS
    empty = np.zeros(len(indptr), PETSc.IntType)
    idx = indices.astype(PETSc.IntType, copy=False)
    extra = {}
    if room is not None and idx is indices and room[0].dtype == idx.dtype:
        extra = dict(room_idx=room[0], room_val=room[1], room_at=int(room[2]))
    return OwnedRows(0, n, indptr.astype(PETSc.IntType, copy=False), idx, data, empty,
                     np.zeros(0, PETSc.IntType), np.zeros(0), rhs, band, **extra,
                     bounds=np.array([0, n], dtype=np.int64))


def cover_band(*elements: np.ndarray) -> int:
    """The largest cover-id span of any element (rows of global covers)."""
    return max((int((e.max(axis=1) - e.min(axis=1)).max()) for e in elements if len(e)),
               default=0)


def wide_covers(groups: np.ndarray, band: int) -> np.ndarray:
    """The covers of the groups (m, k) that span more than ``band`` cover ids (a ghost-penalty
    pair across two rows of the grid): an event builds their rows again, so that the band
    of the other rows stays that of a piece."""
    if not len(groups):
        return np.zeros(0, np.int64)
    return np.unique(groups[groups.max(axis=1) - groups.min(axis=1) > band])


@dataclass(frozen=True)
class EventChange:
    """What the event did to the covers, and the new entries it brings (global new ids)."""

    old_to_new: np.ndarray          # (old ncovers,) new id, -1: found again
    n_covers: int                   # the new count
    redo: np.ndarray                # (ncovers,) bool: the blocks on these covers are summed anew
    touched: np.ndarray             # covers whose rows are built again (the redo ones included)
    rows: np.ndarray                # entries on a redo cover: global dofs and values
    cols: np.ndarray
    vals: np.ndarray
    f_dofs: np.ndarray              # right-hand side entries on re-found covers
    f_vals: np.ndarray
    room: np.ndarray                # (m, k) cover groups whose blocks must be in the pattern
    band: int                       # the largest cover span of the new system's elements
    refound: np.ndarray             # new ids of the covers found again


def event_change(old_to_new: np.ndarray, n_covers: int, refound: np.ndarray, redo: np.ndarray,
                 elements: list[tuple[np.ndarray, np.ndarray]], f_covers: np.ndarray,
                 fe: np.ndarray, band: int, room: np.ndarray | None = None,
                 also: np.ndarray | None = None) -> EventChange:
    """The change: the covers found again (``refound``, new ids) take the sums of the vectors fe
    (q, 2k) on (q, k) covers; every block on a ``redo`` cover (the re-found ones and those whose
    couplings changed) takes the sums of the ``elements`` [(covers (m, k), matrices
    (m, 2k, 2k)), ...], which must hold every element on those covers. ``room``: groups of covers
    (contact couplings) to make room for; ``also``: more covers whose rows are built again
    (those that held room for couplings that may have gone)."""
    is_redo = np.zeros(n_covers, dtype=bool)
    is_redo[redo] = True
    is_new = np.zeros(n_covers, dtype=bool)
    is_new[refound] = True
    rows, cols, vals, covers = [], [], [], [np.asarray(redo).ravel()]
    for ec, Ke in elements:
        dofs = element_dofs(ec)
        r = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
        c = np.tile(dofs, (1, dofs.shape[1])).ravel()
        sel = is_redo[r // BS] | is_redo[c // BS]
        rows.append(r[sel])
        cols.append(c[sel])
        vals.append(Ke.reshape(-1)[sel])
        covers.append(ec.ravel())
    fd = element_dofs(f_covers).ravel()
    fsel = is_new[fd // BS]
    room = np.zeros((0, 6), np.int64) if room is None else room
    also = np.zeros(0, np.int64) if also is None else np.asarray(also).ravel()
    touched = np.unique(np.concatenate(covers + [room.ravel(), also]))
    return EventChange(old_to_new, n_covers, is_redo, touched, np.concatenate(rows),
                       np.concatenate(cols), np.concatenate(vals), fd[fsel],
                       fe.reshape(-1)[fsel], room, band, np.asarray(refound, np.int64))


class PatchError(RuntimeError):
    """A patched system's invariant does not hold (raised on every rank alike)."""


def _departures(old: OwnedRows, old_to_new: np.ndarray, bounds: np.ndarray, rank: int,
                size: int) -> tuple[tuple[int, int], list]:
    """Which old rows stay on this rank (a range s..e of its old covers; the gone covers among
    them are marked -1 by the map), and per rank the rows of kept covers that go there (the
    few whose owner changed with the ranges): (new ids, row lengths, global columns (old
    numbering), values, rhs), or None."""
    if size == 1:
        return (0, old.hi - old.lo), [None]
    new = old_to_new[old.lo:old.hi]
    kept = _Kept(new, 0)
    # the kept rows that go to rank r are those at positions edges[r] .. edges[r + 1] - 1
    edges = np.searchsorted(kept.top, bounds, side="left")
    a, b = int(edges[rank]), int(edges[rank + 1])
    own = (a, kept.last_at(b) + 1) if a < b else (0, 0)
    out = [None] * size
    for r in range(size):
        if r != rank and edges[r] < edges[r + 1]:
            c = np.flatnonzero(new[edges[r]:edges[r + 1]] >= 0) + edges[r]
            ln, cols, vals = _rows_at(old, c)
            out[r] = (new[c], ln, cols, vals, old.rhs[_dofs(c)])
    return own, out


class _Kept:
    """The new ids ``ids`` of a run of old rows (from position ``s0``): increasing where the
    cover is kept, -1 where it is gone (old_to_new is monotone). Searched through their
    running maximum (one pass) instead of compacted arrays of the kept ones."""

    def __init__(self, ids: np.ndarray, s0: int):
        self.ids, self.s0 = ids, s0
        self.top = np.maximum.accumulate(ids) if len(ids) else ids

    def position(self, new_ids):
        """Old positions (from s0) where the new ids are kept, if they are (``kept``)."""
        at = np.minimum(np.searchsorted(self.top, new_ids), max(len(self.ids) - 1, 0))
        return at + self.s0

    def kept(self, new_ids, at) -> np.ndarray:
        """Whether the new ids are kept at the positions ``position`` gave."""
        if not len(self.ids):
            return np.zeros(np.shape(new_ids), dtype=bool)
        return self.ids[np.asarray(at) - self.s0] == new_ids

    def last_at(self, b: int) -> int:
        """The position (from 0) of the last kept row before position ``b``, which must
        have one: where the running maximum took its value."""
        return int(np.searchsorted(self.top, self.top[b - 1], side="left"))

    def span(self) -> tuple[int, int] | None:
        """The lowest and highest kept new id, None when none is kept."""
        if not len(self.ids) or self.top[-1] < 0:
            return None
        return int(self.top[np.searchsorted(self.top, 0)]), int(self.top[-1])


def _message(failed: Exception | None) -> str | None:
    return None if failed is None else (
        f"patching the system after a growth event failed: {type(failed).__name__}: {failed}")


def _raise_first(problems: list, failed: Exception | None) -> None:
    """Raise the first failed rank's error (``problems``: each rank's message or None) on
    every rank, so that a check failing on one rank leaves no other waiting in the next
    collective."""
    first = next(((r, p) for r, p in enumerate(problems) if p), None)
    if first is not None:
        where = f" (rank {first[0]} of {len(problems)})" if len(problems) > 1 else ""
        raise PatchError(first[1] + where) from failed


def patch_rows(old: OwnedRows, change: EventChange, comm: PETSc.Comm,
               in_place: bool = False, bounds: np.ndarray | None = None,
               share: Callable[[OwnedRows], object] | None = None) -> OwnedRows:
    """This rank's owned rows after the event (new numbering, new ranges: ``bounds``, the
    ranks' cover ranges of a geometry shared over them, else equal ranges).

    Rows further than the band from the ranges' ends and from the covers found again hold only
    diagonal-block entries whose columns all shift with their row: they are moved in a few
    long runs, each with one offset added to its columns; rows within the band that can be
    moved too are, their columns renumbered where they shift unevenly. The others (the
    event's, those with off-diagonal entries, those that changed rank) are built again through
    a small sparse sum. Rows are exchanged only when some change rank.

    ``in_place``: ``old`` is not used again (nor a matrix made on its arrays), so its arrays
    take the new rows when they have room: the runs that keep their place and their columns
    (all rows before the event on one rank) cost nothing, the others are moved in memory.
    Otherwise new arrays are made, with spare room for the next events.

    ``share(rows)``: a small value of the patched rows that every rank needs from every other
    (the rigid-body moments of the owned covers), gathered with the failure agreement, so that
    it takes no collective of its own: ``rows.shared``, in rank order."""
    mpi = comm.tompi4py()
    bounds = (cover_ranges(change.n_covers, mpi.size) if bounds is None
              else np.asarray(bounds))
    # whether any rank's rows go to another: the same answer on every rank (from the
    # replicated map and ranges); if none does, the rows need no exchange
    exchange = mpi.size > 1 and (old.bounds is None or _rows_change_rank(
        change.old_to_new, old.bounds, bounds))
    failed = None
    try:
        own, out = _departures(old, change.old_to_new, bounds, mpi.rank, mpi.size)
        if not exchange and any(rows is not None for rows in out):
            raise PatchError("rows change rank where the ranges say none does")
    except Exception as exc:  # noqa: BLE001 - agreed on below, raised on every rank
        own, out, failed = (0, 0), [None] * mpi.size, exc
    received = []
    if exchange:        # the rows that change rank, with each rank's failure if any
        got = mpi.alltoall([(_message(failed), rows) for rows in out])
        _raise_first([p for p, _ in got], failed)
        received = [rows for _, rows in got if rows is not None]
    rows, mine = None, None
    if failed is None:
        try:
            rows = _patched(old, change, in_place, bounds, mpi.rank, own, received)
            mine = share(rows) if share is not None else None
        except Exception as exc:  # noqa: BLE001
            failed = exc
    got = (mpi.allgather((_message(failed), mine)) if mpi.size > 1
           else [(_message(failed), mine)])
    _raise_first([message for message, _ in got], failed)
    if share is not None:
        rows.shared = [value for _, value in got]
    return rows


def _rows_change_rank(old_to_new: np.ndarray, old_bounds: np.ndarray,
                      bounds: np.ndarray) -> bool:
    """Whether a kept cover's new owner differs from its old one, with the ranks' old and new
    cover ranges: the map is monotone on the kept covers, so each old range's first and last
    kept covers tell."""
    for r in range(len(bounds) - 1):
        a, b = int(old_bounds[r]), int(old_bounds[r + 1])
        kept = _first_kept(old_to_new, a, b), _first_kept(old_to_new[::-1], len(old_to_new) - b,
                                                          len(old_to_new) - a)
        if kept[0] is None:
            continue
        if kept[0] < bounds[r] or kept[1] >= bounds[r + 1]:
            return True
    return False


def _first_kept(old_to_new: np.ndarray, a: int, b: int) -> int | None:
    """The new id of the first kept cover among old_to_new[a:b] (None: all gone or empty);
    the gone covers come in short runs, so the slices looked at stay short."""
    step = 64
    while a < b:
        part = old_to_new[a:min(a + step, b)]
        hit = np.flatnonzero(part >= 0)
        if len(hit):
            return int(part[hit[0]])
        a += step
        step *= 4
    return None


def _patched(old: OwnedRows, change: EventChange, in_place: bool, bounds: np.ndarray,
             rank: int, own_range: tuple[int, int], received: list) -> OwnedRows:
    """patch_rows on this rank, once the rows that change rank have come."""
    N, N_old = change.n_covers, len(change.old_to_new)
    o2n = change.old_to_new
    lo, hi = int(bounds[rank]), int(bounds[rank + 1])
    m = hi - lo
    s0, s1 = own_range
    band = max(change.band, old.band + abs(N - N_old))

    ids = o2n[old.lo + s0:old.lo + s1]             # the own old rows' new ids (-1: gone)
    kept = _Kept(ids, s0)
    touched = np.zeros(m, dtype=bool)
    t = change.touched
    touched[t[(t >= lo) & (t < hi)] - lo] = True
    # the rows that may not be moved as they are: near the ends of the new range and of the
    # old one, and near the covers found again; of those, the ones that cannot are built again
    gone = np.flatnonzero(o2n < 0)
    own_a, own_b = old.lo + s0, old.lo + s1        # the own old rows, old global ids
    near = []                                       # old global ids
    if lo > 0:
        near.append(_old_of_new(np.arange(lo, min(lo + band, hi)), kept, old.lo))
    if hi < N:
        near.append(_old_of_new(np.arange(max(hi - band, lo), hi), kept, old.lo))
    if old.lo > 0:
        near.append(np.arange(old.lo, old.lo + band))
    if old.hi < N_old:
        near.append(np.arange(old.hi - band, old.hi))
    if len(gone):
        cut = np.flatnonzero(np.diff(gone) > 1) + 1
        for g0, g1 in zip(gone[np.concatenate([[0], cut])], gone[np.concatenate([cut - 1, [-1]])]):
            near.append(np.arange(int(g0) - band, int(g1) + band + 1))
    near = np.unique(np.concatenate(near)) if near else np.zeros(0, np.int64)
    near = near[(near >= own_a) & (near < own_b)]
    near = near[o2n[near] >= 0]
    movable, uniform = _movable(old, near - old.lo, o2n, gone, lo, hi)
    touched[o2n[near[~movable]] - lo] = True
    remap = np.zeros(m, dtype=bool)                 # moved with their columns renumbered
    remap[o2n[near[movable & ~uniform]] - lo] = True
    for r_ids, *_ in received:
        touched[r_ids - lo] = True
    # the new ids of the own kept rows: those between the lowest and the highest of them but
    # the re-found ones (the map is monotone and takes every other new id)
    own = np.zeros(m, dtype=bool)
    span = kept.span()
    if span is not None:
        own[span[0] - lo:span[1] + 1 - lo] = True
        r = change.refound
        own[r[(r >= span[0]) & (r <= span[1])] - lo] = False
    copy = own & ~touched

    # rows built again: kept entries of touched rows, the rows that came, the star, the room
    rows = change.rows - BS * lo
    mine = (rows >= 0) & (rows < BS * m)
    room_r, room_c = _room(change.room, lo, hi)
    parts_r, parts_c = [rows[mine], room_r], [change.cols[mine], room_c]
    parts_v = [change.vals[mine], np.zeros(len(room_r))]
    rhs = np.zeros(BS * m)
    t_own = np.flatnonzero(own & touched)           # touched rows with old rows here
    t_pos = kept.position(t_own + lo)
    came = [(t_own + lo, *_rows_at(old, t_pos), old.rhs[_dofs(t_pos)])] + received
    for r_ids, ln, cols, vals, r_rhs in came:
        c_new = _renumbered(cols, o2n)
        ok = c_new >= 0
        ok[ok] = ~change.redo[c_new[ok] // BS]            # those blocks are summed anew
        ok &= np.repeat(~change.redo[np.repeat(r_ids, BS)], ln)
        parts_r.append(np.repeat(_dofs(r_ids - lo), ln)[ok])
        parts_c.append(c_new[ok])
        parts_v.append(vals[ok])
        rhs[_dofs(r_ids - lo)] = r_rhs
    s_row, s_col, s_val = _summed(np.concatenate(parts_r), np.concatenate(parts_c),
                                  np.concatenate(parts_v), BS * N)
    sd = (s_col >= BS * lo) & (s_col < BS * hi)
    d_rows, o_rows = s_row[sd], s_row[~sd]          # sorted

    # the moved rows: runs of consecutive covers, consecutive in the old rows too, each
    # shifted by one offset or (``remap``) renumbered
    state = copy.astype(np.int8)
    state[copy & remap] = 2
    edge = np.flatnonzero(np.diff(np.concatenate([[0], state, [0]]).astype(np.int8)))
    runs, renumber = [], []
    for c_a, c_b in zip(edge[:-1], edge[1:]):
        if not state[c_a]:
            continue
        p_a = int(kept.position(c_a + lo))
        p_b = p_a + int(c_b - c_a)
        last = int(kept.position(c_b - 1 + lo))
        if (not kept.kept(c_b - 1 + lo, last) or last != p_b - 1
                or old.o_ptr[BS * p_a] != old.o_ptr[BS * p_b]):
            raise PatchError("a copied run is not whole or has off-diagonal entries")
        runs.append((int(c_a), int(c_b), p_a, p_b))
        renumber.append(state[c_a] == 2)
    # the row pointers stretch by stretch: a run's are its old ones shifted (no off-diagonal
    # entries), the rows between runs are all built again (few: their entries are counted)
    d_ptr = np.empty(BS * m + 1, dtype=PETSc.IntType)
    o_ptr = np.empty(BS * m + 1, dtype=PETSc.IntType)
    d_ptr[0] = o_ptr[0] = 0
    n_built, at = np.zeros(2, np.int64), 0
    for c_a, c_b, p_a, p_b in runs + [(m, m, 0, 0)]:
        r0, r1 = BS * at, BS * c_a
        if r0 < r1:
            if not touched[at:c_a].all():
                raise PatchError("a row is neither moved nor built again")
            q = np.arange(r0, r1 + 1)
            for ptr, rows_k, k in ((d_ptr, d_rows, 0), (o_ptr, o_rows, 1)):
                below = np.searchsorted(rows_k, q)
                ptr[r0 + 1:r1 + 1] = ptr[r0] + below[1:] - below[0]
                n_built[k] += below[-1] - below[0]
        r0, r1 = BS * c_a, BS * c_b
        if r0 < r1:
            src = old.d_ptr[BS * p_a:BS * p_b + 1]
            np.add(src[1:], d_ptr[r0] - src[0], out=d_ptr[r0 + 1:r1 + 1])
            o_ptr[r0 + 1:r1 + 1] = o_ptr[r0]
            rhs[r0:r1] = old.rhs[BS * p_a:BS * p_b]
        at = c_b
    if n_built[0] != len(d_rows) or n_built[1] != len(o_rows):
        raise PatchError("an entry built again is in a moved row")
    nnz = int(d_ptr[-1])
    moves = [(int(old.d_ptr[BS * p_a]), int(old.d_ptr[BS * p_b]), int(d_ptr[BS * c_a]),
              None if again else BS * (c_a - p_a))        # old from, to; new from; shift
             for (c_a, c_b, p_a, p_b), again in zip(runs, renumber)]

    def renumbered_local(cols: np.ndarray) -> np.ndarray:   # old local columns -> new local
        c = cols.astype(np.int64)
        return (BS * (o2n[c // BS + old.lo] - lo) + c % BS).astype(PETSc.IntType)

    room_idx, room_val = old.buffers()
    if in_place and len(room_idx) >= nnz:
        # the new rows start where the longest run stays put (if they fit there)
        o0, o1, d0, _ = max(moves, key=lambda mv: mv[1] - mv[0], default=(0, 0, 0, 0))
        start = min(max(old.room_at + o0 - d0, 0), len(room_idx) - nnz)
        _move_in_place(room_idx, room_val, [(old.room_at + o0, old.room_at + o1, start + d0, k)
                                            for o0, o1, d0, k in moves], renumbered_local)
    else:       # new arrays, with room before and after for the next events
        spare = nnz // 128 + 1024
        start = spare
        room_idx = np.empty(nnz + 2 * spare, dtype=PETSc.IntType)
        room_val = np.empty(len(room_idx), dtype=PETSc.ScalarType)
        for o0, o1, d0, k in moves:
            if k is None:
                room_idx[start + d0:start + d0 + o1 - o0] = renumbered_local(old.d_idx[o0:o1])
            else:
                np.add(old.d_idx[o0:o1], k, out=room_idx[start + d0:start + d0 + o1 - o0])
            room_val[start + d0:start + d0 + o1 - o0] = old.d_val[o0:o1]
    d_idx, d_val = room_idx[start:start + nnz], room_val[start:start + nnz]
    dst = d_ptr[d_rows] + np.arange(len(d_rows)) - np.searchsorted(d_rows, d_rows)
    d_idx[dst] = s_col[sd] - BS * lo
    d_val[dst] = s_val[sd]
    fd = change.f_dofs - BS * lo
    fm = (fd >= 0) & (fd < BS * m)
    np.add.at(rhs, fd[fm], change.f_vals[fm])
    return OwnedRows(lo, hi, d_ptr, d_idx, d_val, o_ptr, s_col[~sd].astype(PETSc.IntType),
                     s_val[~sd], rhs, band, room_idx, room_val, start, tuple(runs),
                     np.asarray(bounds, dtype=np.int64))


def _old_of_new(new_ids: np.ndarray, kept: _Kept, old_lo: int) -> np.ndarray:
    """The old global ids of those of ``new_ids`` that are own kept covers."""
    at = kept.position(new_ids)
    return at[kept.kept(new_ids, at)] + old_lo


def _movable(old: OwnedRows, pos: np.ndarray, o2n: np.ndarray, gone: np.ndarray, lo: int,
             hi: int) -> tuple[np.ndarray, np.ndarray]:
    """Whether the old rows of the own kept covers at positions ``pos`` can be moved as they
    are, their columns renumbered: no off-diagonal entries, no column on a cover found again
    and the new columns within the new range [lo, hi); and of those, which shift with one
    offset (no cover found again between the row's lowest and highest cover and itself)."""
    d = BS * pos
    ptr = old.d_ptr
    ok = (old.o_ptr[d + BS] == old.o_ptr[d]) & (ptr[d + 1] > ptr[d]) & (ptr[d + 2] > ptr[d + 1])
    ok &= ptr[d + BS] - ptr[d + 1] == ptr[d + 1] - ptr[d]     # the cover's rows alike
    first = np.where(ok, ptr[d], 0)
    last = np.where(ok, ptr[d + BS] - 1, 0)
    c0 = old.d_idx[first].astype(np.int64) // BS + old.lo
    c1 = old.d_idx[last].astype(np.int64) // BS + old.lo
    r = pos + old.lo
    a, b = np.minimum(c0, r), np.maximum(c1, r)
    uniform = np.searchsorted(gone, a) == np.searchsorted(gone, b, side="right")
    ok &= (o2n[c0] >= lo) & (o2n[c1] < hi)
    check = np.flatnonzero(ok & ~uniform)          # every column kept (o2n monotone there)
    if len(check):
        n = ptr[d[check] + BS] - ptr[d[check]]
        cols = old.d_idx[np.repeat(ptr[d[check]], n) + _ramp(n)].astype(np.int64)
        kept = np.minimum.reduceat(o2n[cols // BS + old.lo], np.cumsum(n) - n) >= 0
        ok[check] = kept
    return ok, uniform & ok


def carried(old_values: np.ndarray, rows: OwnedRows,
            fill: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Values per owned cover (n_owned, ...) after an event: the moved runs' taken from
    ``old_values`` (per owned cover of the rows before it), the other covers' from
    ``fill(positions in the owned range)``."""
    out = np.empty((rows.hi - rows.lo,) + old_values.shape[1:], old_values.dtype)
    rest, at = [], 0
    for c_a, c_b, p_a, p_b in rows.moved:
        out[c_a:c_b] = old_values[p_a:p_b]
        rest.append(np.arange(at, c_a))
        at = c_b
    rest = np.concatenate(rest + [np.arange(at, rows.hi - rows.lo)])
    out[rest] = fill(rest)
    return out


def _summed(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray,
            n_cols: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries (row, column, value) with duplicates summed, sorted by row then column (the
    zeros of room kept). The kept entries come nearly sorted: a stable sort (timsort) finds
    their runs."""
    key = rows.astype(np.int64) * n_cols + cols
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]])) if len(key) else key
    summed = np.add.reduceat(vals[order], first) if len(key) else vals[:0]
    key = key[first]
    return key // n_cols, key % n_cols, summed


def _move_in_place(idx: np.ndarray, val: np.ndarray, moves: list[tuple],
                   renumber: Callable[[np.ndarray], np.ndarray]) -> None:
    """Move runs of entries within the arrays (old [o0, o1) to new [d0, ...), columns + k, or
    ``renumber``ed when k is None). The runs keep their order, so moving those that go down
    first, from the lowest, and then those that go up, from the highest, never overwrites a
    run not yet moved."""
    down = [mv for mv in moves if mv[2] < mv[0]]
    up = [mv for mv in moves if mv[2] > mv[0]][::-1]
    for o0, o1, d0, _ in down + up:
        for a in (idx, val):
            ctypes.memmove(a.ctypes.data + d0 * a.itemsize, a.ctypes.data + o0 * a.itemsize,
                           (o1 - o0) * a.itemsize)
    for o0, o1, d0, k in moves:
        view = idx[d0:d0 + o1 - o0]
        if k is None:
            view[:] = renumber(view)
        elif k:
            np.add(view, k, out=view)


def _renumbered(cols: np.ndarray, old_to_new: np.ndarray) -> np.ndarray:
    """Scalar columns in the new numbering (-1: on a gone cover)."""
    c = old_to_new[cols // BS]
    return np.where(c >= 0, BS * c + cols % BS, -1)


def _rows_at(old: OwnedRows, covers: np.ndarray) -> tuple:
    """The old rows of the covers at positions ``covers`` (sorted) of the old range, with
    global columns (old numbering): (length per scalar row, columns, values), rows in order."""
    d = _dofs(covers)
    a, b = old.d_ptr[d], old.d_ptr[d + 1]
    oa, ob = old.o_ptr[d], old.o_ptr[d + 1]
    nd, no = b - a, ob - oa
    # entries of each row: its diagonal ones, then its off-diagonal ones (order is free: summed)
    ln = nd + no
    start = np.concatenate([[0], np.cumsum(ln)[:-1]])
    cols = np.empty(ln.sum(), np.int64)
    vals = np.empty(ln.sum())
    di = np.repeat(start, nd) + _ramp(nd)
    oi = np.repeat(start + nd, no) + _ramp(no)
    src, osrc = np.repeat(a, nd) + _ramp(nd), np.repeat(oa, no) + _ramp(no)
    cols[di] = old.d_idx[src].astype(np.int64) + BS * old.lo
    vals[di] = old.d_val[src]
    cols[oi] = old.o_idx[osrc]
    vals[oi] = old.o_val[osrc]
    return ln, cols, vals


def _ramp(counts: np.ndarray) -> np.ndarray:
    """0..c-1 for each count c, concatenated."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


def _dofs(covers: np.ndarray) -> np.ndarray:
    """The BS scalar rows of each cover (positions), in order."""
    return (BS * covers[:, None] + np.arange(BS)).ravel()


def _room(groups: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows relative to lo, global columns) of the blocks among each group's covers whose row
    cover is owned."""
    if not len(groups):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    g = groups[((groups >= lo) & (groups < hi)).any(axis=1)]
    dofs = element_dofs(g)
    k = dofs.shape[1]
    r = np.repeat(dofs, k, axis=1).ravel()
    c = np.tile(dofs, (1, k)).ravel()
    own = (r >= BS * lo) & (r < BS * hi)
    return r[own] - BS * lo, c[own]


def matrix_of_rows(rows: OwnedRows, n_covers: int, lgmap: PETSc.LGMap,
                   comm: PETSc.Comm) -> PETSc.Mat:
    """The matrix of a rank's owned rows, made on their arrays as they are (shared: the matrix
    must not be changed in place; PETSc gets a copy of the off-diagonal columns only, which it
    renumbers)."""
    n, N = BS * (rows.hi - rows.lo), BS * n_covers
    diag = (rows.d_ptr, rows.d_idx, rows.d_val)
    csr = diag if comm.size == 1 else (diag, (rows.o_ptr, rows.o_idx.copy(), rows.o_val))
    A = PETSc.Mat().createAIJWithArrays(((n, N), (n, N)), csr, bsize=BS, comm=comm)
    A.setBlockSizes(BS, BS)
    A.setLGMap(lgmap, lgmap)
    A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
    return A


def vector_of_rows(A: PETSc.Mat, rows: OwnedRows, lgmap: PETSc.LGMap) -> PETSc.Vec:
    """The right-hand side of a rank's owned rows, laid out like A's rows: a duplicate of A's
    near-null space's first vector when it has one (no collective), else A's own."""
    space = A.getNearNullSpace()
    like = space.getVecs() if space.handle else []
    b = like[0].duplicate() if like else A.createVecLeft()
    b.setArray(rows.rhs)
    b.setLGMap(lgmap)
    return b


def assembled_rows(local: csr_matrix, local_covers: np.ndarray, n_owned: int,
                   bounds: np.ndarray, band: int, comm: PETSc.Comm) -> OwnedRows:
    """This rank's owned rows of a full assembly, from its local CSR (local dofs: the owned
    covers, then the ghosts; sorted columns) and the ghost rows the other ranks summed: kept,
    so that the first event after the assembly patches them without reading them back from
    the matrix. The rows whose entries all lie in the diagonal block and that got nothing from
    another rank (all but a few near the range's ends) are copied as they are, in long runs;
    the others are summed again from their own and the received entries. The right-hand side
    is set once the vector is assembled (``Distributed.vector``)."""
    mpi = comm.tompi4py()
    n = BS * n_owned
    lo = int(bounds[mpi.rank])
    indptr, indices, data = local.indptr, local.indices, local.data
    gdof = lambda d: BS * local_covers[d // BS] + d % BS  # noqa: E731 - local -> global dof
    # the ghost rows' entries go to their owners (global rows and columns)
    g0, g1 = int(indptr[n]), int(indptr[-1])
    g_row = gdof(np.repeat(np.arange(n, len(indptr) - 1), np.diff(indptr[n:])))
    g_col, g_val = gdof(indices[g0:g1].astype(np.int64)), data[g0:g1]
    dest = np.searchsorted(bounds, g_row // BS, side="right") - 1
    order = np.argsort(dest, kind="stable")
    cuts = np.searchsorted(dest[order], np.arange(mpi.size + 1))
    out = [(g_row[order[a:b]], g_col[order[a:b]], g_val[order[a:b]])
           for a, b in zip(cuts[:-1], cuts[1:])]
    got = mpi.alltoall(out)
    r_row = np.concatenate([g[0] for g in got]).astype(np.int64) - BS * lo
    r_col = np.concatenate([g[1] for g in got]).astype(np.int64)
    r_val = np.concatenate([g[2] for g in got])
    # the owned rows built again: those with off-diagonal entries or received ones
    ptr = indptr[:n + 1]
    off = np.flatnonzero(indices[:g0] >= n)
    redo = np.unique(np.concatenate([np.searchsorted(ptr, off, side="right") - 1, r_row]))
    a, b = ptr[redo], ptr[redo + 1]
    own = np.repeat(a, b - a) + _ramp(b - a)
    s_row, s_col, s_val = _summed(
        np.concatenate([np.repeat(redo, b - a), r_row]),
        np.concatenate([gdof(indices[own].astype(np.int64)), r_col]),
        np.concatenate([data[own], r_val]), BS * int(bounds[-1]))
    sd = (s_col >= BS * lo) & (s_col < BS * lo + n)
    d_rows, o_rows = s_row[sd], s_row[~sd]
    d_len = np.diff(ptr).astype(np.int64)
    d_len[redo] = np.bincount(d_rows, minlength=n)[redo]
    o_len = np.bincount(o_rows, minlength=n)
    d_ptr = np.concatenate([[0], np.cumsum(d_len)]).astype(PETSc.IntType)
    o_ptr = np.concatenate([[0], np.cumsum(o_len)]).astype(PETSc.IntType)
    nnz = int(d_ptr[-1])
    spare = nnz // 128 + 1024           # room before and after for the next events
    room_idx = np.empty(nnz + 2 * spare, dtype=PETSc.IntType)
    room_val = np.empty(len(room_idx), dtype=PETSc.ScalarType)
    d_idx, d_val = room_idx[spare:spare + nnz], room_val[spare:spare + nnz]
    # the runs of rows kept as they are, between the rows built again
    is_redo = np.zeros(n + 2, dtype=bool)
    is_redo[redo + 1] = True
    is_redo[0] = is_redo[-1] = True
    edge = np.flatnonzero(np.diff(is_redo.astype(np.int8)))
    for r0, r1 in zip(edge[::2], edge[1::2]):       # rows r0 .. r1 - 1 kept
        s0, s1, t0 = int(ptr[r0]), int(ptr[r1]), int(d_ptr[r0])
        d_idx[t0:t0 + s1 - s0] = indices[s0:s1]
        d_val[t0:t0 + s1 - s0] = data[s0:s1]
    dst = d_ptr[d_rows] + np.arange(len(d_rows)) - np.searchsorted(d_rows, d_rows)
    d_idx[dst] = s_col[sd] - BS * lo
    d_val[dst] = s_val[sd]
    return OwnedRows(lo, lo + n_owned, d_ptr, d_idx, d_val, o_ptr,
                     s_col[~sd].astype(PETSc.IntType), s_val[~sd], np.zeros(n), band,
                     room_idx, room_val, spare, bounds=np.asarray(bounds, dtype=np.int64))
