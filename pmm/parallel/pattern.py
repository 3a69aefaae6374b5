"""The summed CSR of element matrices on covers, built once per assembly at the level of the
2x2 cover blocks (numpy and scipy only, no PETSc).

An element joins k covers (3 for a piece, 6 for a coupling of two pieces) and brings a
(2k, 2k) matrix. Its k*k cover pairs are the blocks of the pattern: the pairs are sorted and
made unique once (a stable sort of int64 keys row * n + column, which finds the runs that the
cover numbering by node leaves in the pieces' order), each element block gets its position in
that block pattern, the values are summed into the blocks by np.bincount (all at once, or
element group by group as they are computed: ``add_blocks``), and the blocks are laid out as
the scalar CSR with sorted columns that PETSc's AIJ takes. Compared with handing the 4k*k
scalar entries of every element to scipy's COO to CSR, the sort sees a quarter of the entries
and there are no int64 row and column arrays of the scalar entries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

BS = 2  # unknowns per cover (u_x, u_y)


@dataclass(frozen=True)
class BlockPattern:
    """The unique cover pairs (blocks) of some elements, row by row with sorted columns."""

    n: int                  # covers (block rows and columns)
    indptr: np.ndarray      # (n + 1,) start of each block row
    cols: np.ndarray        # (nb,) int32 block column of each block
    position: list          # per element group: (m * k * k,) block of each element block
                            # (int32 below 2**31 blocks)

    @property
    def n_blocks(self) -> int:
        return len(self.cols)


def index_dtype(count: int) -> type:
    """int32 for positions below ``count`` when they fit (half the memory), else int64."""
    return np.int32 if count < 2**31 else np.int64


def _pair_keys(n: int, groups: list[np.ndarray]) -> np.ndarray:
    """One int64 key row * n + column (m * k * k,) per element block of every group, in
    (element, i, j) order."""
    key = np.empty(sum(g.shape[0] * g.shape[1] ** 2 for g in groups), dtype=np.int64)
    at = 0
    for g in groups:
        m, k = g.shape
        c = np.asarray(g, dtype=np.int64)
        kk = key[at:at + m * k * k].reshape(m, k, k)
        np.multiply(c[:, :, None], n, out=kk)
        kk += c[:, None, :]
        at += m * k * k
    return key


def block_pattern(n: int, groups: list[np.ndarray]) -> BlockPattern:
    """The block pattern of element groups (each (m, k) cover ids in [0, n)), with the
    position of every element block in it (int32 while the blocks are fewer than 2**31).

    The blocks are the unique keys row * n + column: one stable sort of int64 keys (about 25 B
    per element block at its peak, where sorting rows and then columns took 36)."""
    key = _pair_keys(n, groups)
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.empty(len(key), dtype=bool)
    first[:1] = True
    np.not_equal(key[1:], key[:-1], out=first[1:])
    dtype = index_dtype(len(key))
    position = np.empty(len(key), dtype=dtype)
    position[order] = np.cumsum(first, dtype=dtype) - 1
    del order
    blocks = key[first]
    del key, first
    rows, cols = np.divmod(blocks, n)
    del blocks
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    bounds = np.cumsum([0] + [g.shape[0] * g.shape[1] ** 2 for g in groups])
    return BlockPattern(n, indptr, cols.astype(np.int32),
                        [position[a:b] for a, b in zip(bounds[:-1], bounds[1:])])


def add_blocks(out: np.ndarray, position: np.ndarray, K: np.ndarray) -> None:
    """Add element matrices K (m, 2k, 2k) into the block sums ``out`` (nb, 2, 2) at the blocks
    ``position`` (m * k * k,) of their (element, i, j) blocks."""
    m, k = K.shape[0], K.shape[1] // BS
    if not m:
        return
    K5 = K.reshape(m, k, BS, k, BS)
    position = position.astype(np.intp, copy=False)    # bincount would convert it 4 times
    for a in range(BS):
        for b in range(BS):
            out[:, a, b] += np.bincount(position, weights=K5[:, :, a, :, b].ravel(),
                                        minlength=len(out))


def block_values(pattern: BlockPattern, matrices: list[np.ndarray]) -> np.ndarray:
    """Sums (nb, 2, 2) of the element matrices (one (m, 2k, 2k) array per group; None: zeros)
    in the pattern's blocks."""
    out = np.zeros((pattern.n_blocks, BS, BS))
    for pos, K in zip(pattern.position, matrices):
        if K is not None:
            add_blocks(out, pos, K)
    return out


def scalar_csr(pattern: BlockPattern, blocks: np.ndarray) -> csr_matrix:
    """The (2n, 2n) CSR, int32 indices sorted in each row, of block values (nb, 2, 2): scalar
    row 2r + a holds the a-th rows of block row r's blocks, side by side. Its indices and data
    are views into longer arrays, ``A.room`` = (indices', data', offset), so that the first
    growth event after a full assembly patches them in place (pmm.parallel.patch)."""
    n, nb = pattern.n, pattern.n_blocks
    start = pattern.indptr[:-1]
    width = np.diff(pattern.indptr)
    indptr = np.empty(BS * n + 1, dtype=np.int32)
    indptr[0:-1:2] = BS * BS * start
    indptr[1::2] = BS * BS * start + BS * width
    indptr[-1] = BS * BS * nb
    dtype = index_dtype(BS * BS * nb)
    row = np.repeat(np.arange(n, dtype=dtype), width)
    base = BS * (np.arange(nb, dtype=dtype) + start.astype(dtype)[row])    # 4 s_r + 2 t
    step = BS * width.astype(dtype)[row]                                  # a scalar row of row r
    del row
    nnz = BS * BS * nb
    spare = nnz // 128 + 1024       # room before and after, for a growth event to patch in place
    room_idx = np.empty(nnz + 2 * spare, dtype=np.int32)
    room_val = np.empty(len(room_idx))
    indices, data = room_idx[spare:spare + nnz], room_val[spare:spare + nnz]
    col = BS * pattern.cols
    at = np.empty(nb, dtype=dtype)
    for a in range(BS):
        for b in range(BS):
            np.add(base, a * step + b, out=at)
            indices[at] = col + b
            data[at] = blocks[:, a, b]
    A = shared_csr(indptr, indices, data, BS * n)
    A.room = (room_idx, room_val, spare)
    return A


def shared_csr(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, n: int) -> csr_matrix:
    """The (n, n) CSR on these arrays themselves (sorted columns, no duplicates): scipy's
    constructor copies them even with copy=False, a copy of the whole matrix."""
    A = csr_matrix((n, n))
    A.indptr, A.indices, A.data = indptr, indices, data
    A.has_canonical_format = True
    return A


def summed_csr(n: int, groups: list[np.ndarray], matrices: list[np.ndarray]) -> csr_matrix:
    """Sum of element matrices (per group: covers (m, k), matrices (m, 2k, 2k) or None for
    room only) as the scalar CSR on n covers (sorted columns, no duplicates)."""
    pattern = block_pattern(n, groups)
    return scalar_csr(pattern, block_values(pattern, matrices))
