"""Give freed memory back to the system, so that a run's resident size falls when a phase frees
its arrays.

SuperLU_DIST, which PETSc links, switches off two things in glibc's allocator when it is
loaded (``mallopt(M_MMAP_MAX, 0)`` and ``mallopt(M_TRIM_THRESHOLD, -1)``): large blocks are no
longer mapped on their own, and the top of the heap is never given back. A pmm process then
keeps every page it ever used: what the geometry or the assembly frees stays resident (the
solve may reuse it, or not), and the peak per rank is the sum of the phases' transients, not the
largest of them. ``return_freed_memory`` restores glibc's own behaviour (blocks from
``MMAP_THRESHOLD`` up are mapped and unmapped on their own, a free top of the heap beyond
``TRIM_THRESHOLD`` is trimmed); ``trim`` gives back the free pages inside the heap too, at a
point where much has just been freed; ``mapped_blocks`` maps far smaller blocks on their own
for a while (a solver's set-up, which frees and allocates many mid-sized blocks). All do
nothing where the C library is not glibc.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache

#: mallopt parameters (glibc's malloc.h)
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD, M_MMAP_MAX = -1, -3, -4
#: blocks from this size up get their own mapping, returned to the system when freed. glibc's
#: default starts at 128 KiB and rises to 32 MiB as blocks are freed; setting any of these fixes
#: it, so this is where the default ends. Lower costs time: every array above it is mapped
#: afresh and its pages faulted in (at 4 MiB a 400k-piece run spent 5 s more in the kernel,
#: against 8 s of its own work); below it freed blocks stay for reuse until ``trim``
MMAP_THRESHOLD = 32 << 20
#: a free top of the heap beyond this is given back (glibc's dynamic default: 2 x the above)
TRIM_THRESHOLD = 64 << 20
#: at most this many mapped blocks at once (glibc's default)
MMAP_MAX = 65536
#: while a solver is set up (``mapped_blocks``), a block from this size up that the heap's free
#: chunks cannot hold gets its own mapping instead of growing the heap:
#: GAMG's set-up frees its intermediate products (the graph, the coarsening's matrices, the
#: first level's A P) while it allocates the next, and within the heap the next seldom fits in
#: the holes, so the holes stay resident beside it; mapped, each is given back when freed. On 2
#: ranks at 400k unknowns the set-up's peak above what it keeps falls from 25 to 13 MiB per rank
#: (1 rank: 10 -> 3), at 5-10 % more set-up CPU (docs/scaling.md)
SETUP_MMAP_THRESHOLD = 256 << 10


@lru_cache(maxsize=1)
def _glibc() -> ctypes.CDLL | None:
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return None
    return libc if hasattr(libc, "mallopt") and hasattr(libc, "malloc_trim") else None


def return_freed_memory() -> bool:
    """Undo what a library switched off in glibc's allocator (see the module's note): large
    blocks mapped on their own again, the heap's free top trimmed. Call after PETSc is loaded;
    returns whether it could (glibc)."""
    libc = _glibc()
    if libc is None:
        return False
    return bool(libc.mallopt(M_MMAP_MAX, MMAP_MAX) and libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)
                and libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


@contextmanager
def mapped_blocks(threshold: int = SETUP_MMAP_THRESHOLD) -> Iterator[None]:
    """Within: the heap's free pages given back first, then a block from ``threshold`` bytes up
    that the heap's free chunks cannot hold mapped on its own (returned to the system as soon
    as it is freed) instead of growing the heap; then pmm's policy
    (``return_freed_memory``) again. For a phase that allocates and frees many mid-sized blocks,
    such as a solver's set-up. Does nothing where the C library is not glibc."""
    libc = _glibc()
    if libc is None:
        yield
        return
    libc.malloc_trim(0)
    libc.mallopt(M_MMAP_THRESHOLD, threshold)
    try:
        yield
    finally:
        return_freed_memory()


def trim() -> None:
    """Give the heap's free pages back to the system (glibc's malloc_trim), after a phase that
    freed much in blocks below MMAP_THRESHOLD (pmm.profiling does it as each phase ends)."""
    libc = _glibc()
    if libc is not None:
        libc.malloc_trim(0)
