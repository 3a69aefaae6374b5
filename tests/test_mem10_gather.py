"""The solution's values at a rank's covers and the whole solution on every rank (the tips'
surroundings) are made beside GAMG's hierarchy at the end of a solve, where the run's peak
is: each must cost about its own array, not the index and buffer arrays of a PETSc scatter
of all of it (before: 6.5x the rank's values, and the whole vector twice on 2 ranks, five
times on one). Also run by tests/mpi/test_mem10_gather_mpi.py on 2 ranks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.memory import return_freed_memory, trim  # noqa: E402
from pmm.parallel.layout import Layout  # noqa: E402
from pmm.parallel.petsc import Distributed  # noqa: E402
from pmm.solvers.static import gather_everywhere  # noqa: E402

N_COVERS = 1_500_000        # 24 MB of values in all: far above the allocator's noise
CLEAR_REFS = Path("/proc/self/clear_refs")


def _status_mib(key: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0
    raise KeyError(key)


def peak_rise(fn):
    """fn's result and how far the resident size rose above where it started while it ran
    (MiB; the kernel's high-water mark reset first, freed pages given back)."""
    trim()
    PETSc.COMM_WORLD.tompi4py().barrier()
    start = _status_mib("VmRSS")
    CLEAR_REFS.write_text("5")
    out = fn()
    return out, _status_mib("VmHWM") - start


def solution_like(n_covers: int = N_COVERS) -> PETSc.Vec:
    """A distributed vector of 2 values per cover, value = global dof index + 0.25."""
    x = PETSc.Vec().createMPI(2 * n_covers, bsize=2, comm=PETSc.COMM_WORLD)
    lo, hi = x.getOwnershipRange()
    x.setArray(np.arange(lo, hi) + 0.25)
    return x


def distributed_on(x: PETSc.Vec, ghosts: np.ndarray) -> Distributed:
    """A Distributed whose layout owns x's covers and has ``ghosts`` (global cover ids) after
    them."""
    lo, hi = (r // 2 for r in x.getOwnershipRange())
    n = x.getSize() // 2
    ghosts = np.setdiff1d(ghosts, np.arange(lo, hi))
    none = np.zeros((0, 3), np.int64)
    layout = Layout(PETSc.COMM_WORLD.rank, PETSc.COMM_WORLD.size, n, lo, hi,
                    np.concatenate([np.arange(lo, hi), ghosts]), np.zeros(0, np.int64), none,
                    none)
    return Distributed(layout, PETSc.COMM_WORLD)


needs_proc = pytest.mark.skipif(not CLEAR_REFS.exists(), reason="needs Linux's clear_refs")


def check_gather() -> None:
    return_freed_memory()
    x = solution_like()
    whole, rise = peak_rise(lambda: gather_everywhere(x))
    assert whole.shape == (N_COVERS, 2)
    assert np.array_equal(whole.ravel(), np.arange(2 * N_COVERS) + 0.25)
    assert rise < 1.5 * whole.nbytes / 2**20, (rise, whole.nbytes / 2**20)
    x.destroy()


def check_local_values() -> None:
    return_freed_memory()
    x = solution_like()
    comm = PETSc.COMM_WORLD
    ghosts = (np.arange(0, N_COVERS, 997) if comm.size > 1 else np.zeros(0, np.int64))
    dist = distributed_on(x, ghosts)
    covers = dist.layout.local_covers
    for _ in range(2):          # the ghosts' index set made at the first call, kept
        vals, rise = peak_rise(lambda: dist.local_values(x))
        assert vals.shape == (len(covers), 2)
        assert np.array_equal(vals, 2 * covers[:, None] + np.arange(2) + 0.25)
        assert rise < 1.5 * vals.nbytes / 2**20, (rise, vals.nbytes / 2**20)
        del vals
    dist.destroy()
    x.destroy()


@needs_proc
def test_the_whole_solution_costs_one_array():
    check_gather()


@needs_proc
def test_the_cover_values_cost_one_array():
    check_local_values()
