"""The linear algebra of the dynamic stage: M, K and f once, and one persistent KSP on the
effective operator K + M / (beta dt^2) (+ the contact springs of the step).

Why a Newmark loop on one KSP and not a PETSc TS: the open-close iteration changes the operator
inside a time step (each iteration adds or removes contact springs, and a step that does not
settle is taken again with a smaller dt), and the contact pairs are found again at every step
from the current positions. A TS owns its step and its Jacobian; here the stage decides, per
step, whether the operator is the one already factored. While dt and the contact terms do not
change, ``solve`` is a back-substitution with the factors PETSc keeps (the matrix is not
touched, so its state does not change and the PC is not set up again). When only the contact
springs changed (pairs slid, states changed: a low-rank change), GCR on the current operator
preconditioned by the factored one, keeping its directions from one solve to the next
(pmm.solvers.recycled), takes a few back-substitutions, most solves one; the operator is
factored again for a new dt, when pieces have turned (pmm.dynamic_stage), when that GCR does
not converge, or when it needed more than ``REFACTOR_AFTER`` new directions: then the factored
springs are too far from the current ones, and the current operator is factored for the
solves that follow. A factorization costs about ten to twenty back-substitutions. The kept
directions are dropped when a time step begins (``new_step``), so that a restart from a
checkpoint (which keeps the factored springs) takes the same iterations.

The KSP has the options prefix ``dyn_``; every ``ksp_``, ``pc_`` and ``mat_`` option of the
static solve (pmm's defaults, the scene's [solver] table, the command line) is copied to the
``dyn_`` prefix unless a ``-dyn_...`` option was given, so the command line wins.
"""

from __future__ import annotations

import time

import numpy as np
from petsc4py import PETSc

from ..discretize import Discretization
from .recycled import RecycledGCR
from ..fem.mass import central_second_moments, piece_mass
from ..parallel.petsc import element_dofs
from ..static_assembly import Assembly, assemble_static
from ..problem import Problem
from .static import _REASONS, ExtraElements, SolverError

PREFIX = "dyn_"
#: iterative refinement against changed contact springs: at most this many corrections ...
REFINE_MAX = 20
#: ... to this relative residual
REFINE_RTOL = 1e-10
#: a refinement that added more than this many directions factors the current operator for
#: the solves that follow
REFACTOR_AFTER = 8
#: directions kept from one refinement to the next (pmm.solvers.recycled): at most this many,
#: and at most KEPT_NUMBERS numbers in all (a large model keeps fewer)
KEPT_MAX = 40
KEPT_NUMBERS = 4_000_000
_COPIED = ("ksp_", "pc_", "mat_")


def dynamic_options() -> dict[str, str]:
    """Fill the ``dyn_`` options from the static ones (below any given ``-dyn_`` option)."""
    opts = PETSc.Options()
    every = opts.getAll()
    for key, value in every.items():
        if key.startswith(_COPIED) and not opts.hasName(PREFIX + key):
            opts.setValue(PREFIX + key, value)
    return {k: v for k, v in opts.getAll().items() if k.startswith(PREFIX)}


class DynamicSolver:
    """K, M and f of a discretization on ``comm`` and the KSP of the effective operator.

    Vectors go in and out as global numpy arrays (2 * ncovers,) on every rank, so that the
    time stepping and the contact search are the same arrays on every rank."""

    def __init__(self, problem: Problem, disc: Discretization, comm: PETSc.Comm,
                 density: np.ndarray, lumped: bool = False):
        t0 = time.perf_counter()
        self.comm = comm
        self.static: Assembly = assemble_static(problem, disc, comm, face_loads=True)
        self.layout, dist = self.static.layout, self.static.dist
        self.K, self.f = self.static.A, self.static.b
        lay = self.layout
        Me = piece_mass(disc.grid, disc.pieces, lay.pieces, density[disc.material[lay.pieces]],
                        lumped, J=central_second_moments(disc.pieces))
        csr = dist.csr if hasattr(dist, "csr") else None
        self.M = dist.matrix(lay.piece_covers, Me)
        if csr is not None:
            dist.csr = csr          # the stiffness's CSR stays the one kept for patching
        self.lo, self.hi = self.K.getOwnershipRange()
        self.base: PETSc.Mat | None = None      # K + c0 M for the current dt
        self.A: PETSc.Mat | None = None          # base, or _springs
        self._springs: PETSc.Mat | None = None   # base + contact springs
        self.c0 = None
        self.k_scale = 1.0                       # K's factor in it (pmm.solvers.dissipation)
        self.factored_contact: ExtraElements | None = None
        self.K_turn: PETSc.Mat | None = None     # the turned pieces' tangent minus K
        self.factorizations = 0
        self.back_substitutions = 0
        self.ksp = PETSc.KSP().create(comm=comm)
        self.ksp.setOptionsPrefix(PREFIX)
        self.ksp.setFromOptions()
        self._x = self.K.createVecRight()
        self._b = self.K.createVecRight()
        self._w = self.K.createVecRight()
        self._scatter: PETSc.Scatter | None = None
        self._full: PETSc.Vec | None = None
        self.n = n = disc.n_dofs
        self._gcr = RecycledGCR(n, int(np.clip(KEPT_NUMBERS // max(n, 1), 8, KEPT_MAX)))
        self._last: tuple[ExtraElements, object] | None = None   # springs, their operator
        self.timings = {"assemble": time.perf_counter() - t0, "solve": 0.0, "factor": 0.0}

    # -- vectors ---------------------------------------------------------------------------

    def _set(self, vec: PETSc.Vec, values: np.ndarray) -> PETSc.Vec:
        vec.setArray(values[self.lo:self.hi])
        return vec

    def gather(self, vec: PETSc.Vec) -> np.ndarray:
        """The whole vector on every rank (one scatter, made once)."""
        if self._scatter is None:
            self._scatter, self._full = PETSc.Scatter.toAll(vec)
        self._scatter.scatter(vec, self._full, addv=PETSc.InsertMode.INSERT_VALUES,
                              mode=PETSc.ScatterMode.FORWARD)
        return self._full.getArray().copy()

    def mult(self, which: str, values: np.ndarray) -> np.ndarray:
        """K or M times a global array, as a global array."""
        mat = self.K if which == "K" else self.M
        mat.mult(self._set(self._w, values), self._b)
        return self.gather(self._b)

    def external(self) -> np.ndarray:
        """f (gravity, tractions, supports' values, crack-face pressures) as a global array."""
        return self.gather(self.f)

    # -- operators -------------------------------------------------------------------------

    def set_step(self, c0: float, contact: ExtraElements | None = None,
                 k_scale: float = 1.0) -> bool:
        """Factor k_scale K + c0 M + contact (k_scale: 1, or with stiffness damping
        pmm.solvers.dissipation's); returns whether it had to be factored again (a new dt).

        The contact springs change from one step, or one open-close iteration, to the next
        (pairs slide along edges, states change): ``solve`` takes the current ones and uses
        the factored operator as the preconditioner of an iterative refinement, so the
        factorization is redone only for a new dt or when the refinement does not converge
        (``refactor``)."""
        if c0 == self.c0 and k_scale == self.k_scale and self.A is not None:
            return False
        if k_scale != self.k_scale:
            self.k_scale, self.c0 = k_scale, None       # the base is built again
        self.refactor(c0, contact)
        return True

    def refactor(self, c0: float, contact: ExtraElements | None) -> None:
        t0 = time.perf_counter()
        if c0 != self.c0 or self.base is None:
            if self.base is not None:
                self.base.destroy()
            self.base = self.K.duplicate(copy=True)
            if self.k_scale != 1.0:
                self.base.scale(self.k_scale)
            self.base.axpy(c0, self.M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            if self.K_turn is not None:
                self.base.axpy(1.0, self.K_turn,
                               structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            self.c0 = c0
            self._gcr.reset()           # its directions' products are of the old base
        if self._springs is not None:
            self._springs.destroy()
            self._springs = None
        if contact is None or len(contact.covers) == 0:
            self.A = self.base
        else:   # made anew (the pattern of these springs): a restart factors the same matrix
            self._springs = self.base.duplicate(copy=True)
            self._add(self._springs, contact)
            self.A = self._springs
        self.factored_contact = self._canonical(contact)
        self.ksp.setOperators(self.A)
        self.ksp.setUp()
        self.factorizations += 1
        self.timings["factor"] += time.perf_counter() - t0

    def _add(self, A: PETSc.Mat, extra: ExtraElements) -> None:
        """Contact springs by global index, each added by the rank that owns its first piece."""
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
        own = np.flatnonzero(np.isin(extra.owner_piece, self.layout.pieces))
        if len(own):
            dofs = element_dofs(extra.covers[own]).astype(PETSc.IntType)
            A.setValuesRCV(dofs, dofs, extra.K[own], addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()

    def turn(self, dKe: np.ndarray) -> None:
        """The tangent of pieces that turned: add R K_P R^T - K_P (dKe, one per owned piece,
        laid out like the mass) to the operator, which is factored again at the next step."""
        t0 = time.perf_counter()
        if self.K_turn is not None:
            self.K_turn.destroy()
        csr = getattr(self.static.dist, "csr", None)
        self.K_turn = self.static.dist.matrix(self.layout.piece_covers, dKe)
        if csr is not None:
            self.static.dist.csr = csr
        self.c0 = None                     # the base is built again with it
        self.timings["factor"] += time.perf_counter() - t0

    def turn_mult(self, x: np.ndarray) -> np.ndarray:
        """The turned pieces' tangent minus K, times x (zero while nothing turned)."""
        if self.K_turn is None:
            return np.zeros_like(x)
        self.K_turn.mult(self._set(self._w, x), self._b)
        return self.gather(self._b)

    @staticmethod
    def contact_vector(extra: ExtraElements | None, n: int) -> np.ndarray:
        """The contact terms' right-hand side (global array of length n)."""
        if extra is None or len(extra.covers) == 0:
            return np.zeros(n)
        return np.bincount(element_dofs(extra.covers).ravel(), extra.f.ravel(), n)

    def _back(self, rhs: np.ndarray) -> np.ndarray:
        b = self._set(self._b, rhs)
        self.ksp.solve(b, self._x)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise SolverError(f"the dynamic step's linear solve did not converge: "
                              f"{_REASONS.get(reason, reason)}")
        self.back_substitutions += 1
        return self.gather(self._x)

    def new_step(self) -> None:
        """A time step begins: the kept directions are dropped, so that a step's solves depend
        only on the factored operator and the step itself (a restart from a checkpoint, which
        keeps the factored springs, repeats the run bit for bit)."""
        self._gcr.reset()

    def _canonical(self, contact: ExtraElements | None) -> ExtraElements | None:
        """The springs as the object first seen with their values: the open-close iteration
        makes new terms at every iteration, most of them equal to the last ones."""
        if contact is None or len(contact.covers) == 0:
            return None
        last = self._last
        if last is not None and _same_springs(last[0], contact):
            return last[0]
        self._last = (contact, _spring_matrix(contact, self.n))
        return contact

    def _springs_of(self, key: ExtraElements | None):
        """x -> C x for the springs ``key`` (x one global array or rows of them)."""
        if key is None:
            return lambda x: np.zeros_like(x)
        S = self._last[1]
        return lambda x: S @ x if x.ndim == 1 else (S @ x.T).T

    def solve(self, rhs: np.ndarray, contact: ExtraElements | None = None) -> np.ndarray:
        """x with (K + c0 M + contact) x = rhs (global arrays): a back-substitution with the
        factored operator; when the contact springs differ from the factored ones (pairs that
        slid, states that changed: a low-rank change), GCR on the current operator with the
        factored one as its preconditioner and the directions of the earlier solves kept
        (pmm.solvers.recycled: most solves need none or few new ones, each one
        back-substitution and one product); factored again when that does not converge in
        ``REFINE_MAX`` new directions, or for the solves that follow when it needed more than
        ``REFACTOR_AFTER``."""
        t0 = time.perf_counter()
        x = self._back(rhs)
        key = self._canonical(contact)
        f = self.factored_contact
        if not (key is f or (key is not None and f is not None and _same_springs(key, f))):
            x, added = self._gcr.solve(self.mult_base, self._springs_of(key), key, self._back,
                                       rhs, x, REFINE_RTOL, REFINE_MAX)
            if added is None:
                self.refactor(self.c0, contact)
                x = self._back(rhs)
            elif added > REFACTOR_AFTER:
                self.refactor(self.c0, contact)     # for the solves that follow
        self.timings["solve"] += time.perf_counter() - t0
        if not np.all(np.isfinite(x)):
            raise SolverError("the dynamic step's linear solve gave non-finite values")
        return x

    def mult_base(self, x: np.ndarray) -> np.ndarray:
        """(K + c0 M (+ the turned pieces' tangent)) x."""
        self.base.mult(self._set(self._w, x), self._b)
        return self.gather(self._b)

    def initial_acceleration(self, force: np.ndarray, c0: float) -> np.ndarray:
        """a0 from (M + K / c0) a0 = force (= f - K u0), c0 = 1 / (beta dt^2): the equation of
        motion at t = 0 with the step's own regularization. M alone is nearly singular where a
        cover's support is a sliver (a crack-face load on it would start it at 1e6 m/s^2);
        for a rigid motion (K a0 = 0, as in a free fall) a0 is exact."""
        self.set_step(c0, None)
        return self.solve(c0 * force)

    def destroy(self) -> None:
        for obj in (self.ksp, self._x, self._b, self._w, self.M):
            obj.destroy()
        if self.K_turn is not None:
            self.K_turn.destroy()
        if self._scatter is not None:
            self._scatter.destroy()
            self._full.destroy()
        if self._springs is not None:
            self._springs.destroy()
        if self.base is not None:
            self.base.destroy()
        self.static.destroy()


def _same_springs(a: ExtraElements, b: ExtraElements) -> bool:
    """Whether two sets of contact terms have the same operator (covers and K)."""
    return (a is b or (a.covers.shape == b.covers.shape and np.array_equal(a.covers, b.covers)
                       and np.array_equal(a.K, b.K)))


def _spring_matrix(extra: ExtraElements, n: int):
    """The contact springs as a sparse (n, n) matrix on global dofs (every pair's block)."""
    from scipy.sparse import csr_matrix
    dofs = element_dofs(extra.covers)
    k = dofs.shape[1]
    rows = np.broadcast_to(dofs[:, :, None], (len(dofs), k, k)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (len(dofs), k, k)).ravel()
    return csr_matrix((extra.K.ravel(), (rows, cols)), shape=(n, n))
