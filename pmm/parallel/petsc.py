"""PETSc objects on a Layout: the LGMap over covers, the MPIAIJ matrix, vectors and ghosts.

This layer takes the numpy element contributions it is given (pmm.static_assembly computes
them). A serial matrix is made from a ready CSR (no preallocation, no insertion). After a growth
event the previous CSR is patched instead of assembled again: the rows of covers that did not
change keep their entries, their columns renumbered; only the rows of the re-found covers and
of their neighbours are built from the contributions of the re-found nodes' star pieces.
"""

from __future__ import annotations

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
        self.owned = PETSc.IS().createStride(BS * layout.n_owned, first=BS * layout.lo, step=1,
                                             comm=comm)
        self.n_local_dofs = BS * len(layout.local_covers)
        ghost_dofs = (BS * layout.local_covers[:, None] + np.arange(BS)).ravel()
        self._local_is = PETSc.IS().createGeneral(ghost_dofs.astype(PETSc.IntType),
                                                  comm=PETSc.COMM_SELF)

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
        (a copy of the values, so that later insertions leave ``local`` alone)."""
        if self.comm.size > 1:
            return self._insert(local)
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

    def vector(self, A: PETSc.Mat, elem_covers: np.ndarray, fe: np.ndarray) -> PETSc.Vec:
        """Assemble element vectors fe (m, 6) into a vector laid out like A's rows.

        The local sums stay in ``self.rhs`` (to patch after a growth event)."""
        self.rhs = np.bincount(element_dofs(elem_covers).ravel(), weights=fe.ravel(),
                               minlength=self.n_local_dofs)
        return self.vector_from_local(A, self.rhs)

    def vector_from_local(self, A: PETSc.Mat, local: np.ndarray) -> PETSc.Vec:
        """The vector of local sums (n_local_dofs,) at the rank's local covers."""
        b = A.createVecLeft()
        b.setLGMap(self.lgmap)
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

    def attach_rigid_body_modes(self, A: PETSc.Mat, owned_xy: np.ndarray) -> None:
        """Give A the plane rigid-body motions (2 translations, 1 rotation) at the owned covers'
        positions ``owned_xy`` (n_owned, 2) as its near-null space, which algebraic multigrid
        (GAMG) builds its coarse spaces from; a direct solver ignores it."""
        coords = A.createVecLeft()
        coords.setBlockSize(BS)
        coords.setArray(np.ascontiguousarray(owned_xy, dtype=PETSc.ScalarType).ravel())
        modes = PETSc.NullSpace().createRigidBody(coords)
        A.setNearNullSpace(modes)
        modes.destroy()
        coords.destroy()

    def destroy(self) -> None:
        self.lgmap.destroy()
        self.owned.destroy()
        self._local_is.destroy()


def _ramp(counts: np.ndarray) -> np.ndarray:
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


def _dof_map(cover_map: np.ndarray, dtype=np.int64) -> np.ndarray:
    """Dof-level version of a cover map (-1 stays -1)."""
    m = np.where(cover_map < 0, -1, BS * cover_map).astype(dtype)
    out = np.empty(BS * len(cover_map), dtype=dtype)
    for k in range(BS):
        out[k::BS] = m
        if k:
            out[k::BS] = np.where(m < 0, -1, m + k)
    return out


def patch_csr(old: csr_matrix, old_to_new: np.ndarray, n_new: int, refound: np.ndarray,
              elem_covers: np.ndarray, Ke: np.ndarray) -> csr_matrix:
    """The serial CSR after covers were renumbered by ``old_to_new`` (-1: gone) and the covers
    ``refound`` (new ids) were found again, given the element matrices (m, 6, 6) on new covers
    (m, 3) of every element that has a re-found cover.

    A block between two covers that did not change has the same elements as before, so its
    old value is kept; a block with a re-found cover gets the elements' sum. Only the rows of
    re-found covers and of their neighbours are built again; every other row is copied from the
    old CSR in runs, its columns renumbered (the map is monotone, so they stay sorted)."""
    is_new = np.zeros(n_new, dtype=bool)
    is_new[refound] = True
    kept = old_to_new >= 0
    old_of = np.full(n_new, -1, dtype=np.int64)
    old_of[old_to_new[kept]] = np.flatnonzero(kept)
    colmap = _dof_map(old_to_new, old.indices.dtype)

    # entries of the elements on a re-found cover
    dofs = element_dofs(elem_covers)
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    new_dof = np.repeat(is_new, BS)
    sel = new_dof[rows] | new_dof[cols]
    rows, cols, vals = rows[sel], cols[sel], Ke.ravel()[sel]

    # rows built again: re-found covers, covers that meet them, neighbours of the gone ones
    touched = is_new.copy()
    touched[rows // BS] = True
    gone = np.flatnonzero(~kept)
    g = np.repeat(BS * gone, BS) + np.tile(np.arange(BS), len(gone))
    a, b = old.indptr[g], old.indptr[g + 1]
    nb = colmap[old.indices[np.repeat(a, b - a) + _ramp(b - a)]]
    touched[nb[nb >= 0] // BS] = True
    t_old = np.flatnonzero(touched & (old_of >= 0))            # new ids of unchanged covers
    r_new = (BS * t_old[:, None] + np.arange(BS)).ravel()
    r_old = (BS * old_of[t_old][:, None] + np.arange(BS)).ravel()
    a, b = old.indptr[r_old], old.indptr[r_old + 1]
    src = np.repeat(a, b - a) + _ramp(b - a)
    c_new = colmap[old.indices[src]]
    ok = c_new >= 0
    small = csr_matrix((np.concatenate([old.data[src][ok], vals]),
                        (np.concatenate([np.repeat(r_new, b - a)[ok], rows]),
                         np.concatenate([c_new[ok], cols]))), shape=(BS * n_new,) * 2)
    small.sum_duplicates()

    # the new row lengths, then the copy: runs of untouched rows with consecutive old rows
    t_dof = np.repeat(touched, BS)
    od = _dof_map(old_of)
    length = np.diff(small.indptr)
    u = np.flatnonzero(~t_dof)
    length[u] = old.indptr[od[u] + 1] - old.indptr[od[u]]
    indptr = np.concatenate([[0], np.cumsum(length)]).astype(old.indptr.dtype)
    indices = np.empty(indptr[-1], dtype=old.indices.dtype)
    data = np.empty(indptr[-1], dtype=old.data.dtype)
    cont = np.zeros(len(t_dof), dtype=bool)
    cont[1:] = ~t_dof[1:] & ~t_dof[:-1] & (od[1:] == od[:-1] + 1)
    first = ~t_dof & ~cont
    last = ~t_dof & ~np.append(cont[1:], False)
    for s, e in zip(np.flatnonzero(first), np.flatnonzero(last) + 1):
        o0, o1 = old.indptr[od[s]], old.indptr[od[e - 1] + 1]
        indices[indptr[s]:indptr[e]] = colmap[old.indices[o0:o1]]
        data[indptr[s]:indptr[e]] = old.data[o0:o1]
    t = np.flatnonzero(t_dof)
    n_t = np.diff(small.indptr)[t]
    dst = np.repeat(indptr[t], n_t) + _ramp(n_t)
    sr = np.repeat(small.indptr[t], n_t) + _ramp(n_t)
    indices[dst] = small.indices[sr]
    data[dst] = small.data[sr]
    return csr_matrix((data, indices, indptr), shape=(BS * n_new,) * 2)


def patch_rhs(old: np.ndarray, old_to_new: np.ndarray, n_new: int, refound: np.ndarray,
              elem_covers: np.ndarray, fe: np.ndarray) -> np.ndarray:
    """The serial right-hand side after the same change as ``patch_csr``: unchanged covers keep
    their sums, re-found covers get the sums of the element vectors (m, 6) on them."""
    out = np.zeros(BS * n_new)
    kept = np.flatnonzero(np.repeat(old_to_new >= 0, BS))
    out[_dof_map(old_to_new)[kept]] = old[kept]
    dofs = element_dofs(elem_covers).ravel()
    is_new = np.zeros(n_new, dtype=bool)
    is_new[refound] = True
    sel = np.repeat(is_new, BS)[dofs]
    out += np.bincount(dofs[sel], weights=fe.ravel()[sel], minlength=BS * n_new)
    return out
