"""Solvers: the static KSP solve (PETSc)."""
