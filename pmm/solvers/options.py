"""PETSc options: the command line beats the scene's [solver] table, which beats pmm's defaults.

They are checked before any geometry is built: a KSP on a tiny matrix (on this rank alone) is
set up from them, so a wrong type or solver package is refused at once, naming the option. At
the end of a run the options PETSc never looked at (a typo, an option of a solver not in use)
are named, as -options_left does.
"""

from __future__ import annotations

import ctypes
from contextlib import contextmanager, nullcontext

import numpy as np
from petsc4py import PETSc

from .. import memory

DEFAULTS = {"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"}
#: the options that choose the solver (checked by name; the others by leaving them out)
TYPE_OPTIONS = ("ksp_type", "pc_type", "pc_factor_mat_solver_type")


class OptionError(Exception):
    """A PETSc option that cannot work: its name, where it came from, and what is wrong."""

    def __init__(self, name: str, source: str, message: str):
        super().__init__(name, source, message)
        self.name, self.source, self.message = name, source, message


def _database() -> dict[str, str]:
    """Every option set, without marking any as used (a query by name would)."""
    return {k.lstrip("-"): ("" if v is None else str(v))
            for k, v in PETSc.Options().getAll().items()}


#: the preconditioners that pmm's default solver package applies to
FACTOR_PCS = ("lu", "cholesky")


def apply_solver_options(scene_solver: dict[str, str]) -> dict[str, str]:
    """Fill the global options database below what the command line set; return the result.
    pmm's default solver package (MUMPS) is put in only for a direct factorization (it has no
    ILU or ICC)."""
    opts = PETSc.Options()
    for table in (scene_solver, DEFAULTS):
        for key, value in table.items():        # DEFAULTS has pc_type before the package
            db = _database()
            if (table is DEFAULTS and key == "pc_factor_mat_solver_type"
                    and db.get("pc_type") not in FACTOR_PCS):
                continue
            if key not in db:
                opts.setValue(key, value)
    db = _database()
    return {k: db.get(k, "") for k in set(scene_solver) | set(DEFAULTS)}


def _distributed() -> bool:
    """Whether the run's matrices are distributed (MPIAIJ: more than one rank)."""
    return PETSc.COMM_WORLD.getSize() > 1


def _tiny_setup(distributed: bool | None = None) -> None:
    """A KSP set up from the options on a 2 x 2 SPD matrix on this rank, of the run's type (MPIAIJ
    on several ranks, which PETSc's own factorizations cannot take); raises PETSc.Error."""
    A = PETSc.Mat().create(comm=PETSc.COMM_SELF)
    A.setSizes([2, 2])
    A.setType("mpiaij" if (_distributed() if distributed is None else distributed) else "seqaij")
    A.setPreallocationNNZ(2)
    ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
    try:
        A.setValues([0, 1], [0, 1], np.array([[2.0, -1.0], [-1.0, 2.0]]))
        A.assemble()
        ksp.setOperators(A)
        ksp.setFromOptions()
        ksp.setUp()             # factors (LU with the solver package); no solve, so no monitor
    finally:
        ksp.destroy()
        A.destroy()


def _works(distributed: bool | None = None) -> bool:
    try:
        _tiny_setup(distributed)
        return True
    except PETSc.Error:
        return False


def _known_type(kind: str, value: str) -> bool:
    """Whether this PETSc knows a KSP or PC type of that name."""
    obj = (PETSc.KSP() if kind == "ksp_type" else PETSc.PC()).create(comm=PETSc.COMM_SELF)
    try:
        obj.setType(value)
        return True
    except PETSc.Error:
        return False
    finally:
        obj.destroy()


def _works_with(name: str, value: str | None, distributed: bool | None = None) -> bool:
    """Whether the set-up works with option ``name`` set to ``value`` (None: left out)."""
    opts = PETSc.Options()
    old = _database()[name]
    if value is None:
        opts.delValue(name)
    else:
        opts.setValue(name, value)
    try:
        return _works(distributed)
    finally:
        opts.setValue(name, old)


def check_solver_options(command_line: set[str], scene_solver: dict[str, str]) -> None:
    """Raise OptionError when the options in force cannot set up a solver, naming the one to
    blame: a KSP or PC type this PETSc does not know, a solver package it was not built with
    (the set-up works with PETSc's own), or else the option set by the user (command line,
    then scene) whose removal makes the set-up work. ``command_line``: option names given there.
    """
    if _works():
        return
    db = _database()

    def fail(name: str, message: str) -> OptionError:
        source = "command line" if name in command_line else \
            "scene" if name in scene_solver else "default"
        return OptionError(name, source, f"{db[name]!r} {message}")

    unknown = "is not known to this PETSc (a misspelling, or a package it was not built with)"
    for kind in ("ksp_type", "pc_type"):
        if kind in db and not _known_type(kind, db[kind]):
            raise fail(kind, unknown)
    package = "pc_factor_mat_solver_type"
    if _distributed() and _works(distributed=False):
        name = package if package in db else "pc_type"
        instead = ("-pc_type bjacobi or asm (which factor each rank's block)"
                   if db.get("pc_type") in ("ilu", "icc") else
                   "-pc_factor_mat_solver_type mumps (or superlu_dist)")
        raise fail(name, f"cannot factor a matrix distributed over {PETSc.COMM_WORLD.getSize()} "
                         f"ranks (PETSc's own LU, Cholesky, ILU and ICC are serial): use {instead}")
    if package in db and db[package] != "petsc" and _works_with(package, "petsc", False):
        raise fail(package, "is not a solver package this PETSc can use here (not built with "
                            "it, or it cannot factor this kind of matrix)")
    for name in sorted(n for n in db if n in command_line or n in scene_solver):
        if name not in TYPE_OPTIONS and _works_with(name, None):
            raise fail(name, "is not a valid value")
    raise OptionError("", "", "PETSc cannot set up a linear solver from these options: "
                      + " ".join(f"-{k} {v}".rstrip() for k, v in sorted(db.items())))


def _petsc_library() -> ctypes.CDLL | None:
    """The PETSc shared library this process has loaded, for the calls petsc4py lacks."""
    try:
        with open("/proc/self/maps") as maps:
            paths = [line.split()[-1] for line in maps if "libpetsc" in line and ".so" in line]
        return ctypes.CDLL(paths[0]) if paths else None
    except (OSError, IndexError):
        return None


def unused_options() -> list[str] | None:
    """Names of the options that nothing has looked up so far (PetscOptionsLeftGet), or None
    when the library cannot be reached."""
    lib = _petsc_library()
    if lib is None or not hasattr(lib, "PetscOptionsLeftGet"):
        return None
    int_type = ctypes.c_int64 if np.dtype(PETSc.IntType).itemsize == 8 else ctypes.c_int32
    n = int_type()
    names = ctypes.POINTER(ctypes.c_char_p)()
    values = ctypes.POINTER(ctypes.c_char_p)()
    if lib.PetscOptionsLeftGet(None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values)):
        return None
    left = [names[i].decode() for i in range(n.value)]
    lib.PetscOptionsLeftRestore(None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values))
    return left


def unused_options_warning(command_line: set[str], scene_solver: dict[str, str]) -> str | None:
    """A warning naming the options the user set (command line, scene) that no solver used,
    with where each came from, or None."""
    left = [n for n in unused_options() or [] if n in command_line or n in scene_solver]
    if not left:
        return None
    named = [f"-{n} (command line)" if n in command_line else f"[solver] {n}" for n in left]
    return ("PETSc options never used (misspelt, or for a solver not in use): "
            + ", ".join(named))


#: pmm's default solver is direct (MUMPS LU) below this many unknowns and CG + GAMG from it
#: on (measured on the gravity column: at 61k unknowns LU takes 0.8 s and CG + GAMG 1.2 s, at
#: 243k 5.5 s and 2.9 s, with 0.94 and 0.62 GB; see docs/scaling.md)
DIRECT_MAX_UNKNOWNS = 150_000
ITERATIVE = {"ksp_type": "cg", "pc_type": "gamg", "ksp_norm_type": "unpreconditioned",
             "ksp_rtol": "1e-10"}
#: GAMG for plane elasticity, used whenever pc_type is gamg (the near-null space of rigid-body
#: motions is attached to the matrix): Chebyshev/Jacobi smoothing, 3 sweeps, with CG for the
#: eigenvalue estimate (the matrix is symmetric positive definite); CG also for the estimate
#: of the smoothed aggregation's prolongator smoother (PETSc's default there is 10 GMRES steps,
#: which hold a dozen fine-level vectors at once, unless the matrix is flagged SPD): 10 MiB
#: less per rank at the peak of a 2-rank set-up at 800k unknowns (41 iterations either way),
#: and at 59k unknowns 20 iterations instead of 46 on 1 and 2 ranks: the Lanczos estimate of
#: the largest eigenvalue is the sharper (docs/scaling.md, "GAMG's set-up on two ranks")
GAMG_DEFAULTS = {"mg_levels_ksp_type": "chebyshev", "mg_levels_pc_type": "jacobi",
                 "mg_levels_ksp_max_it": "3", "mg_levels_esteig_ksp_type": "cg",
                 "pc_gamg_esteig_ksp_type": "cg"}
#: ... and GAMG's coarse operators P^T A P freed of the intermediate products (A P and the
#: rows of P from other ranks) that PETSc keeps on every level so that the product can be
#: formed again for new values of A: a static solve never does (each builds its own KSP, and
#: GAMG rebuilds its levels unless -pc_gamg_reuse_interpolation is given, which then keeps
#: them). On 2 ranks the set-up keeps 0.37x the memory per rank (docs/scaling.md)
GAMG_PRODUCTS = {"mat_product_clear": "1"}


#: ... and, when the matrix is distributed (MPIAIJ, more than one rank), its P^T A P formed all
#: at once, without the intermediate A P of the rank's rows that PETSc's default forms: on 2
#: ranks GAMG's set-up then grows the resident size per rank by 0.66x as much (1.6M pieces:
#: the run's peak 0.89x), at about 2.3x the set-up's CPU time (docs/scaling.md). Only while a
#: distributed system is set up (``distributed_products``): PETSc's serial P^T A P has no such
#: algorithm and refuses the option, and a process may solve on one rank too (COMM_SELF)
GAMG_DISTRIBUTED_PRODUCTS = {"matptap_via": "allatonce"}


@contextmanager
def distributed_products(ksp: PETSc.KSP):
    """Within (the KSP's set-up), when ``ksp`` (options set) runs GAMG: GAMG_DISTRIBUTED_PRODUCTS
    in the options database where nothing set them, on more than one rank, and on any rank
    count the set-up's blocks mapped on their own (``memory.mapped_blocks``: what the set-up
    frees goes back to the system at once instead of staying in the heap beside what it
    allocates next); then the database and the heap's policy as before."""
    opts = PETSc.Options()
    added = []
    gamg = ksp.getPC().getType() == PETSc.PC.Type.GAMG
    if gamg and ksp.getComm().getSize() > 1:
        for key, value in GAMG_DISTRIBUTED_PRODUCTS.items():
            if not opts.hasName(key):
                opts.setValue(key, value)
                added.append(key)
    try:
        with memory.mapped_blocks() if gamg else nullcontext():
            yield
    finally:
        for key in added:
            opts.delValue(key)


def choose_default_solver(n_unknowns: int, scene_solver: dict[str, str],
                          symmetric: bool = True) -> str:
    """Set pmm's default solver for a system of about ``n_unknowns`` below what the command line
    and the scene's [solver] table set; call before ``apply_solver_options``. Returns the
    choice, to be logged.

    If neither picks ksp_type or pc_type, the default is direct below DIRECT_MAX_UNKNOWNS and
    CG + GAMG from it on, but only for a ``symmetric`` system (contact with slipping points is
    not: it stays direct). Whenever pc_type ends up gamg, GAMG_DEFAULTS fill what is not set,
    and GAMG_PRODUCTS unless the interpolation is to be reused."""
    opts = PETSc.Options()

    def picked(key: str) -> str | None:
        return opts.getString(key) if opts.hasName(key) else scene_solver.get(key)

    def fill(table: dict[str, str]) -> None:
        for key, value in table.items():
            if not opts.hasName(key) and key not in scene_solver:
                opts.setValue(key, value)

    if picked("ksp_type") is not None or picked("pc_type") is not None:
        choice = f"as given (-ksp_type {picked('ksp_type') or 'default'} " \
                 f"-pc_type {picked('pc_type') or 'default'})"
    elif n_unknowns >= DIRECT_MAX_UNKNOWNS and symmetric:
        fill(ITERATIVE)
        choice = f"CG + GAMG, pmm's default for {n_unknowns} unknowns (from {DIRECT_MAX_UNKNOWNS})"
    else:
        fill(DEFAULTS)
        why = "the system is not symmetric" if n_unknowns >= DIRECT_MAX_UNKNOWNS else \
            f"below {DIRECT_MAX_UNKNOWNS}"
        choice = f"direct (MUMPS LU), pmm's default for {n_unknowns} unknowns ({why})"
    if picked("pc_type") == "gamg":
        fill(GAMG_DEFAULTS)
        reuse = picked("pc_gamg_reuse_interpolation")
        if reuse is None or reuse.lower() in ("0", "false", "no"):
            fill(GAMG_PRODUCTS)
    return choice
