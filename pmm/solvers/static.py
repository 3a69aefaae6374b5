"""The static solve: assemble K and f in parallel, solve with KSP, check the answer."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from petsc4py import PETSc

from ..discretize import Discretization
from ..parallel.layout import Layout
from ..parallel.petsc import element_dofs
from ..problem import Problem
from ..static_assembly import Assembly, assemble_static


class SolverError(RuntimeError):
    """The linear solver failed or gave an answer that does not satisfy the equations."""


class NoStaticEquilibrium(SolverError):
    """A static solve found a free motion: some body or group of bodies is not held by the
    supports and the contact states in force, and the load drives it.

    ``motions`` are plain descriptions ("body 'block' slides along (0.866, -0.5)"); the message
    always contains "no static equilibrium". With ``analysis.dynamic = "auto"`` the dynamic stage
    takes over from here; otherwise the run fails with this message."""

    def __init__(self, message: str, motions: list[str] | None = None):
        if "no static equilibrium" not in message:
            message = f"no static equilibrium: {message}"
        super().__init__(message)
        self.motions = list(motions or [])


_REASONS = {v: k for k, v in vars(PETSc.KSP.ConvergedReason).items() if isinstance(v, int)}


@dataclass(frozen=True)
class ExtraElements:
    """Elements on any covers (contact pairs): owner piece (m,), global covers (m, k),
    K (m, 2k, 2k), f (m, 2k); each is added by the rank that owns its piece."""

    owner_piece: np.ndarray
    covers: np.ndarray
    K: np.ndarray
    f: np.ndarray


def _add_extra(A: PETSc.Mat, b: PETSc.Vec, extra: ExtraElements, assembly: Assembly) -> None:
    """Add the extra elements this rank owns, through the LGMap (the layout made their covers
    local when it was built with them as couplings; else they are added by global index)."""
    layout, lgmap = assembly.layout, assembly.dist.lgmap
    A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
    g = assembly.n_ghost
    if np.array_equal(layout.all_coupling_covers[g:], extra.covers):
        mine = layout.couplings >= g              # the owned contact pairs (after the ghosts)
        own = layout.couplings[mine] - g
        dofs = element_dofs(layout.coupling_covers[mine]).astype(PETSc.IntType)
        A.setLGMap(lgmap, lgmap)
        b.setLGMap(lgmap)
        if len(own):
            A.setValuesLocalRCV(dofs, dofs, extra.K[own], addv=PETSc.InsertMode.ADD_VALUES)
            b.setValuesLocal(dofs.ravel(), extra.f[own].ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    else:   # the bulk system was built without these couplings (after a growth event)
        own = np.flatnonzero(np.isin(extra.owner_piece, layout.pieces))
        dofs = element_dofs(extra.covers[own]).astype(PETSc.IntType)
        if len(own):
            A.setValuesRCV(dofs, dofs, extra.K[own], addv=PETSc.InsertMode.ADD_VALUES)
            b.setValues(dofs.ravel(), extra.f[own].ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    A.assemble()
    b.assemble()


@dataclass
class StaticSolution:
    layout: Layout
    cover_u: np.ndarray              # (n_local_covers, 2) at the rank's owned + ghost covers
    residual: float                  # ||K u - f|| / ||f||
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)
    all_cover_u: np.ndarray | None = None   # (ncovers, 2) on every rank, when asked for

    def piece_u(self) -> np.ndarray:
        """(n_owned_pieces, 6) cover displacements of the rank's pieces."""
        return self.cover_u[self.layout.piece_covers].reshape(-1, 6)

    def all_piece_u(self, piece_covers: np.ndarray) -> np.ndarray:
        """(npieces, 6) cover displacements of every piece (needs gather_all)."""
        return self.all_cover_u[piece_covers].reshape(-1, 6)


def solve_static(problem: Problem, disc: Discretization, comm: PETSc.Comm,
                 gather_all: bool = False, extra: ExtraElements | None = None,
                 face_loads: bool = True, assembly: Assembly | None = None) -> StaticSolution:
    """Assemble and solve K u = f on ``comm``; raise SolverError when the solve is not trusted.

    ``gather_all`` also gives every rank the whole solution (crack tips need their surroundings).
    ``extra``: more elements (contact), added to a copy of the bulk system; ``face_loads`` False
    leaves the crack-face pressures to them. ``assembly``: the bulk system, when the caller
    keeps it (open-close iterations, growth events); otherwise it is built and freed here.
    """
    t0 = time.perf_counter()
    own = assembly is None
    if own:
        assembly = assemble_static(problem, disc, comm, face_loads)
    A, b = assembly.A, assembly.b
    if extra is not None:
        A, b = A.duplicate(copy=True), b.copy()
        A.setNearNullSpace(assembly.A.getNearNullSpace())   # a copy does not carry it
        _add_extra(A, b, extra, assembly)
    layout, dist = assembly.layout, assembly.dist
    t1 = time.perf_counter()

    ksp = PETSc.KSP().create(comm=comm)
    ksp.setOperators(A)
    ksp.setFromOptions()
    x = A.createVecRight()
    ksp.solve(b, x)
    reason = ksp.getConvergedReason()
    iterations = ksp.getIterationNumber()
    r = b.duplicate()
    A.mult(x, r)
    r.axpy(-1.0, b)
    bnorm = b.norm()
    residual = r.norm() / bnorm if bnorm > 0 else r.norm()
    rtol = ksp.getTolerances()[0]
    t2 = time.perf_counter()
    try:
        if reason < 0:
            raise SolverError(f"the linear solver did not converge: {_REASONS.get(reason, reason)} "
                              f"after {iterations} iterations (relative residual {residual:.3g})")
        if not np.isfinite(residual) or residual > max(10 * rtol, 1e-8):
            raise SolverError(f"the linear solve is not accurate: relative residual {residual:.3g} "
                              f"(tolerance {max(10 * rtol, 1e-8):.3g}); an iterative solver may "
                              "need -ksp_norm_type unpreconditioned, or the system is singular: "
                              "check that the supports hold every body")
        cover_u = dist.local_values(x)
        all_u = gather_everywhere(x) if gather_all else None
    finally:
        for obj in (ksp, x, r):
            obj.destroy()
        if extra is not None:
            A.destroy()
            b.destroy()
        if own:
            assembly.destroy()
    return StaticSolution(layout, cover_u, float(residual), int(iterations),
                          {"assemble": t1 - t0, "solve": t2 - t1}, all_u)


def gather_everywhere(x: PETSc.Vec) -> np.ndarray:
    """The whole vector on every rank, as (n / 2, 2)."""
    sc, full = PETSc.Scatter.toAll(x)
    sc.scatter(x, full, addv=PETSc.InsertMode.INSERT_VALUES, mode=PETSc.ScatterMode.FORWARD)
    vals = full.getArray().copy().reshape(-1, 2)
    sc.destroy()
    full.destroy()
    return vals
