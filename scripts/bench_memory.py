#!/usr/bin/env python
"""Peak resident memory per rank of a production run, phase by phase.

Runs the gravity column without cracks (10 m x 40 m, sides on rollers, base fixed) through
the command line's own path (``pmm.cli.main``: scene, static stage, output), with h chosen for
about ``--pieces`` pieces, and reports for every rank the peak RSS (VmHWM) of the whole run and
of each of pmm's phases (geometry, assembly, solve, output; "setup" is everything outside
them: imports, the scene, the summary). The peak of a phase is found by resetting the kernel's
high-water mark (``/proc/self/clear_refs``) at every phase boundary, so it is the largest
resident size reached while that phase was the innermost one running.

The measure is the resident set size: a library's pages that several processes map (the code of
PETSc, numpy, MPI, ...) count in full in every rank, as they do on a node that runs one rank.
Each rank's resident memory when the imports are done and at the end is also split (private
against shared pages, heap against mapped files, the proportional share PSS, MPI's shared-memory
segments); the kernel keeps a high-water mark of the RSS only, so the peaks are RSS.

    python scripts/bench_memory.py --pieces 1.6m --json /tmp/mem-1.json
    mpirun -n 2 python scripts/bench_memory.py --pieces 1.6m --json /tmp/mem-2.json
    python scripts/bench_memory.py --compare /tmp/mem-1.json /tmp/mem-2.json   # the ratio
    python scripts/bench_memory.py --pieces 400k --crack
    python scripts/bench_memory.py --pieces 400k --crack --timeline   # where the peak is

``--crack``: the column pulled on top with an inclined crack in its middle, judged by the
interaction integral, that grows once (one event, then the tips are judged again): the
crack's faces in contact (open-close iteration), the tips' surroundings, a re-cut.

Unknown arguments go to the run (PETSc options); without them the run takes pmm's default
solver (CG + GAMG above 150k unknowns). The ratio is the largest per-rank peak of the second
file over that of the first. Each rank's CPU time (user and system) is recorded too: on a
loaded machine it is a better measure of cost than the summary's wall times.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

SQRT3 = np.sqrt(3.0)
WIDTH, HEIGHT = 10.0, 40.0
OFFSET = (0.013, 0.017)

SCENE = """
[scene]
name = "column"
plane = "strain"
gravity = 9.81

[mesh]
size = {h!r}

[material]
young = 30e6
poisson = 0.3
unit_weight = 20e3

[domain]
boundary = [[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}]]

[[supports]]
side = "bottom"
fix = "xy"

[[supports]]
side = "left"
fix = "x"

[[supports]]
side = "right"
fix = "x"

[analysis]
dynamic = "off"
"""


#: what --crack adds: a 2 m crack at 30 degrees in the middle, tension on top, one event
CRACK = """
[[cracks]]
points = [[{cx0}, {cy0}], [{cx1}, {cy1}]]

[[loads]]
side = "top"
traction = [0.0, 2.0e6]

[fracture]
method = "interaction_integral"
growth_length = 0.5
max_events = 1
"""
CRACK_STRENGTH = "tensile_strength = 1.0e3\n"


def parse_count(text: str) -> int:
    text = text.strip().lower()
    scale = {"k": 1_000, "m": 1_000_000}.get(text[-1:], 1)
    return int(float(text.rstrip("km")) * scale)


def column_scene(pieces: int, crack: bool = False) -> str:
    h = float(np.sqrt(4.0 * WIDTH * HEIGHT / pieces / SQRT3))
    x0, y0 = OFFSET
    text = SCENE.format(h=h, x0=x0, y0=y0, x1=x0 + WIDTH, y1=y0 + HEIGHT)
    if not crack:
        return text
    c = np.array([x0 + 0.5 * WIDTH, y0 + 0.5 * HEIGHT])
    d = np.array([np.cos(np.radians(30.0)), np.sin(np.radians(30.0))])
    (cx0, cy0), (cx1, cy1) = c - d, c + d
    text = text.replace("unit_weight = 20e3\n", "unit_weight = 20e3\n" + CRACK_STRENGTH)
    return text + CRACK.format(cx0=cx0, cy0=cy0, cx1=cx1, cy1=cy1)


def _status_kib(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise KeyError(key)


def resident_breakdown() -> dict:
    """This process's resident memory now (MiB), from /proc/self/smaps: ``rss`` (what VmHWM
    counts) split into ``private`` and ``shared`` pages (libraries' code mapped by other
    processes too), ``anon`` (heap, arrays) against ``file`` (mapped files: the libraries),
    ``pss`` (shared pages divided among the processes that map them) and ``mpi_shm`` (the MPI
    shared-memory segments)."""
    out = dict.fromkeys(("rss", "pss", "private", "shared", "anon", "mpi_shm"), 0.0)
    name = ""
    try:
        lines = Path("/proc/self/smaps").read_text().splitlines()
    except OSError:
        return {}
    for line in lines:
        part = line.split()
        if not part:
            continue
        if not part[0].endswith(":"):   # a mapping's header: address perms offset dev inode path
            name = part[5] if len(part) > 5 else ""
            continue
        if len(part) < 3 or part[2] != "kB":
            continue
        kib = int(part[1]) / 1024.0
        key = part[0][:-1]
        if key == "Rss":
            out["rss"] += kib
            if "vader" in name or "/dev/shm" in name or "sm_segment" in name:
                out["mpi_shm"] += kib
        elif key == "Pss":
            out["pss"] += kib
        elif key in ("Private_Clean", "Private_Dirty"):
            out["private"] += kib
        elif key in ("Shared_Clean", "Shared_Dirty"):
            out["shared"] += kib
        elif key == "Anonymous":
            out["anon"] += kib
    out["file"] = out["rss"] - out["anon"]
    return {k: round(v, 1) for k, v in out.items()}


class PhasePeaks:
    """Peak RSS (MiB) per phase: at each phase boundary, the high-water mark since the last
    boundary goes to the innermost phase that was running, and the mark is reset."""

    def __init__(self):
        self.stack: list[str] = []
        self.peak: dict[str, float] = {}
        self.start: dict[str, float] = {}       # RSS when the phase was first entered
        self.overall = 0.0
        self._reset()

    def _reset(self) -> None:
        try:
            Path("/proc/self/clear_refs").write_text("5")
        except OSError:     # not Linux, or not allowed: phases then show the running peak
            pass

    def boundary(self) -> float:
        """Credit the high-water mark since the last boundary (returned) and reset it."""
        hwm = _status_kib("VmHWM") / 1024.0
        name = self.stack[-1] if self.stack else "setup"
        self.peak[name] = max(self.peak.get(name, 0.0), hwm)
        self.overall = max(self.overall, hwm,
                           resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
        self._reset()
        return hwm

    def install(self) -> None:
        """Wrap pmm.profiling.phase so that entering and leaving a phase is a boundary."""
        from pmm import profiling

        enter, leave = profiling.phase.__enter__, profiling.phase.__exit__

        def __enter__(ph):
            self.boundary()
            self.start.setdefault(ph.name, _status_kib("VmRSS") / 1024.0)
            self.stack.append(ph.name)
            return enter(ph)

        def __exit__(ph, *exc):
            self.boundary()
            self.stack.pop()
            return leave(ph, *exc)

        profiling.phase.__enter__, profiling.phase.__exit__ = __enter__, __exit__


#: the functions of a static step the timeline marks (module, name)
TIMELINE = [("pmm.solvers.static", "rigid_modes"), ("pmm.solvers.static", "gather_everywhere"),
            ("pmm.contact.iteration", "solve_static"), ("pmm.contact.iteration", "couplings")]
STAGE_STEPS = ["_discretize", "_solve", "_judge_tips", "_keep_stable", "_write", "_grow"]


def install_timeline(peaks: PhasePeaks, points: list) -> None:
    """Mark the entry and exit of the static step's functions (TIMELINE, the stage's
    STAGE_STEPS) and of each GAMG set-up and solve (split by a ``ksp.setUp`` inside
    ``distributed_products``): each point appends (name, resident MiB, peak MiB since the point
    before) to ``points``. A point is a phase boundary too, so the phases' peaks stay right."""
    import contextlib
    import functools
    import importlib

    from pmm import static_stage
    from pmm.solvers import static

    def mark(name: str) -> None:
        peak = peaks.boundary()
        points.append((name, _status_kib("VmRSS") / 1024.0, peak))

    def marked(f, name):
        @functools.wraps(f)
        def g(*args, **kwargs):
            mark("> " + name)
            try:
                return f(*args, **kwargs)
            finally:
                mark("< " + name)
        return g

    for module, name in TIMELINE:
        mod = importlib.import_module(module)
        setattr(mod, name, marked(getattr(mod, name), name))
    for name in STAGE_STEPS:
        f = getattr(static_stage.StaticStage, name)
        setattr(static_stage.StaticStage, name, marked(f, "stage." + name))
    products = static.distributed_products

    @contextlib.contextmanager
    def split(ksp):
        with products(ksp):
            mark("> KSP set-up")
            ksp.setUp()
            mark("< KSP set-up, > solve")
            yield
            mark("< solve")

    static.distributed_products = split


def dump_solve(call: int, path: Path) -> None:
    """Write the system of the ``call``-th solve with contact terms (0-based) to ``path``
    (PETSc binary: the matrix with the terms in, the right-hand side, the three near-null
    vectors), for scripts/gamg_setup_memory.py."""
    from petsc4py import PETSc

    from pmm.solvers import static

    add, count = static._add_extra, [0]

    def add_and_dump(A, b, extra, assembly):
        add(A, b, extra, assembly)
        count[0] += 1
        if count[0] - 1 != call:
            return
        viewer = PETSc.Viewer().createBinary(str(path), "w", comm=A.getComm())
        A.view(viewer)
        b.view(viewer)
        for v in A.getNearNullSpace().getVecs():
            v.view(viewer)
        viewer.destroy()

    static._add_extra = add_and_dump


def run(pieces: int, petsc_args: list[str], crack: bool = False,
        dump: tuple[int, Path] | None = None, timeline: bool = False) -> dict:
    import petsc4py
    petsc4py.init([sys.argv[0]] + petsc_args)   # before pmm imports PETSc: the options hold
    if dump is not None:
        dump_solve(*dump)
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    peaks = PhasePeaks()
    tmp = Path(comm.bcast(tempfile.mkdtemp(prefix="pmm-mem-") if comm.rank == 0 else None))
    try:
        scene = tmp / "column.toml"
        if comm.rank == 0:
            scene.write_text(column_scene(pieces, crack))
        comm.barrier()
        from pmm import analysis, cli  # noqa: F401 - what the run imports, before it starts

        start = resident_breakdown()
        peaks.install()
        points: list = []
        if timeline:
            install_timeline(peaks, points)
        status = cli.main([str(scene), "--out", str(tmp / "out"), *petsc_args])
        peaks.boundary()
        summary = json.loads((tmp / "out" / "summary.json").read_text())
    finally:
        comm.barrier()
        if comm.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    use = resource.getrusage(resource.RUSAGE_SELF)
    mine = {"peak": peaks.overall, "phases": peaks.peak, "start": peaks.start,
            "imports": start, "end": resident_breakdown(),
            "cpu_user": use.ru_utime, "cpu_system": use.ru_stime, "timeline": points}
    ranks = comm.allgather(mine)
    return {"pieces_target": pieces, "ranks": comm.size, "status": status, "crack": crack,
            "geometry": summary.get("geometry"), "events": len(summary.get("events", [])),
            "mesh": summary.get("mesh"), "run_status": summary.get("status"),
            "static": summary.get("static"), "timings": summary.get("timings"),
            "petsc": " ".join(petsc_args), "per_rank": ranks}


def report(r: dict) -> None:
    mesh = r["mesh"] or {}
    print(f"column{' with a crack' if r.get('crack') else ''}: {mesh.get('elements')} pieces, {mesh.get('covers')} covers, "
          f"{mesh.get('dofs')} unknowns on {r['ranks']} rank(s); run {r['run_status']}; "
          f"geometry {r.get('geometry')}; events {r.get('events')}; "
          f"options: {r['petsc'] or '(defaults)'}")
    phases = sorted({k for pr in r["per_rank"] for k in pr["phases"]},
                    key=lambda k: ["setup", "geometry", "assembly", "solve", "output"].index(k)
                    if k in ["setup", "geometry", "assembly", "solve", "output"] else 9)
    print("rank  peak MiB  " + "  ".join(f"{p:>9}" for p in phases))
    for k, pr in enumerate(r["per_rank"]):
        print(f"{k:>4}  {pr['peak']:8.1f}  "
              + "  ".join(f"{pr['phases'].get(p, float('nan')):9.1f}" for p in phases))
    print("RSS (MiB) when each phase is first entered, rank 0: " + ", ".join(
        f"{p} {v:.1f}" for p, v in r["per_rank"][0]["start"].items()))
    for when in ("imports", "end"):
        print(f"resident at {'the start (imports done)' if when == 'imports' else 'the end'}, "
              "MiB per rank: " + "; ".join(", ".join(f"{k} {v}" for k, v in pr[when].items())
                                          for pr in r["per_rank"] if pr.get(when)))
    t = r["timings"] or {}
    print("seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in t.items()))
    print("CPU seconds per rank (user + system): " + ", ".join(
        f"{pr['cpu_user']:.1f} + {pr['cpu_system']:.1f}" for pr in r["per_rank"]))
    lines = [pr.get("timeline") or [] for pr in r["per_rank"]]
    if any(lines):
        print("timeline (MiB: resident at the point, peak since the point before; each rank):")
        for k, point in enumerate(lines[0]):
            cols = "  ".join(f"{tl[k][1]:7.1f} {tl[k][2]:7.1f}" for tl in lines if k < len(tl))
            print(f"  {point[0]:<28} {cols}")


def compare(one: Path, two: Path) -> None:
    a, b = json.loads(one.read_text()), json.loads(two.read_text())
    pa = max(pr["peak"] for pr in a["per_rank"])
    pb = max(pr["peak"] for pr in b["per_rank"])
    print(f"peak RSS per rank: {a['ranks']} rank(s) {pa:.1f} MiB, {b['ranks']} rank(s) "
          f"{pb:.1f} MiB: ratio {pb / pa:.3f}")
    for ph in a["per_rank"][0]["phases"]:
        qa = max(pr["phases"].get(ph, 0.0) for pr in a["per_rank"])
        qb = max(pr["phases"].get(ph, 0.0) for pr in b["per_rank"])
        print(f"  {ph:>9}: {qa:8.1f} -> {qb:8.1f} MiB ({qb / qa:.3f})")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--pieces", default="400k", help="about how many pieces (400k, 1.2m, ...)")
    ap.add_argument("--json", type=Path, help="also write the result here (rank 0)")
    ap.add_argument("--compare", type=Path, nargs=2, metavar=("ONE", "TWO"),
                    help="print the ratio of two --json results and stop")
    ap.add_argument("--crack", action="store_true",
                    help="the column with a crack that grows once (contact, tips, a re-cut)")
    ap.add_argument("--dump", nargs=2, metavar=("K", "FILE"),
                    help="write the system of the K-th contact solve (0-based; with --crack, "
                         "2 is the first after the event) to FILE, PETSc binary")
    ap.add_argument("--timeline", action="store_true",
                    help="also print resident size and peak at the entry and exit of the "
                         "static step's functions and of each GAMG set-up and solve")
    args, petsc_args = ap.parse_known_args(argv)
    if args.compare:
        compare(*args.compare)
        return 0
    dump = (int(args.dump[0]), Path(args.dump[1])) if args.dump else None
    r = run(parse_count(args.pieces), petsc_args, args.crack, dump, args.timeline)
    from mpi4py import MPI
    if MPI.COMM_WORLD.rank == 0:
        report(r)
        if args.json:
            args.json.write_text(json.dumps(r, indent=1))
    return 0 if r["status"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
