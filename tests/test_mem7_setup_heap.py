"""The solver set-up's heap policy (pmm.memory.mapped_blocks, used by
pmm.solvers.options.distributed_products whenever the preconditioner is GAMG): the heap is
trimmed first, blocks from SETUP_MMAP_THRESHOLD up get their own mapping within (so what the
set-up frees goes back to the system at once), and pmm's policy holds again afterwards."""

from __future__ import annotations

import ctypes

import pytest
from petsc4py import PETSc

from pmm import memory
from pmm.solvers.options import distributed_products


class FakeLibc:
    def __init__(self):
        self.calls = []

    def malloc_trim(self, pad):
        self.calls.append(("trim", pad))
        return 1

    def mallopt(self, param, value):
        self.calls.append(("mallopt", param, value))
        return 1


def test_trim_first_then_mapped_blocks_then_the_policy_again(monkeypatch):
    fake = FakeLibc()
    monkeypatch.setattr(memory, "_glibc", lambda: fake)
    with memory.mapped_blocks():
        assert fake.calls == [("trim", 0),
                              ("mallopt", memory.M_MMAP_THRESHOLD, memory.SETUP_MMAP_THRESHOLD)]
    assert ("mallopt", memory.M_MMAP_THRESHOLD, memory.MMAP_THRESHOLD) in fake.calls[2:]
    assert memory.SETUP_MMAP_THRESHOLD < memory.MMAP_THRESHOLD


def test_the_policy_comes_back_after_an_error(monkeypatch):
    fake = FakeLibc()
    monkeypatch.setattr(memory, "_glibc", lambda: fake)
    with pytest.raises(RuntimeError):
        with memory.mapped_blocks():
            raise RuntimeError("set-up failed")
    assert fake.calls[-2:] == [("mallopt", memory.M_MMAP_THRESHOLD, memory.MMAP_THRESHOLD),
                               ("mallopt", memory.M_TRIM_THRESHOLD, memory.TRIM_THRESHOLD)]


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
    if size >= memory.MMAP_THRESHOLD:
        pytest.skip("the heap holds too much free memory to tell the policies apart")
    return size


def _ksp(pc_type: str) -> PETSc.KSP:
    ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
    ksp.getPC().setType(pc_type)
    return ksp


@pytest.mark.skipif(memory._glibc() is None or not hasattr(memory._glibc(), "mallinfo2"),
                    reason="glibc 2.33 or later only")
def test_gamg_set_up_maps_mid_sized_blocks_and_nothing_else_does():
    assert memory.return_freed_memory()
    assert not _mapped_after_malloc(_beyond_the_free_heap())
    gamg, lu = _ksp("gamg"), _ksp("lu")
    try:
        with distributed_products(gamg):
            assert _mapped_after_malloc(_beyond_the_free_heap())
        assert not _mapped_after_malloc(_beyond_the_free_heap())
        with distributed_products(lu):
            assert not _mapped_after_malloc(_beyond_the_free_heap())
    finally:
        gamg.destroy()
        lu.destroy()
