"""GAMG's set-up with its blocks mapped on their own (pmm.memory.mapped_blocks) on every rank:
every solve's set-up runs within it, a mid-sized block is mapped within it and not after,
and the answer is one rank's. Run with mpirun -n 2 (also passes on one rank)."""

from __future__ import annotations

import ctypes
from contextlib import contextmanager

import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from pmm import memory  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.solvers.options import choose_default_solver  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

from test_solver_mpi import column, forget_solver  # noqa: E402


class MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd",
                                               "usmblks", "fsmblks", "uordblks", "fordblks",
                                               "keepcost")]


def _mapped_after_malloc(size: int) -> bool:
    """Whether a block of ``size`` bytes (more than the heap's free bytes: its free chunks and
    its top cannot hold it, so glibc must grow the heap or map it) gets a mapping of its own."""
    libc = memory._glibc()
    libc.mallinfo2.restype = MallInfo2
    libc.malloc.restype = ctypes.c_void_p
    before = libc.mallinfo2().hblks
    p = libc.malloc(ctypes.c_size_t(size))
    try:
        return libc.mallinfo2().hblks == before + 1
    finally:
        libc.free(ctypes.c_void_p(p))


def _beyond_the_free_heap() -> int:
    """A block size larger than the heap's free bytes and below pmm's MMAP_THRESHOLD."""
    libc = memory._glibc()
    libc.mallinfo2.restype = MallInfo2
    size = max(4 * memory.SETUP_MMAP_THRESHOLD, libc.mallinfo2().fordblks + (1 << 20))
    assert size < memory.MMAP_THRESHOLD     # a fresh process's heap; no skip on one rank only
    return size


def test_every_rank_sets_up_gamg_with_mapped_blocks(monkeypatch):
    assert memory._glibc() is not None and hasattr(memory._glibc(), "mallinfo2")
    assert memory.return_freed_memory()
    entered, seen = [], []
    inner = memory.mapped_blocks

    @contextmanager
    def counted(*args):
        entered.append(True)
        with inner(*args):
            seen.append(_mapped_after_malloc(_beyond_the_free_heap()))
            yield

    monkeypatch.setattr(memory, "mapped_blocks", counted)
    problem = column()
    disc = discretize(problem)
    forget_solver()
    try:
        assert "GAMG" in choose_default_solver(10**6, {})
        par = solve_static(problem, disc, PETSc.COMM_WORLD, gather_all=True)
        ser = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    finally:
        forget_solver()
    assert entered == [True, True] and seen == [True, True]
    assert not _mapped_after_malloc(_beyond_the_free_heap())
    assert all(MPI.COMM_WORLD.allgather(seen == [True, True]))
    scale = np.abs(ser.all_cover_u).max()
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-7 * scale
