"""pmm: the numerical manifold method for slope failure as crack propagation, on PETSc."""

__version__ = "0.1.0"
