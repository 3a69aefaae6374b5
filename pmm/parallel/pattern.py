"""The summed CSR of element matrices on covers, built once per assembly at the level of the
2x2 cover blocks (numpy and scipy only, no PETSc).

An element joins k covers (3 for a piece, 6 for a coupling of two pieces) and brings a
(2k, 2k) matrix. Its k*k cover pairs are the blocks of the pattern: the pairs are sorted and
made unique once (a stable sort of int32 cover ids, which finds the runs that the cover
numbering by node leaves in the pieces' order), each element block gets its position in that
block pattern, the values are summed into the blocks by np.bincount, and the blocks are laid out
as the scalar CSR with sorted columns that PETSc's AIJ takes. Compared with handing the 4k*k
scalar entries of every element to scipy's COO to CSR, the sort sees a quarter of the entries
and there are no int64 row and column arrays of that length.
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

    @property
    def n_blocks(self) -> int:
        return len(self.cols)


def _pairs(covers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Block rows and columns (m * k * k,) int32 of elements (m, k), in (element, i, j) order."""
    c = np.ascontiguousarray(covers, dtype=np.int32)
    k = c.shape[1]
    return np.repeat(c, k, axis=1).ravel(), np.tile(c, (1, k)).ravel()


def block_pattern(n: int, groups: list[np.ndarray]) -> BlockPattern:
    """The block pattern of element groups (each (m, k) cover ids in [0, n)), with the
    position of every element block in it."""
    pairs = [_pairs(g) for g in groups]
    rows = np.concatenate([p[0] for p in pairs])
    cols = np.concatenate([p[1] for p in pairs])
    del pairs
    order = np.argsort(cols, kind="stable")
    order = order[np.argsort(rows[order], kind="stable")]
    r, c = rows[order], cols[order]
    del rows, cols
    first = np.empty(len(r), dtype=bool)
    first[:1] = True
    np.not_equal(r[1:], r[:-1], out=first[1:])
    first[1:] |= c[1:] != c[:-1]
    position = np.empty(len(r), dtype=np.intp)
    position[order] = np.cumsum(first) - 1
    del order
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r[first], minlength=n), out=indptr[1:])
    bounds = np.cumsum([0] + [g.shape[0] * g.shape[1] ** 2 for g in groups])
    return BlockPattern(n, indptr, c[first], [position[a:b] for a, b in zip(bounds[:-1],
                                                                           bounds[1:])])


def block_values(pattern: BlockPattern, matrices: list[np.ndarray]) -> np.ndarray:
    """Sums (nb, 2, 2) of the element matrices (one (m, 2k, 2k) array per group; None: zeros)
    in the pattern's blocks."""
    out = np.zeros((pattern.n_blocks, BS, BS))
    for pos, K in zip(pattern.position, matrices):
        if K is None or not len(pos):
            continue
        m, k = K.shape[0], K.shape[1] // BS
        K5 = K.reshape(m, k, BS, k, BS)
        for a in range(BS):
            for b in range(BS):
                out[:, a, b] += np.bincount(pos, weights=K5[:, :, a, :, b].ravel(),
                                            minlength=pattern.n_blocks)
    return out


def scalar_csr(pattern: BlockPattern, blocks: np.ndarray) -> csr_matrix:
    """The (2n, 2n) CSR, int32 indices sorted in each row, of block values (nb, 2, 2): scalar
    row 2r + a holds the a-th rows of block row r's blocks, side by side."""
    n, nb = pattern.n, pattern.n_blocks
    start = pattern.indptr[:-1]
    width = np.diff(pattern.indptr)
    indptr = np.empty(BS * n + 1, dtype=np.int32)
    indptr[0:-1:2] = BS * BS * start
    indptr[1::2] = BS * BS * start + BS * width
    indptr[-1] = BS * BS * nb
    row = np.repeat(np.arange(n, dtype=np.int64), width)
    base = BS * (np.arange(nb, dtype=np.int64) + start[row])      # 4 s_r + 2 t
    step = BS * width[row]                                          # a scalar row of row r
    del row
    indices = np.empty(BS * BS * nb, dtype=np.int32)
    data = np.empty(BS * BS * nb)
    col = BS * pattern.cols
    for a in range(BS):
        for b in range(BS):
            at = base + (a * step + b)
            indices[at] = col + b
            data[at] = blocks[:, a, b]
    A = csr_matrix((data, indices, indptr), shape=(BS * n, BS * n), copy=False)
    A.has_canonical_format = True
    return A


def summed_csr(n: int, groups: list[np.ndarray], matrices: list[np.ndarray]) -> csr_matrix:
    """Sum of element matrices (per group: covers (m, k), matrices (m, 2k, 2k) or None for
    room only) as the scalar CSR on n covers (sorted columns, no duplicates)."""
    pattern = block_pattern(n, groups)
    return scalar_csr(pattern, block_values(pattern, matrices))
