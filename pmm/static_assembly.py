"""The static system on a communicator: the layout of covers and pieces over the ranks, the
element contributions of the rank's pieces (pmm.system, pmm.fem.ghost), and the PETSc matrix
and right-hand side made from them (pmm.parallel.petsc); after a growth event, the previous
system patched where the event changed it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from .fem.ghost import ghost_matrices
from .geometry.covers import star_pieces
from .memory import trim
from .parallel.layout import Layout, build_layout
from .parallel.patch import (carried, cover_band, event_change, matrix_of_rows, owned_rows,
                             patch_rows, serial_rows, vector_of_rows, wide_covers)
from .parallel.pattern import BS, add_blocks, block_pattern, scalar_csr, shared_csr
from .parallel.petsc import Distributed, element_dofs, rigid_moments
from .profiling import phase
from .system import static_contributions

#: pieces whose element matrices are computed and summed at a time, so that those of all the
#: rank's pieces (288 B a piece, about twice that with the temporaries) never exist at once
PIECE_CHUNK = 1 << 16


@dataclass
class Assembly:
    """The assembled static system on one communicator, with what a growth event reuses."""

    layout: Layout
    dist: Distributed
    A: PETSc.Mat
    b: PETSc.Vec
    timings: dict
    face_loads: bool = True
    n_ghost: int = 0            # the first n_ghost couplings are ghost-penalty pairs

    def destroy(self) -> None:
        self.A.destroy()
        self.b.destroy()
        self.dist.destroy()


def owned_cover_xy(disc, layout: Layout) -> np.ndarray:
    """Positions (n_owned, 2) of the rank's owned covers: a cover sits at its math node."""
    return disc.grid.node_xy(disc.covers.node[layout.local_covers[:layout.n_owned]])


def _ghost_couplings(disc) -> tuple[np.ndarray, np.ndarray]:
    """(owner piece, global covers (k, 6)) of the ghost-penalty pairs."""
    pc = disc.covers.piece_covers
    g = disc.ghost
    return g[:, 0], np.concatenate([pc[g[:, 0]], pc[g[:, 1]]], axis=1).reshape(-1, 6)


def _ghost_changes(previous: Assembly, old_to_new: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The kept covers (new ids) of the ghost-penalty pairs that the event added or removed:
    their blocks must be summed anew. Pairs on the same covers before and after are the same
    pieces' (a re-cut piece has only re-found covers), so their values are carried."""
    old = old_to_new[previous.layout.all_coupling_covers[:previous.n_ghost]]
    both = np.concatenate([old, new])
    if not len(both):
        return np.zeros(0, np.int64)
    _, inverse, count = np.unique(both, axis=0, return_inverse=True, return_counts=True)
    changed = both[count[inverse.ravel()] == 1].ravel()
    return np.unique(changed[changed >= 0])


def _summed_contributions(problem, disc, layout: Layout, piece_position: np.ndarray,
                          blocks: np.ndarray, face_loads: bool) -> np.ndarray:
    """Add the element matrices of the rank's pieces (their stiffness and supports) into
    ``blocks`` at the pieces' block positions ``piece_position`` (9 a piece, in the layout's
    piece order), PIECE_CHUNK pieces at a time; return the summed right-hand side
    (n_local_dofs,)."""
    pieces = layout.pieces
    local_of_piece = np.full(len(disc.pieces), -1)
    local_of_piece[pieces] = np.arange(len(pieces))
    piece_position = piece_position.reshape(len(pieces), layout.piece_covers.shape[1] ** 2)
    rhs = np.zeros(BS * len(layout.local_covers))
    for a in range(0, max(len(pieces), 1), PIECE_CHUNK):
        c = static_contributions(problem, disc, pieces[a:a + PIECE_CHUNK], face_loads=face_loads)
        local = local_of_piece[c.k_piece]
        add_blocks(blocks, piece_position[local].ravel(), c.K)
        local = local_of_piece[c.f_piece]
        rhs += np.bincount(element_dofs(layout.piece_covers[local]).ravel(), weights=c.f.ravel(),
                           minlength=len(rhs))
    return rhs


@phase("assembly")
def assemble_static(problem, disc, comm: PETSc.Comm, face_loads: bool = True,
                    couplings: tuple[np.ndarray, np.ndarray] | None = None) -> Assembly:
    """Layout, element contributions, matrix and right-hand side of the static system (the
    steps of the static solve); without ``face_loads`` the crack-face pressures are left to
    the contact terms. ``couplings`` (owner piece, global covers) of the contact pairs make
    room for them in the layout and the matrix; the ghost-penalty pairs of ``disc`` come
    first among the layout's couplings, with their values."""
    t0 = time.perf_counter()
    pc = disc.covers.piece_covers
    ghost = disc.ghost
    n_ghost = len(ghost)
    g_owner, g_cov = _ghost_couplings(disc)
    c_owner, c_cov = couplings if couplings is not None else (g_owner[:0], g_cov[:0])
    all_couplings = (np.concatenate([g_owner, c_owner]), np.concatenate([g_cov, c_cov]))
    layout = build_layout(pc, disc.covers.n, comm.rank, comm.size,
                          all_couplings if len(all_couplings[0]) else None,
                          bounds=None if disc.split is None else disc.split.bounds,
                          owned=disc.owned_run())
    t1 = time.perf_counter()
    dist = Distributed(layout, comm)
    groups = [layout.piece_covers]
    if len(layout.coupling_covers):
        groups.append(layout.coupling_covers)
    pattern = block_pattern(len(layout.local_covers), groups)     # before any element matrix
    blocks = np.zeros((pattern.n_blocks, BS, BS))
    rhs = _summed_contributions(problem, disc, layout, pattern.position[0], blocks, face_loads)
    own = layout.couplings
    is_ghost = own < n_ghost
    if is_ghost.any():
        coupling_K = np.zeros((len(own), 12, 12))       # contact pairs: room only, zeros
        pairs = ghost[own[is_ghost]]
        coupling_K[is_ghost] = ghost_matrices(disc.grid, disc.pieces.tri, pairs,
                                              problem.D()[disc.material[pairs[:, 0]]])
        add_blocks(blocks, pattern.position[1], coupling_K)
        del coupling_K
    t2 = time.perf_counter()
    dist.csr = scalar_csr(pattern, blocks)
    del pattern, blocks
    trim()                      # while PETSc builds the matrix from the CSR
    A = dist.matrix_from_csr(dist.csr)
    dist.attach_rigid_body_modes(A, owned_cover_xy(disc, layout))
    t3 = time.perf_counter()
    b = dist.vector(A, rhs)     # the sums kept for the next event
    if comm.size > 1:           # ... on one rank: on more, the owned rows keep their assembled
        dist.rhs = None         # right-hand side (``dist.rows.rhs``), which the event patches
    t4 = time.perf_counter()
    return Assembly(layout, dist, A, b, {"layout": t1 - t0, "contributions": t2 - t1,
                                         "matrix": t3 - t2, "vector": t4 - t3, "reused": False},
                    face_loads, n_ghost)


@phase("assembly")
def reassemble_static(problem, disc, previous: Assembly, comm: PETSc.Comm,
                      couplings: tuple[np.ndarray, np.ndarray] | None = None,
                      in_place: bool = False) -> Assembly:
    """The static system after a growth event (``disc`` from ``rediscretize``) on any number of
    ranks: the ``previous`` one's owned rows patched in place of an assembly
    (pmm.parallel.patch). Only the blocks on the re-found covers and on the covers of the
    ghost-penalty pairs the event changed are summed anew, from the pieces of those covers'
    stars and their pairs; room is made for the contact ``couplings`` (as in
    ``assemble_static``). A full assembly when the event changed more than covers.
    ``in_place``: ``previous`` is destroyed next, unused: its rows' arrays take the new ones."""
    event = disc.event
    if (event is None or not event.edges_kept
            or previous.layout.n_covers != len(event.covers.old_to_new)):
        return assemble_static(problem, disc, comm, previous.face_loads, couplings)
    change = event.covers
    n, pc = disc.covers.n, disc.covers.piece_covers
    t0 = time.perf_counter()
    g_owner, g_cov = _ghost_couplings(disc)
    c_owner, c_cov = couplings if couplings is not None else (g_owner[:0], g_cov[:0])
    all_couplings = (np.concatenate([g_owner, c_owner]), np.concatenate([g_cov, c_cov]))
    bounds = None if disc.split is None else disc.split.bounds
    layout = build_layout(pc, n, comm.rank, comm.size,
                          all_couplings if len(all_couplings[0]) else None, bounds=bounds,
                          owned=disc.owned_run())
    t1 = time.perf_counter()
    ghosted = _ghost_changes(previous, change.old_to_new, g_cov)
    redo = np.union1d(change.refound, ghosted)
    star = change.star
    if len(ghosted):
        star = np.union1d(star, star_pieces(disc.grid, disc.pieces,
                                            np.unique(disc.covers.node[ghosted])))
    contrib = static_contributions(problem, disc, star, face_loads=previous.face_loads)
    on_redo = np.flatnonzero(np.isin(g_cov, redo).any(axis=1))
    pairs = disc.ghost[on_redo]
    ghost_K = ghost_matrices(disc.grid, disc.pieces.tri, pairs,
                             problem.D()[disc.material[pairs[:, 0]]])
    # the old contact couplings' rows hold room on covers that may be gone: built again too
    old_room = change.old_to_new[previous.layout.all_coupling_covers[previous.n_ghost:]]
    t2 = time.perf_counter()
    band = cover_band(pc[star])     # carried pieces: the old band
    wide = wide_covers(all_couplings[1], band)     # couplings wider than a piece: rows rebuilt
    rows = getattr(previous.dist, "rows", None)
    if rows is None:    # the previous system was assembled in full: take its rows out once
        old_band = cover_band(previous.layout.all_piece_covers)
        if comm.size == 1:
            csr = previous.dist.csr
            rows = serial_rows(csr.indptr, csr.indices, csr.data, previous.dist.rhs, old_band,
                               getattr(csr, "room", None))
        else:
            rows = owned_rows(previous.A, previous.b, old_band)
    dist = Distributed(layout, comm)
    old_xy = getattr(previous.dist, "owned_xy", None)
    xy = []     # the owned covers' positions and their centred rotation, whose moments
    #             the patch's agreement gathers

    def moments(patched) -> np.ndarray:
        xy.append(owned_cover_xy(disc, layout) if old_xy is None else carried(
            old_xy, patched, lambda c: disc.grid.node_xy(disc.covers.node[layout.lo + c])))
        xy.append(np.empty(2 * len(xy[0])))
        return rigid_moments(xy[0], xy[1])

    dist.rows = patch_rows(rows, event_change(
        change.old_to_new, n, change.refound, redo,
        [(pc[contrib.k_piece], contrib.K), (g_cov[on_redo], ghost_K)],
        pc[contrib.f_piece], contrib.f, band, c_cov,
        np.concatenate([old_room[old_room >= 0], wide])), comm, in_place, bounds, moments)
    A = matrix_of_rows(dist.rows, n, dist.lgmap, comm)
    dist.attach_rigid_body_modes(A, xy[0], dist.rows.shared, xy[1])
    t3 = time.perf_counter()
    b = vector_of_rows(A, dist.rows, dist.lgmap)
    if comm.size == 1:      # the one-rank CSR and sums, as a full assembly keeps them
        r = dist.rows
        dist.csr, dist.rhs = shared_csr(r.d_ptr, r.d_idx, r.d_val, 2 * n), r.rhs
    t4 = time.perf_counter()
    return Assembly(layout, dist, A, b, {"layout": t1 - t0, "contributions": t2 - t1,
                                         "matrix": t3 - t2, "vector": t4 - t3, "reused": True},
                    previous.face_loads, len(disc.ghost))
