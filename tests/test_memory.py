"""Freed memory leaves the process once pmm has restored glibc's allocator (pmm.memory): a
library that PETSc loads configures it to keep every page it was ever given."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from petsc4py import PETSc  # noqa: F401 - loads the library that switches the return off

from pmm.memory import MMAP_THRESHOLD, return_freed_memory, trim

ROOT = Path(__file__).resolve().parents[1]


def rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    pytest.skip("no /proc/self/status")


@pytest.fixture
def glibc():
    if not return_freed_memory():
        pytest.skip("the C library is not glibc")


#: in a fresh process (this one's heap may hold free blocks from earlier tests, which a large
#: array would reuse): MiB resident after allocating 64 MiB and after freeing it
FRESH = """
import numpy as np
from petsc4py import PETSc
from pmm.memory import return_freed_memory
return_freed_memory()
def rss():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
before = rss()
big = np.ones(64 << 17)
held = rss() - before
del big
print(held, rss() - before)
"""


def fresh_process() -> tuple[float, float]:
    out = subprocess.run([sys.executable, "-c", FRESH], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    held, left = map(float, out.stdout.split())
    return held, left


def test_a_freed_large_array_leaves_the_process(glibc):
    held, left = fresh_process()
    assert held > 60 and left < 4


def test_trim_gives_back_the_free_pages_inside_the_heap(glibc):
    size = MMAP_THRESHOLD // 128            # blocks from the heap, not mapped on their own
    blocks = [np.ones(size // 8) for _ in range(256)]     # 64 MiB in all
    top = np.ones(size // 8)                # keeps the heap's top in use: no trimming at free
    high = rss_mib()
    del blocks
    trim()
    assert high - rss_mib() > 48
    del top
