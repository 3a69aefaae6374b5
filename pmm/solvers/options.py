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
