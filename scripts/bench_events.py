#!/usr/bin/env python
"""Benchmark of a crack-growth event against a full rebuild, on any number of ranks.

The plate: 16 x 16 m, an inclined centre crack with a face pressure, fixed at the bottom and
pulled at the top, with about N pieces. One event grows the tip by three elements. Timed, each
the best of ``--repeat``, as the slowest rank:

- rebuild: ``discretize`` of the grown plate plus ``assemble_static`` (layout, contributions,
  matrix, vector);
- event: ``rediscretize`` plus ``reassemble_static``, which patches the previous system's owned
  rows (pmm.parallel.patch) on any number of ranks. As in the static stage, the previous
  discretization is not used again, so on a shared geometry its tables take the new ones
  (``in_place``; each repeat re-cuts a copy of it, made untimed, ``pmm.parallel.recut.copied``). The previous system is a patched one (it
  keeps its rows); the first event after a full assembly (on the rows the assembly kept, or
  on one rank its CSR) is reported apart ("first event"). As in the static stage, the
  previous system is not used again, so the event patches its arrays in place (``in_place``;
  each repeat gets a copy of it, made untimed); the event into new arrays is reported too
  ("into new arrays").

On more than one rank the geometry is shared over the ranks as the static stage shares it
(each rank cuts its window: ``discretize(problem, comm)``, summary ``geometry``: windows), and
the re-cut is the windowed one; the allocator is set as the command line sets it
(pmm.memory.return_freed_memory), and Open MPI's waiting ranks yield their core as the command
line makes them (pmm.parallel.waiting; ``OMPI_MCA_mpi_yield_when_idle=0`` in the environment
keeps busy waiting).

``--phases N``: after the repeats, N more events back to back (no rebuild between them), each
function of the event wrapped with process-time checkpoints: every rank's CPU ms per phase,
median and minimum (a collective's wait counts as CPU: Open MPI polls).

It checks that the patched system equals the rebuilt one (matrix and right-hand side, owned
rows, to 1e-13 of the largest entry). The goal: the event under 5% of the rebuild at 500k pieces
on 1 and 2 ranks.

    python scripts/bench_events.py --sizes 100k,500k
    mpirun -n 2 python scripts/bench_events.py --sizes 100k,500k --json /tmp/events.json
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time
from dataclasses import replace

import petsc4py

from pmm.parallel.waiting import OPEN_MPI_YIELD, yield_when_idle

yield_when_idle()       # as the command line does, before MPI starts
petsc4py.init(sys.argv)

import numpy as np  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.memory import return_freed_memory  # noqa: E402
from pmm.geometry.grid import SQRT3  # noqa: E402
from pmm.parallel.patch import owned_rows  # noqa: E402
from pmm.parallel.recut import copied  # noqa: E402
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,  # noqa: E402
                         body_polygon)
from pmm.static_assembly import assemble_static, reassemble_static  # noqa: E402

SIZE = 16.0
CRACK = np.array([[-0.71, -0.69], [0.7, 0.72]])
DIRECTION = np.array([0.35, -0.03]) / np.hypot(0.35, -0.03)


def plate(target_pieces: int) -> Problem:
    """The cracked plate with about ``target_pieces`` pieces."""
    h = float(np.sqrt(SIZE * SIZE / (SQRT3 / 4.0 * target_pieces)))
    a = SIZE / 2
    return Problem(h=h, bodies=[body_polygon([(-a, -a), (a, -a), (a, a), (-a, a)])],
                   body_material=np.array([0]), materials=[MaterialData(1e7, 0.3, 20e3)],
                   cracks=[CrackData(CRACK, pressure=1e4)],
                   dirichlet=[Dirichlet(np.array([[0, 0, -a, -a, a, -a]], float), "xy")],
                   neumann=[Neumann(np.array([[0, 0, -a, a, a, a]], float),
                                    traction=(0.0, 1e4))])


def grow(problem: Problem, length: float) -> tuple[Problem, np.ndarray]:
    """The plate after its tip grew by ``length`` (and the new segment)."""
    pts = problem.cracks[0].points
    to = pts[-1] + length * DIRECTION
    crack = replace(problem.cracks[0], points=np.vstack([pts, to]))
    return replace(problem, cracks=[crack]), np.stack([pts[-1], to])


def max_op():
    from mpi4py import MPI
    return MPI.MAX


def timed(comm, fn):
    """fn's result, its wall time and its CPU time (each the slowest rank's)."""
    comm.barrier()
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    t, c = time.perf_counter() - t0, time.process_time() - c0
    mpi = comm.tompi4py()
    return out, mpi.allreduce(t, op=max_op()), mpi.allreduce(c, op=max_op())


def difference(a, b, n_covers: int) -> tuple[float, float]:
    """Largest differences of the owned rows of two systems, relative to the largest entry
    (matrix, right-hand side), over the ranks."""
    ra, rb = owned_rows(a.A, a.b, 0), owned_rows(b.A, b.b, 0)
    diff = ra.csr(n_covers) - rb.csr(n_covers)
    da = np.abs(diff.data).max(initial=0.0)
    mpi = a.dist.comm.tompi4py()
    scale = mpi.allreduce(np.abs(rb.d_val).max(initial=0.0), op=max_op())
    fscale = mpi.allreduce(np.abs(rb.rhs).max(initial=0.0), op=max_op())
    dm = mpi.allreduce(float(da), op=max_op()) / scale
    df = mpi.allreduce(float(np.abs(ra.rhs - rb.rhs).max(initial=0.0)), op=max_op()) / fscale
    return dm, df


def consumable(assembly):
    """A patched system whose rows an in-place event may take: its rows copied (the PETSc
    objects shared, not to be destroyed)."""
    prev = copy.copy(assembly)
    prev.dist = copy.copy(assembly.dist)
    prev.dist.rows = assembly.dist.rows.copy()
    return prev


#: the event's phases timed by ``--phases``: (module, attribute, label); nested ones inside the
#: re-cut (pmm.parallel.recut) and the reassembly (pmm.static_assembly)
PHASES = [("pmm.parallel.recut", "recut", "re-cut: recut (pieces)"),
          ("pmm.parallel.recut", "update_covers", "re-cut: update_covers"),
          ("pmm.parallel.recut", "renumbered", "re-cut: renumbered (replicated covers)"),
          ("pmm.discretize", "spliced_edges", "re-cut: spliced_edges"),
          ("pmm.parallel.recut", "window_covers", "re-cut: window_covers"),
          ("pmm.fem.ghost", "ghost_pairs", "re-cut: ghost_pairs"),
          ("pmm.static_assembly", "build_layout", "reassembly: layout"),
          ("pmm.static_assembly", "static_contributions", "reassembly: contributions"),
          ("pmm.static_assembly", "patch_rows", "reassembly: patch_rows (with its agreement)"),
          ("pmm.static_assembly", "matrix_of_rows", "reassembly: PETSc's matrix creation"),
          ("pmm.parallel.petsc:Distributed", "attach_rigid_body_modes",
           "reassembly: rigid-body modes"),
          ("pmm.static_assembly", "vector_of_rows", "reassembly: right-hand side")]


def phase_times(comm, problem, disc, system, segment, n_events: int) -> dict:
    """Every rank's CPU ms per phase of ``n_events`` events back to back on copies of ``disc``
    and ``system``: {label: [[median, minimum] per rank]}."""
    import importlib
    times: dict[str, list[float]] = {}
    saved = []

    def timed_fn(fn, label):
        def wrapper(*args, **kwargs):
            c0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                times.setdefault(label, []).append(1e3 * (time.process_time() - c0))
        return wrapper

    for where, name, label in PHASES:
        mod, _, cls = where.partition(":")
        owner = importlib.import_module(mod)
        owner = getattr(owner, cls) if cls else owner
        saved.append((owner, name, getattr(owner, name)))
        setattr(owner, name, timed_fn(getattr(owner, name), label))
    mpi = comm.tompi4py()
    try:
        for _ in range(n_events):
            old = copied(disc) if disc.split is not None else disc
            prev = consumable(system)
            comm.barrier()
            c0 = time.process_time()
            d1, _ = rediscretize(problem, old, [segment], in_place=True)
            c1 = time.process_time()
            patched = reassemble_static(problem, d1, prev, comm, in_place=True)
            c2 = time.process_time()
            for label, t in (("event", c2 - c0), ("re-cut", c1 - c0), ("reassembly", c2 - c1)):
                times.setdefault(label, []).append(1e3 * t)
            patched.destroy()
            del old
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)
    mine = {k: [float(np.median(v)), float(np.min(v))] for k, v in times.items()}
    every = mpi.allgather(mine) if mpi.size > 1 else [mine]
    return {k: [e.get(k, [0.0, 0.0]) for e in every] for k in mine}


def run(target: int, comm, repeat: int, n_phase_events: int = 0) -> dict:
    mpi = comm.tompi4py() if comm.size > 1 else None     # windows on more than one rank
    p0 = plate(target)
    d0 = discretize(p0, mpi)
    base = assemble_static(p0, d0, comm)
    # a patched starting point (it keeps its rows, as after any earlier event)
    pa, seg_a = grow(p0, 1.5 * p0.h)
    da, _ = rediscretize(pa, d0, [seg_a], in_place=True)    # d0's arrays have no room: kept
    # the first event after a full assembly, in place as the static stage makes it (on one
    # rank it takes the assembly's CSR; on more it takes the owned rows the assembly kept)
    base_prev = consumable(base) if getattr(base.dist, "rows", None) is not None else base
    first, t_first, c_first = timed(
        comm, lambda: reassemble_static(pa, da, base_prev, comm, in_place=True))
    base.destroy()
    p1, seg = grow(pa, 3.0 * p0.h)
    best = {"rebuild": np.inf, "event": np.inf, "rebuild_cpu": np.inf, "event_cpu": np.inf,
            "new_arrays": np.inf}
    split = {}
    for _ in range(repeat):
        fresh, t_geom, c_geom = timed(comm, lambda: discretize(p1, mpi))
        full, t_asm, c_asm = timed(comm, lambda: assemble_static(p1, fresh, comm))
        if t_geom + t_asm < best["rebuild"]:
            best["rebuild"] = t_geom + t_asm
            split["rebuild"] = {"geometry": t_geom, **full.timings}
        best["rebuild_cpu"] = min(best["rebuild_cpu"], c_geom + c_asm)
        old = copied(da) if da.split is not None else da     # the re-cut takes its tables
        (d1, stats), t_regeom, c_regeom = timed(
            comm, lambda: rediscretize(p1, old, [seg], in_place=True))
        del old
        prev = consumable(first)
        patched, t_patch, c_patch = timed(
            comm, lambda: reassemble_static(p1, d1, prev, comm, in_place=True))
        again, t_new, _ = timed(comm, lambda: reassemble_static(p1, d1, first, comm))
        best["new_arrays"] = min(best["new_arrays"], t_regeom + t_new)
        again.destroy()
        if t_regeom + t_patch < best["event"]:
            best["event"] = t_regeom + t_patch
            split["event"] = {"geometry": t_regeom, **patched.timings}
        if c_regeom + c_patch < best["event_cpu"]:
            best["event_cpu"] = c_regeom + c_patch
            split["event_cpu"] = {"geometry": c_regeom, "assembly": c_patch}
        dm, df = difference(patched, full, d1.covers.n)
        full.destroy()
        patched.destroy()
    phases = phase_times(comm, p1, da, first, seg, n_phase_events) if n_phase_events else {}
    first.destroy()
    return {"target": target, "ranks": comm.size, "h": p0.h, "pieces": d1.n_pieces,
            "geometry": "whole" if d1.split is None else "windows",
            "covers": int(d1.covers.n), "event_stats": stats, "rebuild_s": best["rebuild"],
            "event_s": best["event"], "ratio": best["event"] / best["rebuild"],
            "rebuild_cpu_s": best["rebuild_cpu"], "event_cpu_s": best["event_cpu"],
            "cpu_ratio": best["event_cpu"] / best["rebuild_cpu"],
            "event_new_arrays_s": best["new_arrays"],
            "first_event_assembly_s": t_first, "first_event_assembly_cpu_s": c_first,
            "split": split, "load": os.getloadavg()[0],
            "yield_when_idle": os.environ.get(OPEN_MPI_YIELD),
            "matrix_difference": dm, "rhs_difference": df, "phases": phases}


def parse_size(text: str) -> int:
    text = text.strip().lower()
    scale = {"k": 1_000, "m": 1_000_000}.get(text[-1], 1)
    return int(float(text.rstrip("km")) * scale)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100k,500k")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    ap.add_argument("--allocator-as-loaded", action="store_true",
                    help="leave glibc's allocator as PETSc's libraries set it (the command line "
                         "restores glibc's own behaviour, pmm.memory.return_freed_memory)")
    ap.add_argument("--keep-freed", action="store_true",
                    help="diagnostic: the phases do not give freed pages back (no malloc_trim "
                         "as each phase ends), so that an event reuses the heap's pages instead "
                         "of faulting in fresh ones; not how pmm runs")
    ap.add_argument("--phases", type=int, default=0, metavar="N",
                    help="after the repeats, N events back to back with every rank's CPU ms "
                         "per phase (median / minimum)")
    args, _ = ap.parse_known_args(argv)
    comm = PETSc.COMM_WORLD
    if not args.allocator_as_loaded:
        return_freed_memory()       # as the command line does (pmm.cli)
    if args.keep_freed:
        import pmm.profiling
        import pmm.static_assembly
        pmm.profiling.trim = pmm.static_assembly.trim = lambda: None
    root = comm.rank == 0
    results = []
    for s in [x for x in args.sizes.split(",") if x.strip()]:
        r = run(parse_size(s), comm, args.repeat, args.phases)
        results.append(r)
        if root:
            st, sp = r["event_stats"], r["split"]
            fmt = lambda d: ", ".join(f"{k} {v:.4f}" for k, v in d.items()  # noqa: E731
                                      if k != "reused")
            print(f"== {s} pieces on {comm.size} rank(s): {r['pieces']} pieces, {r['covers']} "
                  f"covers ({r['geometry']} geometry), the event re-cut "
                  f"{st['triangles_recut']} triangles and re-found {st['covers_refound']} covers")
            print(f"  rebuild {r['rebuild_s']:.4f} s ({fmt(sp['rebuild'])})")
            print(f"  event   {r['event_s']:.4f} s ({fmt(sp['event'])}; "
                  f"{'patched' if sp['event']['reused'] else 'ASSEMBLED IN FULL'})")
            print(f"  event/rebuild {r['ratio']:.3f} (goal <= 0.05 at 500k); CPU time "
                  f"{r['event_cpu_s']:.4f} / {r['rebuild_cpu_s']:.4f} s = {r['cpu_ratio']:.3f} "
                  f"(re-cut {sp['event_cpu']['geometry']:.4f}, reassembly "
                  f"{sp['event_cpu']['assembly']:.4f}); load {r['load']:.1f}; Open MPI "
                  f"yields when idle: {r['yield_when_idle']}"
                  f"{'; --keep-freed' if args.keep_freed else ''}")
            print(f"  the event into new arrays (not in place) {r['event_new_arrays_s']:.4f} s = "
                  f"{r['event_new_arrays_s'] / r['rebuild_s']:.3f} of the rebuild")
            print(f"  the first event after a full assembly: its assembly "
                  f"{r['first_event_assembly_s']:.4f} s, CPU {r['first_event_assembly_cpu_s']:.4f}"
                  f" s (in place, on the rows the assembly kept)")
            print(f"  patched - rebuilt: matrix {r['matrix_difference']:.1e}, right-hand side "
                  f"{r['rhs_difference']:.1e} (of the largest entry)")
            if r["phases"]:
                print(f"  CPU ms per phase, {args.phases} events back to back (median / minimum "
                      f"per rank):")
                for label, per_rank in r["phases"].items():
                    cells = "  ".join(f"rank {k}: {a:5.1f} / {b:5.1f}"
                                      for k, (a, b) in enumerate(per_rank))
                    print(f"    {label:46s} {cells}")
    if root:
        print("\nsize | ranks | pieces | rebuild s | event s | event/rebuild | CPU ratio")
        for r in results:
            print(f"{r['target']} | {r['ranks']} | {r['pieces']} | {r['rebuild_s']:.4f} | "
                  f"{r['event_s']:.4f} | {r['ratio']:.3f} | {r['cpu_ratio']:.3f}")
        if args.json:
            with open(args.json, "w") as f:
                json.dump(results, f, indent=2, default=float)
    bad = any(r["matrix_difference"] > 1e-13 or r["rhs_difference"] > 1e-13
              or not r["split"]["event"]["reused"] for r in results)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
