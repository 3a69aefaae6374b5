"""Distribution of covers and pieces over MPI ranks, and the PETSc objects built on it."""
