"""The solver set-up's heap policy (pmm.memory.mapped_blocks, used by
pmm.solvers.options.distributed_products whenever the preconditioner is GAMG): the heap is
trimmed first, within it a block from SETUP_MMAP_THRESHOLD up that the heap's free chunks cannot
hold gets its own mapping (so what the set-up frees goes back to the system at once), and pmm's
policy holds again afterwards (also after an error)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from pmm import memory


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


#: run in a fresh process, whose heap holds little free memory: glibc serves a block from the
#: heap's free chunks first, whatever its size, so only a block larger than them shows the policy
CHECK = """
import ctypes
from petsc4py import PETSc
from pmm import memory
from pmm.solvers.options import distributed_products

class MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd",
                                               "usmblks", "fsmblks", "uordblks", "fordblks",
                                               "keepcost")]

libc = memory._glibc()
libc.mallinfo2.restype = MallInfo2
libc.malloc.restype = ctypes.c_void_p

def mapped() -> bool:
    size = max(4 * memory.SETUP_MMAP_THRESHOLD, libc.mallinfo2().fordblks + (1 << 20))
    assert size < memory.MMAP_THRESHOLD, size
    before = libc.mallinfo2().hblks
    p = libc.malloc(ctypes.c_size_t(size))
    try:
        return libc.mallinfo2().hblks == before + 1
    finally:
        libc.free(ctypes.c_void_p(p))

def ksp(pc_type):
    k = PETSc.KSP().create(comm=PETSc.COMM_SELF)
    k.getPC().setType(pc_type)
    return k

assert memory.return_freed_memory()
gamg, lu = ksp("gamg"), ksp("lu")
seen = [mapped()]
with distributed_products(gamg):
    seen.append(mapped())
seen.append(mapped())
with distributed_products(lu):
    seen.append(mapped())
print(seen)
"""


@pytest.mark.skipif(memory._glibc() is None or not hasattr(memory._glibc(), "mallinfo2"),
                    reason="glibc 2.33 or later only")
def test_gamg_set_up_maps_mid_sized_blocks_and_nothing_else_does():
    out = subprocess.run([sys.executable, "-c", CHECK], check=True, capture_output=True,
                         text=True).stdout
    assert out.split() == ["[False,", "True,", "False,", "False]"]
