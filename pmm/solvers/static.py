"""The static solve: assemble K and f in parallel, solve with KSP, check the answer."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from petsc4py import PETSc

from ..discretize import Discretization
from ..log import logger
from ..mechanisms import (DRIVEN_TOL, RigidModes, describe, describe_free, element_mode_matrix,
                          free_motions, rigid_modes)
from ..parallel.layout import Layout
from ..parallel.petsc import element_dofs
from ..problem import Problem
from ..static_assembly import Assembly, assemble_static
from .options import distributed_products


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
#: a Krylov method that breaks down has stopped making progress, not necessarily failed: its
#: answer stands when the true residual passes pmm's check
BREAKDOWNS = (PETSc.KSP.ConvergedReason.DIVERGED_BREAKDOWN,
              PETSc.KSP.ConvergedReason.DIVERGED_BREAKDOWN_BICG)


@dataclass(frozen=True)
class ExtraElements:
    """Elements on any covers (contact pairs): owner piece (m,), global covers (m, k),
    K (m, 2k, 2k), f (m, 2k); each is added by the rank that owns its piece. ``K_hold``: the
    part of K that holds the bodies (springs; without the friction of slipping points), for
    the rigid-motion test; None when that is K itself."""

    owner_piece: np.ndarray
    covers: np.ndarray
    K: np.ndarray
    f: np.ndarray
    K_hold: np.ndarray | None = None


def extra_in_pattern(extra: ExtraElements, assembly: Assembly) -> bool:
    """Whether the bulk system was built with the extra elements as couplings (the layout and
    the matrix's pattern hold their covers' blocks): the same answer on every rank."""
    return np.array_equal(assembly.layout.all_coupling_covers[assembly.n_ghost:], extra.covers)


@dataclass
class SavedEntries:
    """The bulk system's values at the owned rows and columns that extra elements touch (global
    scalar rows, columns, values; right-hand side rows, values), to set them back exactly after
    a solve that added the elements in place."""

    rows: np.ndarray
    cols: np.ndarray
    vals: np.ndarray
    b_rows: np.ndarray
    b_vals: np.ndarray

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.rows, self.cols, self.vals, self.b_rows, self.b_vals))


def save_entries(A: PETSc.Mat, b: PETSc.Vec, covers: np.ndarray) -> SavedEntries:
    """The values of A at the pattern's entries in the owned rows and the columns of the
    elements on ``covers`` (m, k) (global cover ids, every element, on every rank), and of b at
    those rows: what adding the elements changes on this rank. A sequential submatrix of A
    (collective), so no loop over the elements."""
    touched = np.unique(element_dofs(np.asarray(covers, dtype=np.int64)))
    lo, hi = A.getOwnershipRange()
    rows = touched[(touched >= lo) & (touched < hi)].astype(PETSc.IntType)
    cols = touched.astype(PETSc.IntType)
    isr = PETSc.IS().createGeneral(rows, comm=PETSc.COMM_SELF)
    isc = PETSc.IS().createGeneral(cols, comm=PETSc.COMM_SELF)
    sub = A.createSubMatrices(isr, isc)[0]
    try:
        ptr, idx, vals = sub.getValuesCSR()
    finally:
        for obj in (sub, isr, isc):
            obj.destroy()
    r = np.repeat(rows, np.diff(ptr)).astype(PETSc.IntType)
    b_vals = b.getValues(rows) if len(rows) else np.zeros(0)
    return SavedEntries(r, cols[idx], np.array(vals, copy=True), rows, np.array(b_vals))


def restore_entries(A: PETSc.Mat, b: PETSc.Vec, saved: SavedEntries) -> None:
    """Set the saved values back (collective): A and b are bit for bit what they were."""
    insert = PETSc.InsertMode.INSERT_VALUES
    if len(saved.rows):
        A.setValuesRCV(saved.rows[:, None], saved.cols[:, None], saved.vals[:, None, None],
                       addv=insert)
    A.assemble()
    if len(saved.b_rows):
        b.setValues(saved.b_rows, saved.b_vals, addv=insert)
    b.assemble()


def _add_extra(A: PETSc.Mat, b: PETSc.Vec, extra: ExtraElements, assembly: Assembly) -> None:
    """Add the extra elements this rank owns, through the LGMap (the layout made their covers
    local when it was built with them as couplings: into room the pattern holds; else they are
    added by global index, as new entries)."""
    layout, lgmap = assembly.layout, assembly.dist.lgmap
    g = assembly.n_ghost
    if extra_in_pattern(extra, assembly):
        mine = layout.couplings >= g              # the owned contact pairs (after the ghosts)
        own = layout.couplings[mine] - g
        dofs = element_dofs(layout.coupling_covers[mine]).astype(PETSc.IntType)
        A.setLGMap(lgmap, lgmap)
        b.setLGMap(lgmap)
        if len(own):
            A.setValuesLocalRCV(dofs, dofs, extra.K[own], addv=PETSc.InsertMode.ADD_VALUES)
            b.setValuesLocal(dofs.ravel(), extra.f[own].ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    else:   # the bulk system was built without these couplings (a copy of it, then)
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
        own = np.flatnonzero(np.isin(extra.owner_piece, layout.pieces))
        dofs = element_dofs(extra.covers[own]).astype(PETSc.IntType)
        if len(own):
            A.setValuesRCV(dofs, dofs, extra.K[own], addv=PETSc.InsertMode.ADD_VALUES)
            b.setValues(dofs.ravel(), extra.f[own].ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    A.assemble()
    b.assemble()


class KeptSolver:
    """A KSP kept over the solves of one matrix whose values change but whose nonzero pattern
    does not (the open-close iteration adds its contact springs into the room the bulk
    pattern holds for every candidate pair, zero at open points, and sets the entries back
    after): PETSc then redoes only the numeric factorization, not the symbolic one (ordering,
    MUMPS's analysis), at each iteration. ``destroy`` when the solves are done."""

    def __init__(self) -> None:
        self.ksp: PETSc.KSP | None = None
        self.A: PETSc.Mat | None = None

    def ksp_for(self, comm: PETSc.Comm, A: PETSc.Mat) -> PETSc.KSP:
        """The kept KSP on ``A`` (a new one, options set, for another matrix)."""
        if self.ksp is None or self.A is not A:
            self.destroy()
            self.ksp = _new_ksp(comm, A)
            self.A = A
        return self.ksp

    def destroy(self) -> None:
        if self.ksp is not None:
            self.ksp.destroy()
        self.ksp, self.A = None, None


def _new_ksp(comm: PETSc.Comm, A: PETSc.Mat) -> PETSc.KSP:
    ksp = PETSc.KSP().create(comm=comm)
    ksp.setOperators(A)
    ksp.setFromOptions()
    return ksp


@dataclass
class StaticSolution:
    layout: Layout
    cover_u: np.ndarray              # (n_local_covers, 2) at the rank's owned + ghost covers
    residual: float                  # ||K u - f|| / ||f||
    iterations: int
    timings: dict[str, float] = field(default_factory=dict)
    all_cover_u: np.ndarray | None = None   # (ncovers, 2) on every rank, when asked for
    warnings: list[str] = field(default_factory=list)   # for the log and summary.json (the
    # caller logs them: the open-close iteration keeps only its last solve's)
    driven: list[str] = field(default_factory=list)     # free motions the load drives (when
    # the caller asked to judge them itself: solve_static(..., judge=False))
    driven_u: np.ndarray | None = None  # (ncovers, 2) the covers' displacement under the driven
    # motion (the way the load pushes, largest cover move about 1), with ``driven``

    def piece_u(self) -> np.ndarray:
        """(n_owned_pieces, 6) cover displacements of the rank's pieces."""
        return self.cover_u[self.layout.piece_covers].reshape(-1, 6)

    def all_piece_u(self, piece_covers: np.ndarray) -> np.ndarray:
        """(npieces, 6) cover displacements of every piece (needs gather_all)."""
        return self.all_cover_u[piece_covers].reshape(-1, 6)


#: accept a solve whose relative residual fails when its normwise backward error
#: ||r|| / (||K|| ||u|| + ||f||) (infinity norms) is below this: the residual is then at the
#: round-off floor of the arithmetic (an ill-conditioned, not a singular, operator)
BACKWARD_TOL = 1e-13
#: ... unless the growth ||K|| ||u|| / ||f|| (a lower bound of the condition number) is beyond
#: this: then round-off may change the answer by more than 10%: numerically singular
SINGULAR_GROWTH = 0.1 / np.finfo(float).eps
#: GMRES iterations, preconditioned by the direct solver's factorization, to refine an answer
REFINE_ITERATIONS = 20


def solve_static(problem: Problem, disc: Discretization, comm: PETSc.Comm,
                 gather_all: bool = False, extra: ExtraElements | None = None,
                 face_loads: bool = True, assembly: Assembly | None = None,
                 judge: bool = True, kept: KeptSolver | None = None) -> StaticSolution:
    """Assemble and solve K u = f on ``comm``; raise SolverError when the solve is not trusted.

    ``gather_all`` also gives every rank the whole solution (crack tips need their surroundings).
    ``extra``: more elements (contact), added into the bulk system's room for them and set
    back exactly after the solve (into a copy when its pattern lacks them); ``face_loads`` False
    leaves the crack-face pressures to them. ``assembly``: the bulk system, when the caller
    keeps it (open-close iterations, growth events); otherwise it is built and freed here.

    Before the solve, every rigid motion of every part and group of parts is tested against
    what holds it (pmm.mechanisms); a free one is pinned at a few unknowns so the factorization
    stays regular. After it, a free motion the load drives (net load along it, friction of
    slipping points included, above DRIVEN_TOL of the load) raises NoStaticEquilibrium naming
    it (``judge`` False: listed in ``driven`` for the caller, the open-close iteration, to
    judge when it has settled); an undriven one is removed from the answer (zero mean motion
    along it, the same on any number of ranks) with a warning.

    ``kept``: the solver kept over the caller's solves of this system (KeptSolver), used when
    the extra elements go into the bulk matrix's own room and nothing is pinned (the matrix
    solved is then the same object with the same pattern); a solve that refined its answer
    leaves it (its KSP was turned to GMRES).
    """
    t0 = time.perf_counter()
    own = assembly is None
    if own:
        assembly = assemble_static(problem, disc, comm, face_loads)
    A, b = assembly.A, assembly.b
    layout, dist = assembly.layout, assembly.dist
    mpi = comm.tompi4py()
    modes = rigid_modes(disc, problem.body_names)
    M, scale = _bulk_mode_matrix(A, modes, layout, mpi)     # the bulk's, before any extra
    if extra is not None:
        M += element_mode_matrix(modes, extra.covers,
                                 extra.K if extra.K_hold is None else extra.K_hold)
    V = free_motions(M, scale)
    saved = None
    if extra is not None and extra_in_pattern(extra, assembly):
        # into the bulk system itself, set back after the solve: no copy beside GAMG's set-up
        saved = save_entries(A, b, extra.covers)
    elif extra is not None:
        A, b = A.duplicate(copy=True), b.copy()
        A.setNearNullSpace(assembly.A.getNearNullSpace())   # a copy does not carry it
    A_s, ksp, x = A, None, None
    r = None                # made after the solve: one vector less beside GAMG's set-up
    warnings: list[str] = []
    driven: list[str] = []
    driven_u = None
    keep = False            # the KSP is the caller's kept one: not destroyed here
    try:
        if extra is not None:
            _add_extra(A, b, extra, assembly)
        t1 = time.perf_counter()
        if V.shape[1]:
            A_s = _pinned(A, modes, V, scale, layout)
        else:
            modes = None    # only free motions need it after the solve: not alive beside GAMG
        keep = kept is not None and saved is not None and A_s is A
        ksp = kept.ksp_for(comm, A) if keep else _new_ksp(comm, A_s)
        x = A.createVecRight()
        with distributed_products(ksp):
            ksp.solve(b, x)
        r = b.duplicate()
        reason = ksp.getConvergedReason()
        iterations = ksp.getIterationNumber()
        bnorm = b.norm()
        residual = _residual(A_s, x, b, r, bnorm)
        tol = max(10 * ksp.getTolerances()[0], 1e-8)
        if reason < 0 and not (reason in BREAKDOWNS and residual <= tol):
            raise SolverError(_diverged_message(ksp, reason, iterations, residual))
        if reason < 0:
            warnings.append(f"the linear solver stopped with {_REASONS.get(reason, reason)} "
                            f"after {iterations} iterations, but the true relative residual "
                            f"{residual:.3g} passes the tolerance {tol:.3g}: the answer is "
                            "accepted (a tolerance below the round-off floor, e.g. -ksp_rtol "
                            "1e-30, ends a Krylov method so)")
        if not (residual <= tol) and ksp.getType() == PETSc.KSP.Type.PREONLY:
            if keep:
                kept.ksp, kept.A, keep = None, None, False      # destroyed below
            residual, iterations = _refine(ksp, b, x, r, bnorm, tol, residual, iterations)
        if not (residual <= tol):
            eta, growth = _backward_error(A_s, x, b, r)
            if not eta <= BACKWARD_TOL:
                raise SolverError(_inaccurate_message(ksp, residual, tol, eta))
            if growth > SINGULAR_GROWTH:
                raise SolverError(
                    f"the linear solve is not accurate: relative residual {residual:.3g} "
                    f"(tolerance {tol:.3g}) with ||K|| ||u|| / ||f|| = {growth:.2g}: the operator "
                    "is numerically singular (round-off may change the answer by more than 10%), "
                    "yet every rigid motion of every body is held (checked): a piece may be "
                    "attached to the rest at a point only, a feature may be far thinner than "
                    "mesh.size, or the structure is too slender for double precision")
            warnings.append(f"the system is ill-conditioned: relative residual {residual:.3g} "
                            f"(tolerance {tol:.3g}) is at the round-off floor (backward error "
                            f"{eta:.2g}); the answer is accepted, but round-off may change "
                            f"its softest motions by up to {growth * np.finfo(float).eps:.1%}")
        if V.shape[1]:
            driven, notes, driven_u = _judge_free(A, b, x, r, modes, V, layout, mpi, judge)
            warnings += notes
            if not driven:
                residual = _residual(A, x, b, r, bnorm)
        r.destroy()         # not needed again: not alive beside the cover values and the gather
        r = None
        cover_u = dist.local_values(x)
        all_u = gather_everywhere(x) if gather_all else None
    except BaseException:
        if keep:            # a failed solve's KSP is not kept for the next
            kept.ksp, kept.A, keep = None, None, False
        raise
    finally:
        for obj in (x, r) if keep else (ksp, x, r):
            if obj is not None:
                obj.destroy()
        if A_s is not A:
            A_s.destroy()
        if saved is not None:
            restore_entries(A, b, saved)
        elif extra is not None:
            A.destroy()
            b.destroy()
        if own:
            assembly.destroy()
    t2 = time.perf_counter()
    return StaticSolution(layout, cover_u, float(residual), int(iterations),
                          {"assemble": t1 - t0, "solve": t2 - t1}, all_u, warnings, driven,
                          driven_u)


def _residual(A: PETSc.Mat, x: PETSc.Vec, b: PETSc.Vec, r: PETSc.Vec, bnorm: float) -> float:
    """||b - A x|| / ||b|| (||r|| when b = 0); r holds b - A x."""
    A.mult(x, r)
    r.aypx(-1.0, b)
    return r.norm() / bnorm if bnorm > 0 else r.norm()


def _backward_error(A: PETSc.Mat, x: PETSc.Vec, b: PETSc.Vec,
                    r: PETSc.Vec) -> tuple[float, float]:
    """Normwise backward error ||r|| / (||A|| ||x|| + ||b||) (r = b - A x) and the growth
    ||A|| ||x|| / ||b||, infinity norms."""
    inf = PETSc.NormType.INFINITY
    ax, bn = A.norm(inf) * x.norm(inf), b.norm(inf)
    return (r.norm(inf) / (ax + bn) if ax + bn > 0 else 0.0), (ax / bn if bn > 0 else 0.0)


def _refine(ksp: PETSc.KSP, b: PETSc.Vec, x: PETSc.Vec, r: PETSc.Vec, bnorm: float,
            tol: float, residual: float, iterations: int) -> tuple[float, int]:
    """A direct solve whose residual fails: GMRES preconditioned by the same factorization,
    from the answer, on the true residual (iterative refinement that cannot diverge)."""
    before = residual
    ksp.setType(PETSc.KSP.Type.GMRES)
    ksp.setPCSide(PETSc.PC.Side.RIGHT)
    ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)
    ksp.setInitialGuessNonzero(True)
    ksp.setTolerances(rtol=0.1 * tol, atol=0.0, max_it=REFINE_ITERATIONS)
    ksp.solve(b, x)
    its = ksp.getIterationNumber()
    residual = _residual(ksp.getOperators()[0], x, b, r, bnorm)
    logger.info("  refined the direct solve with %d GMRES iteration(s) preconditioned by its "
                "factorization: relative residual %.3g -> %.3g", its, before, residual)
    return residual, iterations + its


def _diverged_message(ksp: PETSc.KSP, reason: int, iterations: int, residual: float) -> str:
    name = _REASONS.get(reason, reason)
    msg = (f"the linear solver did not converge: {name} after {iterations} iterations "
           f"(relative residual {residual:.3g})")
    if name == "DIVERGED_PC_FAILED":
        msg += ("; the preconditioner or factorization failed: every rigid motion of every "
                "body is held (checked), so the matrix may be singular in another way (a piece "
                "attached to the rest at a point only) or too ill-conditioned for it")
    return msg


def _inaccurate_message(ksp: PETSc.KSP, residual: float, tol: float, eta: float) -> str:
    msg = (f"the linear solve is not accurate: relative residual {residual:.3g} (tolerance "
           f"{tol:.3g}, backward error {eta:.2g}); every rigid motion of every body is held "
           "(checked), so the operator is not singular through a free body but ")
    if ksp.getType() != PETSc.KSP.Type.PREONLY and ksp.getPC().getType() not in ("lu", "cholesky"):
        return msg + ("the iterative solver stopped early or is too weak: try "
                      "-ksp_norm_type unpreconditioned, a smaller -ksp_rtol, or "
                      "-ksp_type gmres -pc_type lu")
    return msg + ("ill-conditioned beyond what refining the factorization gave: try "
                  "-ksp_type gmres -pc_type lu -ksp_pc_side right, or a mesh without slivers")


def _bulk_mode_matrix(A: PETSc.Mat, modes: RigidModes, layout: Layout,
                      mpi) -> tuple[np.ndarray, np.ndarray]:
    """R^T A R (3 nparts, 3 nparts) and each motion's scale R^T diag(A) R (3 nparts,), from
    three products with A (its parts are uncoupled: block diagonal), summed over ranks."""
    P = modes.n_parts
    owned = np.arange(layout.lo, layout.hi)
    vals = modes.values(owned)
    part = modes.cover_part[owned]
    local = np.zeros((P, 3, 3))
    sc = np.zeros((P, 3))
    r, y = A.createVecs()
    d = A.getDiagonal()
    diag = d.getArray(readonly=True).reshape(-1, 2)
    try:
        for j in range(3):
            r.setArray(vals[:, :, j].ravel())
            A.mult(r, y)
            yl = y.getArray(readonly=True).reshape(-1, 2)
            for i in range(3):
                local[:, i, j] = np.bincount(part, np.einsum("nd,nd->n", vals[:, :, i], yl), P)
            sc[:, j] = np.bincount(part, np.einsum("nd,nd->n", diag, vals[:, :, j] ** 2), P)
    finally:
        for v in (r, y, d):
            v.destroy()
    local = mpi.allreduce(local)
    sc = mpi.allreduce(sc)
    M = np.zeros((3 * P, 3 * P))
    for k in range(3):
        for j in range(3):
            M[3 * np.arange(P) + k, 3 * np.arange(P) + j] = local[:, k, j]
    return M, sc.ravel()


def _pinned(A: PETSc.Mat, modes: RigidModes, V: np.ndarray, scale: np.ndarray,
            layout: Layout) -> PETSc.Mat:
    """A copy of A with one spring per free motion, at the unknowns that pin them best (QR
    with column pivoting of the motions' cover values), of the parts' mean diagonal stiffness."""
    import scipy.linalg   # here: it costs 8 MiB of every process, and few solves pin a motion

    k = V.shape[1]
    B = modes.vectors(np.arange(len(modes.cover_part)), V).reshape(-1, k)
    dofs = scipy.linalg.qr(B.T, mode="r", pivoting=True)[1][:k]
    count = np.bincount(modes.cover_part, minlength=modes.n_parts)
    involved = np.abs(V.reshape(modes.n_parts, 3, k)).sum(axis=(1, 2)) > 0
    sc = scale.reshape(-1, 3)[:, :2].sum(axis=1) / (2 * count)
    beta = float(sc[involved].max())
    A_s = A.duplicate(copy=True)
    A_s.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
    for dof in dofs:
        if 2 * layout.lo <= dof < 2 * layout.hi:
            A_s.setValue(int(dof), int(dof), beta, addv=PETSc.InsertMode.ADD_VALUES)
    A_s.assemble()
    return A_s


def _judge_free(A: PETSc.Mat, b: PETSc.Vec, x: PETSc.Vec, r: PETSc.Vec, modes: RigidModes,
                V: np.ndarray, layout: Layout, mpi,
                judge: bool) -> tuple[list[str], list[str], np.ndarray | None]:
    """The free motions V after a pinned solve x: the net load along them q = B^T (b - A x)
    (A with the friction of slipping points: q includes it). Driven (|q| > DRIVEN_TOL ||b||_1):
    raise NoStaticEquilibrium naming the motion the load pushes (or return it, ``judge``
    False, with the covers' displacement under it). Else remove them from x (B^T x = 0) and
    return a warning per motion."""
    k = V.shape[1]
    Bo = modes.vectors(np.arange(layout.lo, layout.hi), V).reshape(-1, k)
    A.mult(x, r)
    r.aypx(-1.0, b)
    xl = x.getArray(readonly=True)
    local = np.concatenate([Bo.T @ r.getArray(readonly=True), Bo.T @ xl, (Bo.T @ Bo).ravel(),
                            np.abs(Bo).sum(axis=0)])
    total = mpi.allreduce(local)
    q, bx = total[:k], total[k:2 * k]
    G, B1 = total[2 * k:2 * k + k * k].reshape(k, k), total[2 * k + k * k:]
    load = b.norm(PETSc.NormType.NORM_1)
    # the round-off floor of q: each entry of A x is computed to about eps ||A|| ||x||
    inf = PETSc.NormType.INFINITY
    floor = 100 * np.finfo(float).eps * A.norm(inf) * x.norm(inf) * B1
    if np.any(np.abs(q) > np.maximum(DRIVEN_TOL * load, floor)):
        v = modes.motion_of(V, q)
        motion = describe(modes, v, driven=True)
        if judge:
            raise NoStaticEquilibrium(
                f"no static equilibrium: {motion}: nothing holds it and the load along it is "
                f"unbalanced ({np.abs(q).max() / load:.2g} of the total load)", [motion])
        u = modes.vectors(np.arange(len(modes.cover_part)), v[:, None])[:, :, 0]
        return [motion], [], u / np.abs(u).max()
    a = np.linalg.solve(G, bx)
    x.setArray(xl - Bo @ a)
    notes = [f"{motion}, and no load acts along it: its mean motion is set to zero"
             for motion in describe_free(modes, V)]
    return [], notes, None


def gather_everywhere(x: PETSc.Vec) -> np.ndarray:
    """The whole vector on every rank, as (n / 2, 2): the ranks' owned parts gathered straight
    into one array (one whole copy on a rank; a scatter to all would hold PETSc's whole vector
    beside it, twice the memory while it is copied out)."""
    own = x.getArray(readonly=True)
    mpi = x.getComm().tompi4py()
    if mpi.size == 1:
        return own.copy().reshape(-1, 2)
    out = np.empty(x.getSize(), dtype=own.dtype)
    counts = np.diff(np.asarray(x.getOwnershipRanges(), dtype=np.int64))
    mpi.Allgatherv(np.ascontiguousarray(own), [out, counts])
    return out.reshape(-1, 2)
