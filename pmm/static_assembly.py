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
from .parallel.layout import Layout, build_layout
from .parallel.patch import event_change, matrix_of_rows, owned_rows, patch_rows, vector_of_rows
from .parallel.petsc import Distributed, patch_csr, patch_rhs
from .profiling import phase
from .system import static_contributions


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


def _ghosts_carried(previous: Assembly, disc) -> bool:
    """Whether the previous CSR's ghost-penalty entries hold as they are after the event: the
    same pairs, none on a cover whose rows the patch builds again."""
    old = previous.layout.all_coupling_covers[:previous.n_ghost]
    if len(old) != len(disc.ghost):
        return False
    if len(old) == 0:
        return True
    change = disc.event.covers
    mapped = change.old_to_new[old]
    new = _ghost_couplings(disc)[1]
    if (mapped < 0).any() or np.isin(new, disc.covers.piece_covers[change.star]).any():
        return False
    rows = lambda a: a[np.lexsort(a.T[::-1])]  # noqa: E731
    return bool(np.array_equal(rows(mapped), rows(new)))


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
                          all_couplings if len(all_couplings[0]) else None)
    t1 = time.perf_counter()
    contrib = static_contributions(problem, disc, layout.pieces, face_loads=face_loads)
    own = layout.couplings
    coupling_K = np.zeros((len(own), 12, 12))
    is_ghost = own < n_ghost
    if is_ghost.any():
        pairs = ghost[own[is_ghost]]
        coupling_K[is_ghost] = ghost_matrices(disc.grid, disc.pieces.tri, pairs,
                                              problem.D()[disc.material[pairs[:, 0]]])
    t2 = time.perf_counter()
    dist = Distributed(layout, comm)
    local_of_piece = np.full(len(disc.pieces), -1)
    local_of_piece[layout.pieces] = np.arange(len(layout.pieces))
    A = dist.matrix(layout.piece_covers[local_of_piece[contrib.k_piece]], contrib.K, coupling_K)
    dist.attach_rigid_body_modes(A, owned_cover_xy(disc, layout))
    t3 = time.perf_counter()
    b = dist.vector(A, layout.piece_covers[local_of_piece[contrib.f_piece]], contrib.f)
    t4 = time.perf_counter()
    return Assembly(layout, dist, A, b, {"layout": t1 - t0, "contributions": t2 - t1,
                                         "matrix": t3 - t2, "vector": t4 - t3, "reused": False},
                    face_loads, n_ghost)


@phase("assembly")
def reassemble_static(problem, disc, previous: Assembly, comm: PETSc.Comm,
                      couplings: tuple[np.ndarray, np.ndarray] | None = None) -> Assembly:
    """The static system after a growth event (``disc`` from ``rediscretize``), reusing the
    ``previous`` one's CSR and right-hand side: only the re-found nodes' star pieces are
    integrated again (ghost-penalty entries are carried when the event leaves their pairs
    alone). Serial only; otherwise, or when the event changed more than covers or touched a
    ghost pair, a full assembly (``couplings`` as in ``assemble_static``)."""
    event = disc.event
    if comm.size > 1:
        return patch_static(problem, disc, previous, comm, couplings)
    if (event is None or not event.edges_kept
            or getattr(previous.dist, "csr", None) is None
            or previous.layout.n_covers != len(event.covers.old_to_new)
            or not _ghosts_carried(previous, disc)):
        return assemble_static(problem, disc, comm, previous.face_loads, couplings)
    change = event.covers
    n = disc.covers.n
    t0 = time.perf_counter()
    layout = build_layout(disc.covers.piece_covers, n, comm.rank, comm.size,
                          _ghost_couplings(disc) if len(disc.ghost) else None)
    t1 = time.perf_counter()
    contrib = static_contributions(problem, disc, change.star, face_loads=previous.face_loads)
    t2 = time.perf_counter()
    dist = Distributed(layout, comm)
    pc = disc.covers.piece_covers
    dist.csr = patch_csr(previous.dist.csr, change.old_to_new, n, change.refound,
                         pc[contrib.k_piece], contrib.K)
    A = dist.matrix_from_csr(dist.csr)
    dist.attach_rigid_body_modes(A, owned_cover_xy(disc, layout))
    t3 = time.perf_counter()
    dist.rhs = patch_rhs(previous.dist.rhs, change.old_to_new, n, change.refound,
                         pc[contrib.f_piece], contrib.f)
    b = dist.vector_from_local(A, dist.rhs)
    t4 = time.perf_counter()
    return Assembly(layout, dist, A, b, {"layout": t1 - t0, "contributions": t2 - t1,
                                         "matrix": t3 - t2, "vector": t4 - t3, "reused": True},
                    previous.face_loads, len(disc.ghost))


@phase("assembly")
def patch_static(problem, disc, previous: Assembly, comm: PETSc.Comm,
                 couplings: tuple[np.ndarray, np.ndarray] | None = None) -> Assembly:
    """The static system after a growth event on any number of ranks: the ``previous`` one's
    owned rows patched in place of an assembly (pmm.parallel.patch); only the re-found nodes'
    star pieces are integrated again, and room is made for the contact ``couplings``. A full
    assembly when the event changed more than covers or touched a ghost-penalty pair."""
    event = disc.event
    if (event is None or not event.edges_kept
            or previous.layout.n_covers != len(event.covers.old_to_new)
            or not _ghosts_carried(previous, disc)):
        return assemble_static(problem, disc, comm, previous.face_loads, couplings)
    change = event.covers
    n, pc = disc.covers.n, disc.covers.piece_covers
    t0 = time.perf_counter()
    g_owner, g_cov = _ghost_couplings(disc)
    c_owner, c_cov = couplings if couplings is not None else (g_owner[:0], g_cov[:0])
    all_couplings = (np.concatenate([g_owner, c_owner]), np.concatenate([g_cov, c_cov]))
    layout = build_layout(pc, n, comm.rank, comm.size,
                          all_couplings if len(all_couplings[0]) else None)
    t1 = time.perf_counter()
    contrib = static_contributions(problem, disc, change.star, face_loads=previous.face_loads)
    # the old contact couplings' rows hold room on covers that may be gone: built again too
    old_room = change.old_to_new[previous.layout.all_coupling_covers[previous.n_ghost:]]
    old_room = old_room[old_room >= 0]
    t2 = time.perf_counter()
    rows = getattr(previous.dist, "rows", None)
    if rows is None:
        rows = owned_rows(previous.A, previous.b)
    dist = Distributed(layout, comm)
    dist.rows = patch_rows(rows, event_change(change.old_to_new, n, change.refound,
                                              pc[contrib.k_piece], contrib.K,
                                              pc[contrib.f_piece], contrib.f, c_cov, old_room),
                           comm)
    A = matrix_of_rows(dist.rows, n, dist.lgmap, comm)
    dist.attach_rigid_body_modes(A, owned_cover_xy(disc, layout))
    t3 = time.perf_counter()
    b = vector_of_rows(A, dist.rows, dist.lgmap)
    t4 = time.perf_counter()
    return Assembly(layout, dist, A, b, {"layout": t1 - t0, "contributions": t2 - t1,
                                         "matrix": t3 - t2, "vector": t4 - t3, "reused": True},
                    previous.face_loads, len(disc.ghost))
