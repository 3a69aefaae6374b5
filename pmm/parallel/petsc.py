"""PETSc objects on a Layout: the LGMap over covers, the MPIAIJ matrix, vectors and ghosts.

This layer takes the numpy element contributions it is given (pmm.static_assembly computes
them). A serial matrix is made from a ready CSR (no preallocation, no insertion). After a growth
event the system is patched instead of assembled again (pmm.parallel.patch).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from petsc4py import PETSc
from scipy.sparse import csr_matrix

from .layout import Layout
from .pattern import summed_csr

BS = 2  # unknowns per cover (u_x, u_y)


def element_dofs(cover_ids: np.ndarray) -> np.ndarray:
    """Local dofs (m, 2k) of elements given their (m, k) local cover ids."""
    k = cover_ids.shape[1]
    return (BS * cover_ids[:, :, None] + np.arange(BS)).reshape(len(cover_ids), BS * k)


class Distributed:
    """The LGMap, owned index set and matrix/vector factories of one Layout."""

    def __init__(self, layout: Layout, comm: PETSc.Comm):
        self.layout = layout
        self.comm = comm
        self.lgmap = PETSc.LGMap().create(layout.local_covers.astype(PETSc.IntType), bsize=BS,
                                          comm=comm)
        self._owned: PETSc.IS | None = None        # made when first asked for (owned)
        self.n_local_dofs = BS * len(layout.local_covers)
        self._local_is: PETSc.IS | None = None     # the ghosts' dofs (local_values)

    @property
    def owned(self) -> PETSc.IS:
        """The owned dofs' index set (made when first asked for: a collective, which a patched
        system after a growth event need not wait in)."""
        if self._owned is None:
            lay = self.layout
            self._owned = PETSc.IS().createStride(BS * lay.n_owned, first=BS * lay.lo, step=1,
                                                  comm=self.comm)
        return self._owned

    def local_csr(self, elem_covers: np.ndarray, Ke: np.ndarray,
                  coupling_K: np.ndarray | None = None) -> csr_matrix:
        """Sum of element matrices Ke (m, 6, 6) on local covers (m, 3), as a local CSR with
        sorted columns. The layout's couplings are in its pattern, with the values
        ``coupling_K`` (one per owned coupling) or zeros (contact pairs, whose terms later go
        into room already made)."""
        groups, matrices = [elem_covers], [Ke]
        if len(self.layout.coupling_covers):
            groups.append(self.layout.coupling_covers)
            matrices.append(coupling_K)
        return summed_csr(len(self.layout.local_covers), groups, matrices)

    def matrix(self, elem_covers: np.ndarray, Ke: np.ndarray,
               coupling_K: np.ndarray | None = None) -> PETSc.Mat:
        """Assemble sum of element matrices Ke (m, 6, 6) on local covers (m, 3) into MPIAIJ,
        with the couplings' matrices (see local_csr).

        The local CSR stays in ``self.csr`` (to patch after a growth event)."""
        self.csr = self.local_csr(elem_covers, Ke, coupling_K)
        if self.comm.size == 1:
            return self.matrix_from_csr(self.csr)
        return self._insert(self.csr)

    def matrix_from_csr(self, local: csr_matrix) -> PETSc.Mat:
        """The matrix of a local CSR (sorted columns); serial: PETSc gets the arrays as they are
        (a copy of the values, so that later insertions leave ``local`` alone). In parallel the
        owned rows are summed from it and the other ranks' ghost rows and kept (``rows``,
        pmm.parallel.patch.assembled_rows: the first event patches them), and the matrix is
        made on their arrays."""
        if self.comm.size > 1:
            from .patch import assembled_rows, cover_band, matrix_of_rows
            lay = self.layout
            mpi = self.comm.tompi4py()
            bounds = np.array(mpi.allgather(lay.lo) + [lay.n_covers], dtype=np.int64)
            self.rows = assembled_rows(local, lay.local_covers, lay.n_owned, bounds,
                                       cover_band(lay.all_piece_covers), self.comm)
            self._rows_rhs = True           # their right-hand side: the next ``vector``
            return matrix_of_rows(self.rows, lay.n_covers, self.lgmap, self.comm)
        n = self.n_local_dofs
        A = PETSc.Mat().createAIJWithArrays(
            ((n, n), (n, n)), (local.indptr.astype(PETSc.IntType, copy=False),
                               local.indices.astype(PETSc.IntType, copy=False),
                               local.data.copy()), bsize=BS, comm=self.comm)
        A.setBlockSizes(BS, BS)     # createAIJWithArrays leaves 1: GAMG needs the 2
        A.setLGMap(self.lgmap, self.lgmap)
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        A.assemble()
        return A

    def _insert(self, local: csr_matrix) -> PETSc.Mat:
        """MPIAIJ preallocated from cover adjacency, filled with the local CSR."""
        lay = self.layout
        n = BS * lay.n_owned
        N = BS * lay.n_covers
        # petsc4py takes nonzeros per scalar row: a block row of k blocks has BS * k per row
        d_nnz = np.repeat(BS * lay.d_nnz, BS).astype(PETSc.IntType)
        o_nnz = np.repeat(BS * lay.o_nnz, BS).astype(PETSc.IntType)
        A = PETSc.Mat().createAIJ(((n, N), (n, N)), bsize=BS, nnz=(d_nnz, o_nnz), comm=self.comm)
        A.setLGMap(self.lgmap, self.lgmap)
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        A.setValuesLocalCSR(local.indptr.astype(PETSc.IntType), local.indices.astype(PETSc.IntType),
                            local.data, addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()
        return A

    def vector(self, A: PETSc.Mat, local: np.ndarray) -> PETSc.Vec:
        """The right-hand side from the rank's local sums (n_local_dofs,) at its local covers.

        The local sums stay in ``self.rhs``, and the owned rows kept by ``matrix_from_csr`` get
        the assembled values (both patched after a growth event)."""
        self.rhs = local
        b = self.vector_from_local(A, local)
        if getattr(self, "_rows_rhs", False):   # the owned rows kept (matrix_from_csr)
            self.rows.rhs = b.getArray(readonly=True).copy()
            self._rows_rhs = False
        return b

    def vector_from_local(self, A: PETSc.Mat, local: np.ndarray) -> PETSc.Vec:
        """The vector of local sums (n_local_dofs,) at the rank's local covers."""
        b = A.createVecLeft()
        b.setLGMap(self.lgmap)
        b.setValuesLocal(np.arange(self.n_local_dofs, dtype=PETSc.IntType), local,
                         addv=PETSc.InsertMode.ADD_VALUES)
        b.assemble()
        return b

    def local_values(self, x: PETSc.Vec) -> np.ndarray:
        """Values (n_local_covers, 2) of a distributed vector at this rank's owned and ghost covers:
        the owned ones copied from the rank's part of x, only the ghosts' scattered (a scatter of
        every local value would hold index and buffer arrays of their size beside them)."""
        lay = self.layout
        n_own = BS * lay.n_owned
        vals = np.empty(self.n_local_dofs, dtype=PETSc.ScalarType)
        vals[:n_own] = x.getArray(readonly=True)
        if self.comm.size > 1:          # a collective: every rank, ghosts or none
            if self._local_is is None:  # the ghosts' blocks of BS dofs
                self._local_is = PETSc.IS().createBlock(
                    BS, lay.local_covers[lay.n_owned:].astype(PETSc.IntType),
                    comm=PETSc.COMM_SELF)
            out = PETSc.Vec().createWithArray(vals[n_own:], comm=PETSc.COMM_SELF)
            sc = PETSc.Scatter().create(x, self._local_is, out, None)
            sc.scatter(x, out, addv=PETSc.InsertMode.INSERT_VALUES,
                       mode=PETSc.ScatterMode.FORWARD)
            sc.destroy()
            out.destroy()
        return vals.reshape(-1, BS)

    def attach_rigid_body_modes(self, A: PETSc.Mat, owned_xy: np.ndarray,
                                moments: list[np.ndarray] | None = None,
                                rotation: np.ndarray | None = None) -> None:
        """Give A the plane rigid-body motions (2 translations, 1 rotation) at the owned covers'
        positions ``owned_xy`` (n_owned, 2) as its near-null space, which algebraic multigrid
        (GAMG) builds its coarse spaces from; a direct solver ignores it. Orthonormal over the
        ranks as PETSc's MatNullSpaceCreateRigidBody makes them, written into the vectors in
        place, with one gather of four numbers per rank (PETSc's takes three collectives), or
        none when every rank's ``rigid_moments`` of its positions are given (``moments``, in
        rank order: a growth event gathers them with the patch's failure agreement), with the
        centred rotation they were computed with (``rotation``, rigid_moments) when given."""
        self.owned_xy = owned_xy      # carried over by the next growth event
        mpi = self.comm.tompi4py()
        vecs = vectors_like_rows(A, 3)
        out = [v.getArray() for v in vecs]
        gather = ((lambda local: moments) if moments is not None
                  else mpi.allgather if mpi.size > 1 else lambda local: [local])
        mine = None
        if moments is not None and rotation is not None:
            out[2][:] = rotation
            mine = moments[self.comm.rank]
        rigid_modes_into(owned_xy, out, gather, mine)
        space = PETSc.NullSpace().create(constant=False, vectors=vecs, comm=self.comm)
        A.setNearNullSpace(space)
        space.destroy()
        for v in vecs:
            v.destroy()

    def destroy(self) -> None:
        self.lgmap.destroy()
        if self._owned is not None:
            self._owned.destroy()
        if self._local_is is not None:
            self._local_is.destroy()


def vectors_like_rows(A: PETSc.Mat, count: int) -> list[PETSc.Vec]:
    """``count`` new vectors (zeros) laid out like A's rows, with one collective: the first is
    A's (MatCreateVecs sets up a layout, an allgather over the ranks), the others duplicates of
    it (no collective)."""
    first = A.createVecLeft()
    return [first] + [first.duplicate() for _ in range(count - 1)]


def centred_rotation(xy: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Write the rotation about the positions' centroid, (-(y - cy), x - cx) per position, into
    ``out`` (2 n,); return the positions' moments (count, cx, cy, |out|^2): what the rigid-body
    motions' inner products over the ranks are made of (about the centroid, so that positions
    far from the origin lose no digits)."""
    if not len(xy):
        return np.zeros(4)
    x, y = xy[:, 0], xy[:, 1]
    cx, cy = float(x.mean()), float(y.mean())
    np.subtract(cy, y, out=out[0::BS])
    np.subtract(x, cx, out=out[1::BS])
    return np.array([len(xy), cx, cy, float(np.dot(out, out))])


def rigid_moments(xy: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    """The moments of positions (n, 2), as ``centred_rotation`` gives them (the rotation
    written into ``rotation`` (2 n,) when given, to be used again)."""
    return centred_rotation(xy, np.empty(BS * len(xy)) if rotation is None else rotation)


def combined_moments(parts: list[np.ndarray]) -> np.ndarray:
    """The moments of the union of the ranks' positions from each rank's."""
    p = np.array(parts, dtype=float).reshape(-1, 4)
    n = p[:, 0].sum()
    if n == 0:
        return np.zeros(4)
    c = (p[:, 0, None] * p[:, 1:3]).sum(axis=0) / n
    spin = p[:, 3].sum() + (p[:, 0] * ((p[:, 1:3] - c) ** 2).sum(axis=1)).sum()
    return np.array([n, c[0], c[1], spin])


def rigid_modes_into(xy: np.ndarray, out: list[np.ndarray],
                     gather: Callable[[np.ndarray], list], mine: np.ndarray | None = None) -> None:
    """Write the plane rigid-body motions at this rank's positions xy (n, 2) into the three
    arrays ``out`` (2 n,), zeros on entry (a new PETSc vector's): orthonormal over the ranks
    (``gather``: every rank's moments from this one's), the translations normalized, the
    rotation about the centroid of all positions, normalized; no collective but the gather.
    ``mine``: this rank's moments when ``out[2]`` already holds its ``centred_rotation``."""
    if mine is None:
        mine = centred_rotation(xy, out[2])
    count, gx, gy, spin = combined_moments(gather(mine))
    if not len(xy):
        return
    t = 1.0 / np.sqrt(count)
    out[0][0::BS] = t
    out[1][1::BS] = t
    cx, cy = float(mine[1]), float(mine[2])
    s = 1.0 / np.sqrt(spin) if spin > 0 else 0.0
    rot = out[2]        # about the local centroid: moved to the global one, normalized
    rot[0::BS] += gy - cy
    rot[1::BS] += cx - gx
    rot *= s


def rigid_modes(xy: np.ndarray, parts: list[np.ndarray] | None = None) -> np.ndarray:
    """The rigid-body motions (2 n, 3) at positions xy, one rank's part of them when ``parts``
    (every rank's moments) is given (rigid_modes_into on numpy arrays)."""
    out = [np.zeros(BS * len(xy)) for _ in range(3)]
    rigid_modes_into(xy, out, lambda local: [local] if parts is None else parts)
    return np.stack(out, axis=1)
