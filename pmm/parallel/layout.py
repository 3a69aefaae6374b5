"""Which rank owns which covers and pieces (pure numpy, no PETSc).

Covers are numbered by math node, and the grid's nodes row by row, so contiguous ranges of
covers are horizontal slabs of the slope. Rank r owns the r-th of ``size`` equal ranges; a piece
belongs to the rank that owns the lowest of its three covers. A rank's local covers are its
owned covers followed by the ghosts its pieces touch.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix


@dataclass(frozen=True)
class Layout:
    rank: int
    size: int
    n_covers: int
    lo: int                    # owned covers are [lo, hi)
    hi: int
    local_covers: np.ndarray   # global ids of local covers: owned, then ghosts (sorted)
    pieces: np.ndarray         # ids of the pieces this rank owns
    piece_covers: np.ndarray   # (len(pieces), 3) local cover ids of those pieces
    all_piece_covers: np.ndarray = field(repr=False)   # (npieces, 3) global, every piece
    couplings: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    coupling_covers: np.ndarray = field(default_factory=lambda: np.zeros((0, 6), np.int64))
    all_coupling_covers: np.ndarray = field(default_factory=lambda: np.zeros((0, 6), np.int64),
                                            repr=False)

    @property
    def n_owned(self) -> int:
        return self.hi - self.lo

    @cached_property
    def _nnz(self) -> tuple[np.ndarray, np.ndarray]:
        return _preallocation([self.all_piece_covers, self.all_coupling_covers], self.lo, self.hi)

    @property
    def d_nnz(self) -> np.ndarray:
        """Block nonzeros per owned block row, diagonal part (found when first asked for)."""
        return self._nnz[0]

    @property
    def o_nnz(self) -> np.ndarray:
        """Block nonzeros per owned block row, off-diagonal part."""
        return self._nnz[1]

    def local_of(self, covers: np.ndarray) -> np.ndarray:
        """Local ids of global cover ids (all must be local)."""
        return local_index(self.local_covers, covers)


def local_index(local_covers: np.ndarray, covers: np.ndarray) -> np.ndarray:
    """Positions of global cover ids in a rank's local cover list."""
    order = np.argsort(local_covers)
    return order[np.searchsorted(local_covers, covers, sorter=order)]


def cover_ranges(n_covers: int, size: int) -> np.ndarray:
    """Boundaries (size + 1,) of the equal contiguous cover ranges."""
    return (np.arange(size + 1) * n_covers) // size


def build_layout(piece_covers: np.ndarray, n_covers: int, rank: int, size: int,
                 couplings: tuple[np.ndarray, np.ndarray] | None = None,
                 bounds: np.ndarray | None = None,
                 owned: tuple[int, int, int] | None = None) -> Layout:
    """Owned covers and pieces of ``rank``; the matrix preallocation of its rows is found
    when first asked for (a serial matrix built from a ready CSR needs none).

    ``couplings``: (owner piece (m,), global covers (m, k)) of elements that join the covers
    of several pieces (contact pairs); a rank adds those of its pieces, so their covers are
    among its local covers (ghosts) and their entries are preallocated.

    ``bounds`` (size + 1,): the ranks' owned cover ranges when the geometry is shared over
    the ranks (pmm.parallel.geometry); then ``piece_covers`` are the rank's window (-1 for
    covers it does not know: such pieces are nobody's here) and hold every element that
    touches the owned rows. Default: equal ranges over the whole geometry.

    ``owned`` (p0, p1, tail), on a shared geometry (``owned_run``): the owned pieces are the run
    p0 .. p1 - 1, and only those from ``tail`` on (the last owned strip) may have covers above
    the owned range; then neither the lowest covers nor the pieces below ``tail`` are searched.
    """
    bounds = cover_ranges(n_covers, size) if bounds is None else np.asarray(bounds)
    lo, hi = int(bounds[rank]), int(bounds[rank + 1])
    owner_piece, cov = couplings if couplings is not None else (
        np.zeros(0, np.int64), np.zeros((0, 6), np.int64))
    if size == 1:
        return Layout(rank, size, n_covers, lo, hi, np.arange(n_covers),
                      np.arange(len(piece_covers)), piece_covers, piece_covers,
                      np.arange(len(owner_piece)), cov, cov)
    if owned is None:
        lowest = _lowest(piece_covers)
        mine = np.flatnonzero((lowest >= lo) & (lowest < hi))      # -1 (unknown) is below lo
        op = lowest[owner_piece]
        tail = 0
    else:
        p0, p1, tail = owned
        mine = np.arange(p0, p1)
        op = _lowest(np.take(piece_covers, owner_piece, axis=0))
        tail -= p0
    mine_c = np.flatnonzero((op >= lo) & (op < hi)) if len(owner_piece) else owner_piece
    if len(mine) and mine[-1] - mine[0] + 1 == len(mine):      # a run (shared geometry)
        my_covers = piece_covers[mine[0]:mine[-1] + 1]
    else:
        my_covers = np.take(piece_covers, mine, axis=0)
    my_cov = np.take(cov, mine_c, axis=0)
    # local ids: owned covers first (id - lo), then the ghosts they touch, sorted
    loc_p, out_p = _shifted(my_covers, lo, hi, tail)
    loc_c, out_c = _shifted(my_cov, lo, hi)
    ghosts = np.unique(np.concatenate([my_covers.ravel()[out_p], my_cov.ravel()[out_c]]))
    local = np.concatenate([np.arange(lo, hi), ghosts])
    return Layout(rank, size, n_covers, lo, hi, local, mine,
                  _local_ids(loc_p, out_p, hi - lo, ghosts + (-lo)), piece_covers, mine_c,
                  _local_ids(loc_c, out_c, hi - lo, ghosts + (-lo)), cov)


def _shifted(covers: np.ndarray, lo: int, hi: int,
             tail: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """covers - lo, and the flat positions of the covers outside [lo, hi) (few: the pieces
    near the range's ends; only rows from ``tail`` on are searched). One pass and one mask,
    read as unsigned (below lo wraps round). int32 while the global cover count fits (local
    ids are below it): the rank's local piece covers are a copy that one rank does not hold,
    half the size so."""
    signed, unsigned = ((np.int32, np.uint32) if int(covers.max(initial=0)) < 2**31 - 1
                        else (np.int64, np.uint64))
    out = np.subtract(covers, lo, dtype=signed)
    k = covers.shape[1] if covers.ndim > 1 else 1
    return out, np.flatnonzero(out[tail:].view(unsigned) >= unsigned(hi - lo)) + k * tail


def owned_run(tri: np.ndarray, owned_range: tuple[int, int], tail_triangle: int
              ) -> tuple[int, int, int]:
    """``build_layout``'s ``owned`` on a shared geometry: the owned pieces' run and where its
    last strip starts (the first owned piece of triangle ``tail_triangle`` or after)."""
    p0, p1 = owned_range
    return p0, p1, p0 + int(np.searchsorted(tri[p0:p1], tail_triangle))


def _local_ids(shifted: np.ndarray, outside: np.ndarray, n_owned: int,
               ghosts: np.ndarray) -> np.ndarray:
    """Local ids from covers - lo (``shifted``, changed in place) and the flat positions of
    those outside the owned range: owned ones id - lo, the ghosts (- lo) after them."""
    flat = shifted.reshape(-1)
    flat[outside] = n_owned + np.searchsorted(ghosts, flat[outside])
    return shifted


def _lowest(piece_covers: np.ndarray) -> np.ndarray:
    """The lowest cover of each piece (-1 when it has an unknown one): one pass per column
    (faster than a reduction along the rows)."""
    if piece_covers.shape[1] == 0:
        return np.zeros(len(piece_covers), piece_covers.dtype)
    out = piece_covers[:, 0].copy()
    for k in range(1, piece_covers.shape[1]):
        np.minimum(out, piece_covers[:, k], out=out)
    return out


def _preallocation(elements: list[np.ndarray], lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
    """Block nonzeros of rows lo..hi, from every element (pieces, couplings) that touches them."""
    rows, cols = [], []
    for el in elements:
        touch = np.flatnonzero(((el >= lo) & (el < hi)).any(axis=1))
        pc = el[touch]
        k = el.shape[1]
        r = np.repeat(pc, k, axis=1).ravel()
        c = np.tile(pc, (1, k)).ravel()
        own = (r >= lo) & (r < hi)
        rows.append(r[own] - lo)
        cols.append(c[own])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    n = max(hi - lo, 0)
    ncols = int(max((el.max(initial=0) for el in elements), default=0)) + 1
    pattern = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n, ncols)).tocsr()
    pattern.sum_duplicates()
    total = np.diff(pattern.indptr)
    diag_cols = (pattern.indices >= lo) & (pattern.indices < hi)
    d = np.add.reduceat(diag_cols.astype(np.int32), pattern.indptr[:-1]) if n else np.zeros(0)
    d = np.where(total > 0, d, 0)
    return d.astype(np.int32), (total - d).astype(np.int32)
