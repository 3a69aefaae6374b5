"""Which rank owns which covers and pieces (pure numpy, no PETSc).

Covers are numbered by math node, and the grid's nodes row by row, so contiguous ranges of
covers are horizontal slabs of the slope. Rank r owns the r-th of ``size`` equal ranges; a piece
belongs to the rank that owns the lowest of its three covers. A rank's local covers are its
owned covers followed by the ghosts its pieces touch.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    d_nnz: np.ndarray          # block nonzeros per owned block row, diagonal part
    o_nnz: np.ndarray          # off-diagonal part

    @property
    def n_owned(self) -> int:
        return self.hi - self.lo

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


def build_layout(piece_covers: np.ndarray, n_covers: int, rank: int, size: int) -> Layout:
    """Owned covers and pieces of ``rank`` and the matrix preallocation of its rows."""
    bounds = cover_ranges(n_covers, size)
    lo, hi = int(bounds[rank]), int(bounds[rank + 1])
    owner = np.searchsorted(bounds, piece_covers.min(axis=1), side="right") - 1
    mine = np.flatnonzero(owner == rank)
    used = np.unique(piece_covers[mine])
    ghosts = used[(used < lo) | (used >= hi)]
    local = np.concatenate([np.arange(lo, hi), ghosts])
    d_nnz, o_nnz = _preallocation(piece_covers, lo, hi)
    return Layout(rank, size, n_covers, lo, hi, local, mine,
                  local_index(local, piece_covers[mine]), d_nnz, o_nnz)


def _preallocation(piece_covers: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
    """Block nonzeros of rows lo..hi, from every piece that touches them (cover adjacency)."""
    touch = np.flatnonzero(((piece_covers >= lo) & (piece_covers < hi)).any(axis=1))
    pc = piece_covers[touch]
    rows = np.repeat(pc, 3, axis=1).ravel()
    cols = np.tile(pc, (1, 3)).ravel()
    own = (rows >= lo) & (rows < hi)
    rows, cols = rows[own] - lo, cols[own]
    n = max(hi - lo, 0)
    pattern = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)),
                         shape=(n, int(piece_covers.max(initial=0)) + 1)).tocsr()
    pattern.sum_duplicates()
    total = np.diff(pattern.indptr)
    diag_cols = (pattern.indices >= lo) & (pattern.indices < hi)
    d = np.add.reduceat(diag_cols.astype(np.int32), pattern.indptr[:-1]) if n else np.zeros(0)
    d = np.where(total > 0, d, 0)
    return d.astype(np.int32), (total - d).astype(np.int32)
