"""The full assembly's CSR keeps room at both ends of its arrays, so that the first growth event
on one rank patches them in place: without it the event copied the whole matrix into new arrays
(1.06 s against 0.086 s at 500k pieces, scripts/bench_events.py)."""

from __future__ import annotations

import numpy as np

from pmm.parallel.patch import serial_rows
from pmm.parallel.pattern import block_pattern, scalar_csr


def test_scalar_csr_sits_in_room_and_the_rows_take_it():
    covers = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])
    pattern = block_pattern(5, [covers])
    blocks = np.arange(pattern.n_blocks * 4, dtype=float).reshape(-1, 2, 2)
    A = scalar_csr(pattern, blocks)
    room_idx, room_val, at = A.room
    assert len(room_idx) > A.nnz + 2 * 1000
    assert np.shares_memory(A.indices, room_idx) and np.shares_memory(A.data, room_val)
    assert np.array_equal(room_idx[at:at + A.nnz], A.indices)
    rows = serial_rows(A.indptr, A.indices, A.data, np.zeros(A.shape[0]), 2, A.room)
    assert rows.room_idx is room_idx and rows.room_val is room_val and rows.room_at == at
    # the block values are where the pattern puts them: row 0 holds block (0, 0)'s first row
    assert np.allclose(A.toarray()[0, :2], blocks[pattern.indptr[0], 0])
