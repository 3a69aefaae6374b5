"""PETSc options: the command line beats the scene's [solver] table, which beats pmm's defaults."""

from __future__ import annotations

from petsc4py import PETSc

DEFAULTS = {"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"}


def apply_solver_options(scene_solver: dict[str, str]) -> dict[str, str]:
    """Fill the global options database below what the command line set; return the result."""
    opts = PETSc.Options()
    for table in (scene_solver, DEFAULTS):
        for key, value in table.items():
            if not opts.hasName(key):
                opts.setValue(key, value)
    return {k: opts.getString(k, "") for k in set(scene_solver) | set(DEFAULTS)}


#: pmm's default solver is direct (MUMPS LU) below this many unknowns and CG + GAMG from it
#: on (measured on the gravity column: at 61k unknowns LU takes 0.8 s and CG + GAMG 1.2 s, at
#: 243k 5.5 s and 2.9 s, with 0.94 and 0.62 GB; see docs/scaling.md)
DIRECT_MAX_UNKNOWNS = 150_000
ITERATIVE = {"ksp_type": "cg", "pc_type": "gamg", "ksp_norm_type": "unpreconditioned",
             "ksp_rtol": "1e-10"}
#: GAMG for plane elasticity, used whenever pc_type is gamg (the near-null space of rigid-body
#: motions is attached to the matrix): Chebyshev/Jacobi smoothing, 3 sweeps, with CG for the
#: eigenvalue estimate (the matrix is symmetric positive definite)
GAMG_DEFAULTS = {"mg_levels_ksp_type": "chebyshev", "mg_levels_pc_type": "jacobi",
                 "mg_levels_ksp_max_it": "3", "mg_levels_esteig_ksp_type": "cg"}


def choose_default_solver(n_unknowns: int, scene_solver: dict[str, str],
                          symmetric: bool = True) -> str:
    """Set pmm's default solver for a system of about ``n_unknowns`` below what the command line
    and the scene's [solver] table set; call before ``apply_solver_options``. Returns the
    choice, to be logged.

    If neither picks ksp_type or pc_type, the default is direct below DIRECT_MAX_UNKNOWNS and
    CG + GAMG from it on, but only for a ``symmetric`` system (contact with slipping points is
    not: it stays direct). Whenever pc_type ends up gamg, GAMG_DEFAULTS fill what is not set."""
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
    return choice
