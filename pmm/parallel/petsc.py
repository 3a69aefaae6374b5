"""PETSc objects on a Layout: the LGMap over covers, the MPIAIJ matrix, vectors and ghosts."""

from __future__ import annotations

import numpy as np
from petsc4py import PETSc
from scipy.sparse import csr_matrix

from .layout import Layout

BS = 2  # unknowns per cover (u_x, u_y)


def element_dofs(cover_ids: np.ndarray) -> np.ndarray:
    """Local dofs (m, 6) of elements given their (m, 3) local cover ids."""
    return (BS * cover_ids[:, :, None] + np.arange(BS)).reshape(len(cover_ids), 6)


class Distributed:
    """The LGMap, owned index set and matrix/vector factories of one Layout."""

    def __init__(self, layout: Layout, comm: PETSc.Comm):
        self.layout = layout
        self.comm = comm
        self.lgmap = PETSc.LGMap().create(layout.local_covers.astype(PETSc.IntType), bsize=BS,
                                          comm=comm)
        self.owned = PETSc.IS().createStride(BS * layout.n_owned, first=BS * layout.lo, step=1,
                                             comm=comm)
        self.n_local_dofs = BS * len(layout.local_covers)
        ghost_dofs = (BS * layout.local_covers[:, None] + np.arange(BS)).ravel()
        self._local_is = PETSc.IS().createGeneral(ghost_dofs.astype(PETSc.IntType),
                                                  comm=PETSc.COMM_SELF)

    def matrix(self, elem_covers: np.ndarray, Ke: np.ndarray) -> PETSc.Mat:
        """Assemble sum of element matrices Ke (m, 6, 6) on local covers (m, 3) into MPIAIJ."""
        lay = self.layout
        n = BS * lay.n_owned
        N = BS * lay.n_covers
        # petsc4py takes nonzeros per scalar row: a block row of k blocks has BS * k per row
        d_nnz = np.repeat(BS * lay.d_nnz, BS).astype(PETSc.IntType)
        o_nnz = np.repeat(BS * lay.o_nnz, BS).astype(PETSc.IntType)
        A = PETSc.Mat().createAIJ(((n, N), (n, N)), bsize=BS, nnz=(d_nnz, o_nnz), comm=self.comm)
        A.setLGMap(self.lgmap, self.lgmap)
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        dofs = element_dofs(elem_covers)
        rows = np.repeat(dofs, 6, axis=1).ravel()
        cols = np.tile(dofs, (1, 6)).ravel()
        local = csr_matrix((Ke.ravel(), (rows, cols)), shape=(self.n_local_dofs,) * 2)
        local.sum_duplicates()
        A.setValuesLocalCSR(local.indptr.astype(PETSc.IntType), local.indices.astype(PETSc.IntType),
                            local.data, addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()
        return A

    def vector(self, A: PETSc.Mat, elem_covers: np.ndarray, fe: np.ndarray) -> PETSc.Vec:
        """Assemble element vectors fe (m, 6) into a vector laid out like A's rows."""
        b = A.createVecLeft()
        b.setLGMap(self.lgmap)
        local = np.bincount(element_dofs(elem_covers).ravel(), weights=fe.ravel(),
                            minlength=self.n_local_dofs)
        b.setValuesLocal(np.arange(self.n_local_dofs, dtype=PETSc.IntType), local,
                         addv=PETSc.InsertMode.ADD_VALUES)
        b.assemble()
        return b

    def local_values(self, x: PETSc.Vec) -> np.ndarray:
        """Values (n_local_covers, 2) of a distributed vector at this rank's owned and ghost covers."""
        out = PETSc.Vec().createSeq(self.n_local_dofs, comm=PETSc.COMM_SELF)
        sc = PETSc.Scatter().create(x, self._local_is, out, None)
        sc.scatter(x, out, addv=PETSc.InsertMode.INSERT_VALUES, mode=PETSc.ScatterMode.FORWARD)
        vals = out.getArray().copy().reshape(-1, BS)
        sc.destroy()
        out.destroy()
        return vals

    def destroy(self) -> None:
        self.lgmap.destroy()
        self.owned.destroy()
        self._local_is.destroy()
