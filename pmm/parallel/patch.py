"""The distributed static system after a growth event, patched instead of assembled again.

Each rank keeps its owned rows of the assembled matrix (global columns, sorted) and of the
right-hand side (``OwnedRows``). An event renumbers the covers (``old_to_new``: monotone, -1 for
the covers found again), finds a few covers again and moves the ownership ranges with the new
count. A rank's new rows are its old rows that stay in its range, with the few rows of covers
that moved in from another rank (sent by it), their columns renumbered. Only the rows the event
touched are built again: their blocks between two unchanged covers keep their values (the same
elements gave them), the blocks on a re-found cover are the sums of the star elements given, and
room is made (zeros) for new couplings. The matrix is then made from these arrays as they are:
on several ranks split into the diagonal and off-diagonal blocks, with no preallocation pass
and no insertion. The element contributions come from the caller (numpy only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc
from scipy.sparse import csr_matrix

from .layout import cover_ranges
from .petsc import BS, _dof_map, _ramp, element_dofs


@dataclass
class OwnedRows:
    """A rank's owned rows of the assembled system: covers [lo, hi), scalar rows BS * (hi - lo)
    in CSR with global columns (sorted in each row), and the right-hand side there."""

    lo: int
    hi: int
    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    rhs: np.ndarray


def owned_rows(A: PETSc.Mat, b: PETSc.Vec) -> OwnedRows:
    """The owned rows of an assembled matrix and vector (copies)."""
    lo, hi = (r // BS for r in A.getOwnershipRange())
    indptr, indices, data = A.getValuesCSR()
    return OwnedRows(lo, hi, indptr, indices, data, b.getArray(readonly=True).copy())


@dataclass(frozen=True)
class EventChange:
    """What the event did to the covers, and the new entries it brings (global new ids)."""

    old_to_new: np.ndarray          # (old ncovers,) new id, -1: found again
    n_covers: int                   # the new count
    refound: np.ndarray             # new ids of the covers found again
    touched: np.ndarray             # covers whose rows are built again (refound included)
    rows: np.ndarray                # entries on a re-found cover: global dofs and values
    cols: np.ndarray
    vals: np.ndarray
    f_dofs: np.ndarray              # right-hand side entries on re-found covers
    f_vals: np.ndarray
    room: np.ndarray                # (m, k) cover groups whose blocks must be in the pattern


def event_change(old_to_new: np.ndarray, n_covers: int, refound: np.ndarray,
                 elem_covers: np.ndarray, Ke: np.ndarray, f_covers: np.ndarray,
                 fe: np.ndarray, room: np.ndarray | None = None,
                 also: np.ndarray | None = None) -> EventChange:
    """The change from the star elements: matrices Ke (m, 6, 6) on global covers (m, 3), vectors
    fe (q, 6) on (q, 3); ``room``: groups of covers (contact couplings) to make room for;
    ``also``: more covers whose rows are built again (those that held room for couplings that
    may have gone)."""
    is_new = np.zeros(n_covers, dtype=bool)
    is_new[refound] = True
    new_dof = np.repeat(is_new, BS)
    dofs = element_dofs(elem_covers)
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    sel = new_dof[rows] | new_dof[cols]
    fd = element_dofs(f_covers).ravel()
    fsel = new_dof[fd]
    room = np.zeros((0, 6), np.int64) if room is None else room
    also = np.zeros(0, np.int64) if also is None else np.asarray(also).ravel()
    touched = np.unique(np.concatenate([refound, elem_covers.ravel(), room.ravel(), also]))
    return EventChange(old_to_new, n_covers, np.asarray(refound), touched, rows[sel], cols[sel],
                       Ke.reshape(-1)[sel], fd[fsel], fe.reshape(-1)[fsel], room)


def _segment(old: OwnedRows, new: np.ndarray, s: int, e: int) -> tuple:
    """The old rows of covers lo + s .. lo + e (views): (new ids (-1: gone), row lengths,
    columns (old numbering), values, rhs)."""
    d0, d1 = BS * s, BS * e
    a, b = old.indptr[d0], old.indptr[d1]
    return (new[s:e], np.diff(old.indptr[d0:d1 + 1]), old.indices[a:b], old.data[a:b],
            old.rhs[d0:d1])


def _migrate(old: OwnedRows, old_to_new: np.ndarray, bounds: np.ndarray, mpi) -> list[tuple]:
    """The old rows of the kept covers that fall in this rank's new range ``bounds``, as
    segments in cover order (``_segment``): its own, and those its neighbours send (the few
    covers whose owner changed with the ranges)."""
    new = old_to_new[old.lo:old.hi]
    dest = np.where(new >= 0, np.searchsorted(bounds, new, side="right") - 1, -1)
    rank, size = mpi.rank, mpi.size
    stay = np.flatnonzero(dest == rank)
    own = _segment(old, new, stay[0], stay[-1] + 1) if len(stay) else None
    if size == 1:
        return [own] if own is not None else []
    leaving = (dest >= 0) & (dest != rank)
    got = [None] * size
    if mpi.allreduce(int(leaving.any()), op=MPI.MAX):
        out = [None] * size
        for r in np.unique(dest[leaving]):
            c = np.flatnonzero(dest == r)
            s = _segment(old, new, c[0], c[-1] + 1)
            out[r] = tuple(np.array(x) for x in s)        # copies: they are sent
        got = mpi.alltoall(out)
    got[rank] = own
    return [g for g in got if g is not None]


def patch_rows(old: OwnedRows, change: EventChange, comm: PETSc.Comm) -> OwnedRows:
    """This rank's owned rows after the event (new numbering, new ranges)."""
    mpi = comm.tompi4py()
    bounds = cover_ranges(change.n_covers, mpi.size)
    lo, hi = int(bounds[mpi.rank]), int(bounds[mpi.rank + 1])
    m = hi - lo
    segments = _migrate(old, change.old_to_new, bounds, mpi)
    colmap = _dof_map(change.old_to_new, old.indices.dtype)
    touched = np.zeros(m, dtype=bool)
    t = change.touched
    touched[t[(t >= lo) & (t < hi)] - lo] = True

    # rows built again: kept entries of touched kept covers, the star's entries, the room
    rows = change.rows - BS * lo
    mine = (rows >= 0) & (rows < BS * m)
    room_r, room_c = _room(change.room, lo, hi)
    parts_r, parts_c = [rows[mine], room_r], [change.cols[mine], room_c]
    parts_v = [change.vals[mine], np.zeros(len(room_r))]
    rhs = np.zeros(BS * m)
    copies = []
    for ids, ln, idx, val, rh in segments:
        ptr = np.concatenate([[0], np.cumsum(ln)])
        pos = np.flatnonzero(ids >= 0)
        kpos = ids[pos] - lo
        kt = touched[kpos]
        r_old = _dofs(pos[kt])
        a, b = ptr[r_old], ptr[r_old + 1]
        src = np.repeat(a, b - a) + _ramp(b - a)
        c_new = colmap[idx[src]]
        ok = c_new >= 0
        parts_r.append(np.repeat(_dofs(kpos[kt]), b - a)[ok])
        parts_c.append(c_new[ok])
        parts_v.append(val[src][ok])
        rhs[_dofs(kpos)] = rh[_dofs(pos)]
        copies.append((ptr, idx, val, _dofs(pos[~kt]), _dofs(kpos[~kt])))
    small = csr_matrix((np.concatenate(parts_v),
                        (np.concatenate(parts_r), np.concatenate(parts_c))),
                       shape=(BS * m, BS * change.n_covers))
    small.sum_duplicates()

    # new row lengths, then the untouched rows copied in runs (consecutive in old and new)
    length = np.diff(small.indptr)
    for ptr, _, _, u_src, u_dst in copies:
        length[u_dst] = np.diff(ptr)[u_src]
    indptr = np.concatenate([[0], np.cumsum(length)]).astype(PETSc.IntType)
    indices = np.empty(indptr[-1], dtype=PETSc.IntType)
    data = np.empty(indptr[-1], dtype=PETSc.ScalarType)
    for ptr, idx, val, u_src, u_dst in copies:
        if not len(u_dst):
            continue
        brk = np.flatnonzero((np.diff(u_dst) != 1) | (np.diff(u_src) != 1)) + 1
        for s, e in zip(np.concatenate([[0], brk]), np.concatenate([brk, [len(u_dst)]])):
            d0, d1 = indptr[u_dst[s]], indptr[u_dst[e - 1] + 1]
            o0, o1 = ptr[u_src[s]], ptr[u_src[e - 1] + 1]
            indices[d0:d1] = colmap[idx[o0:o1]]
            data[d0:d1] = val[o0:o1]
    td = np.flatnonzero(np.repeat(touched, BS))
    n_t = np.diff(small.indptr)[td]
    dst = np.repeat(indptr[td], n_t) + _ramp(n_t)
    sr = np.repeat(small.indptr[td], n_t) + _ramp(n_t)
    indices[dst] = small.indices[sr]
    data[dst] = small.data[sr]

    fd = change.f_dofs - BS * lo
    fm = (fd >= 0) & (fd < BS * m)
    rhs += np.bincount(fd[fm], weights=change.f_vals[fm], minlength=BS * m)
    return OwnedRows(lo, hi, indptr, indices, data, rhs)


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
    """The matrix of a rank's owned rows, from the arrays as they are (one rank: shared with
    ``rows``, so the matrix must not be changed in place; several: split into the diagonal and
    off-diagonal blocks)."""
    n, N = BS * (rows.hi - rows.lo), BS * n_covers
    if comm.size == 1:
        csr = (rows.indptr, rows.indices, rows.data)
    else:
        c0 = BS * rows.lo
        diag = (rows.indices >= c0) & (rows.indices < c0 + n)
        cnt = np.add.reduceat(diag, rows.indptr[:-1]) if n else np.zeros(0, np.int64)
        cnt = np.where(np.diff(rows.indptr) > 0, cnt, 0)
        di = np.concatenate([[0], np.cumsum(cnt)]).astype(PETSc.IntType)
        oi = (rows.indptr - di).astype(PETSc.IntType)
        csr = ((di, (rows.indices[diag] - c0).astype(PETSc.IntType), rows.data[diag]),
               (oi, rows.indices[~diag].astype(PETSc.IntType), rows.data[~diag]))
    A = PETSc.Mat().createAIJWithArrays(((n, N), (n, N)), csr, bsize=BS, comm=comm)
    A.setBlockSizes(BS, BS)
    A.setLGMap(lgmap, lgmap)
    A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
    A.assemble()
    return A


def vector_of_rows(A: PETSc.Mat, rows: OwnedRows, lgmap: PETSc.LGMap) -> PETSc.Vec:
    """The right-hand side of a rank's owned rows, laid out like A's rows."""
    b = A.createVecLeft()
    b.setArray(rows.rhs)
    b.setLGMap(lgmap)
    return b
