#!/usr/bin/env python
"""Resident memory of GAMG's set-up alone, per rank, and where in the set-up it peaks.

Loads a system written by ``scripts/bench_memory.py --dump K FILE`` (the matrix with block size
2, the right-hand side, the three rigid-body near-null vectors), sets up and solves it with
pmm's CG + GAMG options (GAMG_DEFAULTS, GAMG_PRODUCTS, all-at-once products on several ranks;
options after FILE go to PETSc and win), and prints for every rank the resident size before the
set-up (heap trimmed), the peak of the set-up above it, what it keeps once the heap is trimmed,
the set-up's and the solve's CPU time, and the iterations.

``--where``: a second process samples this one's VmRSS every 2 ms while PETSc writes its
``-log_trace``; the samples are matched to the innermost PETSc events running then, so the
peak is named by the events (rank 0 only; the set-up runs slower).

    python scripts/bench_memory.py --pieces 800k --crack --dump 2 /tmp/A.bin \\
        -ksp_type cg -pc_type gamg -ksp_norm_type unpreconditioned -ksp_rtol 1e-10
    [mpirun -n 2] python scripts/gamg_setup_memory.py /tmp/A.bin [--where] [PETSc options]
"""

from __future__ import annotations

import bisect
import ctypes
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SAMPLER = """
import sys, time
pid, out = sys.argv[1], open(sys.argv[2], "w")
while True:
    try:
        s = open(f"/proc/{pid}/status").read()
    except OSError:
        break
    i = s.index("VmRSS:")
    out.write(f"{time.time():.4f} {int(s[i + 6:s.index('kB', i)])}\\n")
    out.flush()
    time.sleep(0.002)
"""


def _kib(key: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0
    raise KeyError(key)


def where(samples: Path, trace: Path, t_mark: float, depth: int = 3) -> list[str]:
    """Lines naming the events running at the set-up's peak, and the resident size when each
    step (events ``depth`` deep) first runs, in order (MiB above the first sample)."""
    ev = []
    for line in trace.read_text().splitlines():
        m = re.match(r"\s*\[\d+\]\s+([\d.e+-]+) Event (begin|end): (\S+)", line)
        if m:
            ev.append((float(m.group(1)), m.group(2), m.group(3)))
    offset = t_mark - next(t for t, _, n in ev if n == "MARK_SETUP")
    times, stacks, stack = [], [], []
    for t, kind, name in ev:
        if kind == "begin":
            stack.append(name)
        elif name in stack:
            stack.remove(name)
        times.append(t + offset)
        stacks.append(" > ".join(n for n in stack if n not in ("KSPSetUp", "PCSetUp")))
    rows = [tuple(map(float, line.split())) for line in samples.read_text().splitlines()]
    rows = [(t, r / 1024.0) for t, r in rows if t >= t_mark]
    if not rows:
        return ["no samples"]
    base = rows[0][1]
    at = lambda t: stacks[max(bisect.bisect_right(times, t) - 1, 0)]  # noqa: E731
    peak = max(rows, key=lambda r: r[1])
    out = [f"peak +{peak[1] - base:.1f} MiB in {at(peak[0])}"]
    seen: dict[str, float] = {}         # the resident size when each step first runs
    for t, r in rows:
        key = " > ".join(at(t).split(" > ")[:depth])
        seen.setdefault(key, r)
    out += [f"  {r - base:+7.1f} when first in {key or '(outside the set-up)'}"
            for key, r in seen.items()]
    return out


def main(argv: list[str]) -> int:
    path, rest = Path(argv[0]), argv[1:]
    trace_where = "--where" in rest
    rest = [a for a in rest if a != "--where"]
    tmp = Path(tempfile.mkdtemp(prefix="pmm-gamg-")) if trace_where else None
    if tmp is not None:
        rest += ["-log_trace", str(tmp / "trace")]
    import petsc4py
    petsc4py.init([sys.argv[0]] + rest)
    from petsc4py import PETSc

    from pmm import memory
    from pmm.solvers import options as so

    memory.return_freed_memory()
    comm = PETSc.COMM_WORLD
    viewer = PETSc.Viewer().createBinary(str(path), "r", comm=comm)
    A = PETSc.Mat().create(comm=comm)
    A.setBlockSize(2)
    A.setType("aij")
    A.load(viewer)
    b = A.createVecLeft()
    b.load(viewer)
    modes = []
    for _ in range(3):
        v = A.createVecRight()
        v.load(viewer)
        modes.append(v)
    viewer.destroy()
    A.setNearNullSpace(PETSc.NullSpace().create(vectors=modes, comm=comm))
    opts = PETSc.Options()
    for table in (so.ITERATIVE, so.GAMG_DEFAULTS, so.GAMG_PRODUCTS):
        for key, value in table.items():
            if not opts.hasName(key):
                opts.setValue(key, value)
    ksp = PETSc.KSP().create(comm=comm)
    ksp.setOperators(A)
    ksp.setFromOptions()
    x = A.createVecRight()
    memory.trim()
    sampler = None
    if tmp is not None and comm.getRank() == 0:
        sampler = subprocess.Popen([sys.executable, "-c", SAMPLER, str(os.getpid()),
                                    str(tmp / "rss")])
        time.sleep(0.5)
    mark = PETSc.Log.Event("MARK_SETUP")
    mark.begin()
    t_mark = time.time()
    mark.end()
    before = _kib("VmRSS")
    Path("/proc/self/clear_refs").write_text("5")
    c0 = time.process_time()
    with so.distributed_products(ksp):
        ksp.setUp()
    c1 = time.process_time()
    peak = _kib("VmHWM") - before
    if sampler is not None:
        time.sleep(0.2)
        sampler.kill()
    memory.trim()
    kept = _kib("VmRSS") - before
    ksp.solve(b, x)
    c2 = time.process_time()
    r = b.duplicate()
    A.mult(x, r)
    r.aypx(-1.0, b)
    residual = r.norm() / b.norm()
    mine = (before, peak, kept, c1 - c0, c2 - c1)
    from mpi4py import MPI
    ranks = MPI.COMM_WORLD.gather(mine)
    if comm.getRank() == 0:
        print(f"{A.getSize()[0]} unknowns on {comm.getSize()} rank(s), options: "
              f"{' '.join(a for a in argv[1:] if a != '--where') or '(pmm defaults)'}: "
              f"{ksp.getIterationNumber()} iterations, relative residual {residual:.3e}, "
              f"{ksp.getPC().getMGLevels()} levels")
        for k, (bf, pk, kp, cs, cv) in enumerate(ranks):
            print(f"  rank {k}: before {bf:.1f} MiB, set-up peak +{pk:.1f}, kept +{kp:.1f}; "
                  f"CPU set-up {cs:.2f} s, solve {cv:.2f} s")
    ksp.destroy()
    if tmp is not None and comm.getRank() == 0:
        ctypes.CDLL(None).fflush(None)      # PETSc's trace file, written through C stdio
        print("\n".join(where(tmp / "rss", tmp / "trace.0", t_mark)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
