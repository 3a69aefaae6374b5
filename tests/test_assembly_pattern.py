"""The block-pattern CSR (pmm.parallel.pattern) gives the matrix of the old assembly, scipy's
COO to CSR of every scalar entry: the same pattern exactly, the same values to round-off."""

from __future__ import annotations

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402
from scipy.sparse import csr_matrix  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.parallel.pattern import block_pattern, summed_csr  # noqa: E402
from pmm.parallel.petsc import element_dofs  # noqa: E402
from pmm.problem import CrackData, Dirichlet, MaterialData, Problem, body_polygon  # noqa: E402
from pmm.static_assembly import assemble_static  # noqa: E402


def coo_reference(n: int, groups, matrices) -> csr_matrix:
    """The old assembly: every scalar entry to scipy's COO, summed by its CSR conversion
    (None: zeros, room only)."""
    rows, cols, vals = [], [], []
    for covers, K in zip(groups, matrices):
        dofs = element_dofs(covers)
        k = dofs.shape[1]
        rows.append(np.repeat(dofs, k, axis=1).ravel())
        cols.append(np.tile(dofs, (1, k)).ravel())
        vals.append(np.zeros(len(dofs) * k * k) if K is None else K.ravel())
    A = csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(2 * n, 2 * n))
    A.sum_duplicates()
    return A


def assert_same(A: csr_matrix, R: csr_matrix) -> None:
    assert A.shape == R.shape
    assert np.array_equal(A.indptr, R.indptr)
    assert np.array_equal(A.indices, R.indices)
    scale = np.abs(R.data).max(initial=1.0)
    assert np.abs(A.data - R.data).max(initial=0.0) <= 1e-14 * scale


def test_mixed_elements_equal_coo():
    """Pieces (3 covers) with repeated elements and covers, couplings (6 covers, far apart),
    a group that only makes room, a cover no element touches."""
    rng = np.random.default_rng(7)
    n = 40
    pieces = rng.integers(0, n - 1, size=(300, 3))        # cover n - 1: an empty row
    pieces[:20] = pieces[20:40]                             # the same element twice
    pieces[40:50, 1] = pieces[40:50, 0]                     # a cover twice in one element
    couplings = rng.integers(0, n - 1, size=(25, 6))
    room = rng.integers(0, n - 1, size=(10, 6))
    Kp = rng.standard_normal((300, 6, 6))
    Kc = rng.standard_normal((25, 12, 12))
    groups, mats = [pieces, couplings, room], [Kp, Kc, None]
    A = summed_csr(n, groups, mats)
    assert A.indices.dtype == np.int32 and A.indptr.dtype == np.int32
    assert_same(A, coo_reference(n, groups, mats))
    assert A.indptr[-1] == A.indptr[-3]                     # the empty cover's rows are empty


def test_block_positions_point_at_their_pairs():
    rng = np.random.default_rng(3)
    elements = rng.integers(0, 15, size=(50, 3))
    p = block_pattern(15, [elements])
    rows = np.repeat(elements, 3, axis=1).ravel()
    cols = np.tile(elements, (1, 3)).ravel()
    q = p.position[0]
    assert np.array_equal(p.cols[q], cols)
    assert np.array_equal(np.searchsorted(p.indptr, q, side="right") - 1, rows)
    row_of_block = np.repeat(np.arange(15), np.diff(p.indptr))
    same_row = row_of_block[1:] == row_of_block[:-1]
    assert np.all(np.diff(p.cols)[same_row] > 0)            # sorted, no duplicates


def test_no_elements_give_an_empty_matrix():
    A = summed_csr(4, [np.zeros((0, 3), np.int64)], [np.zeros((0, 6, 6))])
    assert A.shape == (8, 8) and A.nnz == 0


def cracked_slope(h: float = 1.0) -> Problem:
    """A slope with a wet crack (cut pieces, two covers at some nodes)."""
    body = body_polygon([(0, 0), (60, 0), (60, 5), (38.66, 5), (30, 20), (0, 20)])
    seg = np.array([[0, 0, 0, 0, 60, 0], [0, 0, 0, 0, 0, 20]], float)
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(71.82e6, 0.3, 23.6e3)],
                   cracks=[CrackData(np.array([[27.0, 20.0], [27.0, 17.0]]), 0.0, True)],
                   water_level=20.0, dirichlet=[Dirichlet(seg, "xy")])


def some_couplings(disc, count: int = 12):
    """(owner piece, covers (k, 6)) of made-up pairs of pieces, some far apart."""
    rng = np.random.default_rng(11)
    a = rng.integers(0, len(disc.pieces), count)
    b = rng.integers(0, len(disc.pieces), count)
    pc = disc.covers.piece_covers
    return a, np.concatenate([pc[a], pc[b]], axis=1)


def assembled_csr(A: PETSc.Mat) -> csr_matrix:
    indptr, indices, data = A.getValuesCSR()
    n = A.getSize()[0]
    return csr_matrix((data, indices, indptr), shape=(indptr.size - 1, n))


def test_static_assembly_equals_coo_on_a_cracked_slope():
    """The serial static matrix (crack, water, supports, contact room) in PETSc equals the
    old assembly of the same contributions."""
    from pmm.system import static_contributions

    problem = cracked_slope()
    disc = discretize(problem)
    assert disc.covers.n > len(np.unique(disc.covers.node))    # several covers at a node
    couplings = some_couplings(disc)
    asm = assemble_static(problem, disc, PETSc.COMM_SELF, couplings=couplings)
    try:
        c = static_contributions(problem, disc, asm.layout.pieces)
        pc = asm.layout.piece_covers
        R = coo_reference(disc.covers.n, [pc[c.k_piece], couplings[1]], [c.K, None])
        assert_same(asm.dist.csr, R)
        M = assembled_csr(asm.A)
        assert_same(M, R)
        assert asm.A.getBlockSize() == 2
    finally:
        asm.destroy()


def test_ghost_pairs_equal_coo():
    """Slivers held by ghost-penalty pairs (12 x 12 couplings with values)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import test_elasticity as te
    from pmm.fem.ghost import ghost_matrices
    from pmm.system import static_contributions

    problem = te.sliver_column(te.sliver_origin("top+", 1e-4))
    disc = discretize(problem)
    assert len(disc.ghost) > 0
    asm = assemble_static(problem, disc, PETSc.COMM_SELF)
    try:
        c = static_contributions(problem, disc, asm.layout.pieces)
        g = disc.ghost
        pc = disc.covers.piece_covers
        Kg = ghost_matrices(disc.grid, disc.pieces.tri, g, problem.D()[disc.material[g[:, 0]]])
        R = coo_reference(disc.covers.n, [pc[c.k_piece], np.concatenate([pc[g[:, 0]],
                                                                        pc[g[:, 1]]], 1)],
                          [c.K, Kg])
        assert_same(asm.dist.csr, R)
    finally:
        asm.destroy()
