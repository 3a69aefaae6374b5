"""Run with mpirun -n 2: the distributed static matrix, assembled from the block pattern,
equals the one-rank matrix row by row (crack, water, supports, contact room, ghost pairs), and
each rank's local CSR equals the old assembly (scipy's COO to CSR) of its contributions."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.static_assembly import assemble_static  # noqa: E402
from pmm.system import static_contributions  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_assembly_pattern as tap  # noqa: E402
import test_elasticity as te  # noqa: E402


def owned_rows_equal_serial(problem, couplings=None) -> None:
    disc = discretize(problem)
    par = assemble_static(problem, disc, PETSc.COMM_WORLD, couplings=couplings)
    ser = assemble_static(problem, disc, PETSc.COMM_SELF, couplings=couplings)
    try:
        lay = par.layout
        # the local CSR against the old assembly of the same local contributions
        c = static_contributions(problem, disc, lay.pieces)
        local_of = np.full(len(disc.pieces), -1)
        local_of[lay.pieces] = np.arange(len(lay.pieces))
        groups = [lay.piece_covers[local_of[c.k_piece]]]
        mats = [c.K]
        if len(lay.coupling_covers):
            groups.append(lay.coupling_covers)
            is_ghost = lay.couplings < par.n_ghost
            Kc = np.zeros((len(lay.couplings), 12, 12))
            if is_ghost.any():
                from pmm.fem.ghost import ghost_matrices
                pairs = disc.ghost[lay.couplings[is_ghost]]
                Kc[is_ghost] = ghost_matrices(disc.grid, disc.pieces.tri, pairs,
                                              problem.D()[disc.material[pairs[:, 0]]])
            mats.append(Kc)
        tap.assert_same(par.dist.csr, tap.coo_reference(len(lay.local_covers), groups, mats))
        # the distributed rows against the serial matrix's
        mine = tap.assembled_csr(par.A)
        whole = ser.dist.csr[2 * lay.lo:2 * lay.hi]
        if PETSc.COMM_WORLD.getSize() > 1:
            assert 0 < len(lay.pieces) < len(disc.pieces)       # the rows really are split
        mine.sort_indices()
        whole.sort_indices()
        # explicit zeros of the ghost rows' room may differ: compare values, then structure
        diff = abs(mine - whole)
        scale = np.abs(whole.data).max(initial=1.0)
        assert diff.max() <= 1e-13 * scale
        assert mine.nnz == whole.nnz
        assert par.A.getBlockSize() == 2
    finally:
        par.destroy()
        ser.destroy()


def test_cracked_slope_on_two_ranks_equals_one_rank():
    problem = tap.cracked_slope()
    disc = discretize(problem)
    owned_rows_equal_serial(problem, tap.some_couplings(disc))


def test_ghost_pairs_on_two_ranks_equal_one_rank():
    owned_rows_equal_serial(te.sliver_column(te.sliver_origin("top+", 1e-4)))
