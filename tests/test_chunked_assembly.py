"""The static assembly sums its pieces' element matrices a chunk at a time
(pmm.static_assembly.PIECE_CHUNK): any chunk size gives the matrix and right-hand side of one
chunk, the same pattern exactly and the same values to round-off."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

import pmm.static_assembly as sa  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from test_assembly_pattern import assert_same, cracked_slope, some_couplings  # noqa: E402


def test_chunks_of_pieces_give_the_matrix_of_one_chunk(monkeypatch):
    problem = cracked_slope()
    disc = discretize(problem)
    couplings = some_couplings(disc)
    whole = sa.assemble_static(problem, disc, PETSc.COMM_SELF, couplings=couplings)
    monkeypatch.setattr(sa, "PIECE_CHUNK", 7)
    assert len(whole.layout.pieces) > 20 * sa.PIECE_CHUNK
    chunked = sa.assemble_static(problem, disc, PETSc.COMM_SELF, couplings=couplings)
    try:
        assert_same(chunked.dist.csr, whole.dist.csr)
        scale = np.abs(whole.dist.rhs).max()
        assert scale > 0
        assert np.abs(chunked.dist.rhs - whole.dist.rhs).max() <= 1e-14 * scale
        assert np.allclose(chunked.b.getArray(), whole.b.getArray(), rtol=0, atol=1e-14 * scale)
    finally:
        whole.destroy()
        chunked.destroy()
