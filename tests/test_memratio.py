"""GAMG's all-at-once P^T A P is asked for only while a distributed system is set up
(pmm.solvers.options.distributed_products): PETSc's serial product has no such algorithm and
refuses the option. The distributed side is in tests/mpi/test_memratio_mpi.py."""

from __future__ import annotations

from petsc4py import PETSc

from pmm.solvers.options import GAMG_DISTRIBUTED_PRODUCTS, distributed_products


def _ksp(pc_type: str, comm) -> PETSc.KSP:
    ksp = PETSc.KSP().create(comm=comm)
    ksp.getPC().setType(pc_type)
    return ksp


def test_no_distributed_products_on_one_rank_or_without_gamg():
    opts = PETSc.Options()
    for pc_type, comm in (("gamg", PETSc.COMM_SELF), ("jacobi", PETSc.COMM_WORLD)):
        ksp = _ksp(pc_type, comm)
        try:
            with distributed_products(ksp):
                assert not any(opts.hasName(k) for k in GAMG_DISTRIBUTED_PRODUCTS)
        finally:
            ksp.destroy()

