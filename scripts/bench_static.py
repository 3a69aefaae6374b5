#!/usr/bin/env python
"""Benchmark of the static solver on the laterally confined gravity column.

Times the geometry (grid, pieces, covers, edges), the assembly (layout, element contributions,
PETSc matrix) and the linear solve for about 10k, 100k and 500k pieces, and puts beside each
size the assembly of the plain linear-triangle elasticity stiffness matrix by scikit-fem on the
same grid triangles (the comparable step: element matrices plus global sparse matrix).

This is a benchmark, not a test: it checks only that the solution is close to the analytic
uniaxial-strain column, so that the timings belong to a correct solve.

``--events`` adds the growth-event benchmark: a plate with an inclined centre crack whose tip
grows by three elements. It times (a) a full rebuild of the grown geometry, discretize plus
assembly (layout, contributions, matrix, vector), against (b) the event, rediscretize plus the
patched assembly (reassemble_static), and checks that both give the same matrix and
right-hand side. The target: (b) under 10% of (a) at 100k pieces.

Each size also reports the output of one step (the pieces' .vtu files of every rank: bytes per
piece, and the time to write them) and the peak resident memory of each rank. With
``-pc_type gamg`` pmm's GAMG defaults apply (pmm.solvers.options.GAMG_DEFAULTS), as in a run.

    python scripts/bench_static.py                          # 10k, 100k, 500k
    python scripts/bench_static.py --sizes 10k,100k --json bench.json
    python scripts/bench_static.py --sizes 100k -ksp_type cg -pc_type gamg \
        -ksp_norm_type unpreconditioned       # the solver checks the true residual
    python scripts/bench_static.py --sizes none --events 100k,500k   # growth events only
    mpirun -n 2 python scripts/bench_static.py --sizes 59k --no-skfem -ksp_type cg \
        -pc_type gamg -ksp_norm_type unpreconditioned -ksp_rtol 1e-10   # GAMG on 2 ranks
    mpirun -n 2 python scripts/bench_static.py --pipeline pmm --sizes 2M -ksp_type cg \
        -pc_type gamg -ksp_norm_type unpreconditioned -ksp_rtol 1e-10   # one run, as --fresh
        # does it: its result line, with the peak RSS per rank after each phase

``--fresh SIZES`` runs each pipeline in a fresh process (under ``mpirun -n R`` for each R of
``--ranks``), as a user's run starts: pmm (geometry, assembly, solve) against a plain P1 finite
element pipeline at the same number of unknowns (a structured mesh of the column's rectangle,
numpy element matrices, scipy's COO to CSR, the same PETSc layer, supports by
MatZeroRowsColumns, the same KSP). The driver itself starts no PETSc; it reports each phase
(median of ``--repeat`` runs, pmm and P1 alternating) and the ratio of the totals:

    python scripts/bench_static.py --fresh 240k --ranks 1,2 --repeat 5   # CG + GAMG (a run's
                                                     # default above 150k unknowns)

Unknown arguments go to PETSc (the default solver is MUMPS LU; in ``--fresh``, the size's
default of a run). scikit-fem is optional
(``pip install -e '.[bench]'``); without it the comparison is skipped.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FRESH_TAG = "FRESH-RESULT "
PHASES = ("geometry", "assembly", "solve")
CPU_PHASES = tuple(f"cpu_{k}" for k in PHASES)
PIPELINES = ("pmm", "p1", "p1-blocks")


def _fresh_child(args: list[str], ranks: int, petsc_args: list[str]) -> dict:
    """One pipeline in a fresh process (on ``ranks`` MPI ranks): its result line."""
    cmd = [sys.executable, str(Path(__file__).resolve()), *args, *petsc_args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    out = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith(FRESH_TAG)]
    if out.returncode != 0 or not lines:
        raise RuntimeError(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stdout}{out.stderr}")
    return json.loads(lines[-1][len(FRESH_TAG):])


def fresh_main(argv: list[str]) -> int:
    """pmm against the plain P1 pipeline, each run in a fresh process (see the docstring)."""
    ap = argparse.ArgumentParser(description="fresh-process pmm against plain P1")
    ap.add_argument("--fresh", required=True, metavar="SIZES", help="piece counts, e.g. 240k")
    ap.add_argument("--ranks", default="1,2", help="rank counts (default 1,2)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each pipeline (median)")
    ap.add_argument("--json", metavar="FILE", help="also write every run as JSON")
    args, petsc_args = ap.parse_known_args(argv)
    print("fresh processes: pmm (geometry, assembly, solve) against plain P1 (mesh, assembly, "
          f"solve) at the same unknowns; median of {args.repeat} runs each, slowest rank; "
          f"PETSc options: {' '.join(petsc_args) or '(a run default for the size)'}")
    results = []
    for size in args.fresh.split(","):
        for ranks in [int(r) for r in args.ranks.split(",")]:
            runs: dict[str, list[dict]] = {k: [] for k in PIPELINES}
            for _ in range(args.repeat):
                runs["pmm"].append(_fresh_child(["--pipeline", "pmm", "--sizes", size], ranks,
                                                petsc_args))
                for kind in PIPELINES[1:]:
                    runs[kind].append(_fresh_child(["--pipeline", kind, "--unknowns",
                                                    str(runs["pmm"][-1]["dofs"])], ranks,
                                                   petsc_args))
            row = {"size": size, "ranks": ranks, "runs": runs}
            for kind in runs:
                row[kind] = {k: statistics.median(r[k] for r in runs[kind])
                             for k in (*PHASES, "total", *CPU_PHASES, "cpu_total")}
            for kind in PIPELINES[1:]:
                for t in ("total", "cpu_total"):
                    row[f"ratio_{t}_{kind}"] = row["pmm"][t] / row[kind][t]
                    row[f"ratio_min_{t}_{kind}"] = (min(r[t] for r in runs["pmm"])
                                                    / min(r[t] for r in runs[kind]))
            results.append(row)
            a, b = runs["pmm"][-1], runs["p1"][-1]
            print(f"\n== {size} pieces, {ranks} rank(s): pmm {a['dofs']} unknowns "
                  f"({a['pieces']} pieces), P1 {b['dofs']} unknowns ({b['elements']} triangles) ==")
            print(f"  {'s (wall | CPU)':14s} {'geometry':>15s} {'assembly':>15s} {'solve':>15s} "
                  f"{'total':>15s}  iterations  peak RSS MiB per rank")
            for kind in runs:
                m, last = row[kind], runs[kind][-1]
                print(f"  {kind:14s} " + " ".join(f"{m[k]:7.3f} {m['cpu_' + k]:7.3f}"
                                                  for k in (*PHASES, "total"))
                      + f"  {last['iterations']:>10d}  "
                      + " ".join(f"{x:.0f}" for x in last["peak_rss_mib"]))
            for kind in PIPELINES[1:]:
                print(f"  pmm/{kind} total: wall {row[f'ratio_total_{kind}']:.3f} (medians), "
                      f"{row[f'ratio_min_total_{kind}']:.3f} (best runs); CPU "
                      f"{row[f'ratio_cpu_total_{kind}']:.3f} (medians), "
                      f"{row[f'ratio_min_cpu_total_{kind}']:.3f} (best runs); goal <= 1.3")
            print("  wall totals of the runs: " + "; ".join(
                f"{kind} " + " ".join(f"{r['total']:.2f}" for r in runs[kind]) for kind in runs))
            sys.stdout.flush()
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__" and "--fresh" in sys.argv[1:]:   # the driver starts no PETSc
    sys.exit(fresh_main(sys.argv[1:]))

import petsc4py  # noqa: E402

petsc4py.init(sys.argv)

import numpy as np  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import boundary_tolerance, discretize, rediscretize  # noqa: E402
from pmm.fem.edges import crack_faces, cut_edges, on_segments  # noqa: E402
from pmm.fem.elasticity import elastic_matrix, strain_matrix  # noqa: E402
from pmm.geometry.covers import build_covers  # noqa: E402
from pmm.geometry.grid import SQRT3, grid_covering  # noqa: E402
from pmm.geometry.pieces import build_pieces  # noqa: E402
from pmm.parallel.layout import build_layout  # noqa: E402
from pmm.parallel.petsc import Distributed, element_dofs  # noqa: E402
from pmm.static_assembly import assemble_static, reassemble_static  # noqa: E402
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,  # noqa: E402
                         body_polygon)
from pmm.io import SeriesWriter  # noqa: E402
from pmm.snapshot import piece_fields  # noqa: E402
from pmm.solvers.options import (GAMG_DEFAULTS, ITERATIVE, apply_solver_options,  # noqa: E402
                                 choose_default_solver)
from pmm.solvers.static import SolverError, solve_static  # noqa: E402

try:
    import skfem
    from skfem import Basis, ElementTriP1, ElementVector, MeshTri, asm
    from skfem.models.elasticity import lame_parameters, linear_elasticity
except ImportError:  # optional: the `bench` extra
    skfem = None

SIZES = {"10k": 10_000, "100k": 100_000, "500k": 500_000}

# the column: B wide, H high, its lower left corner off the grid nodes by a generic amount
WIDTH, HEIGHT = 10.0, 40.0
OFFSET = (0.013, 0.017)
YOUNG, POISSON, UNIT_WEIGHT = 30e6, 0.3, 20e3


def parse_size(text: str) -> int:
    text = text.strip().lower()
    if text in SIZES:
        return SIZES[text]
    if text.endswith("k"):
        return int(float(text[:-1]) * 1_000)
    if text.endswith("m"):
        return int(float(text[:-1]) * 1_000_000)
    return int(text)


def label(n: int) -> str:
    return f"{n // 1000}k" if n % 1000 == 0 else str(n)


def column_problem(target_pieces: int) -> Problem:
    """The gravity column with h chosen so that about ``target_pieces`` triangles cover it."""
    tri_area = WIDTH * HEIGHT / target_pieces
    h = np.sqrt(4.0 * tri_area / SQRT3)
    x0, y0 = OFFSET
    x1, y1 = x0 + WIDTH, y0 + HEIGHT
    body = body_polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])

    def seg(ax, ay, bx, by):
        return np.array([[0.0, 0.0, ax, ay, bx, by]])

    return Problem(
        h=float(h), bodies=[body], body_material=np.array([0]),
        materials=[MaterialData(YOUNG, POISSON, UNIT_WEIGHT)], plane="strain",
        dirichlet=[Dirichlet(seg(x0, y0, x1, y0), "xy"),     # bottom
                   Dirichlet(seg(x1, y0, x1, y1), "x"),      # right
                   Dirichlet(seg(x0, y1, x0, y0), "x")])     # left


def best_of(repeat: int, fn):
    """(wall times of ``repeat`` calls, last result)."""
    times, out = [], None
    for _ in range(repeat):
        out = None                       # let the previous result go before the next call
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return times, out


def geometry_split(problem: Problem, repeat: int) -> dict[str, float]:
    """The steps of ``discretize``, timed one by one (best of ``repeat`` for each)."""
    t = {"pieces": np.inf, "covers": np.inf, "edges": np.inf}
    for _ in range(repeat):
        for k, v in _geometry_steps(problem).items():
            t[k] = min(t[k], v)
    return t


def _geometry_steps(problem: Problem) -> dict[str, float]:
    t = {}
    t0 = time.perf_counter()
    grid = grid_covering(problem.bounds, problem.h, problem.origin)
    cracks = [c.points for c in problem.cracks]
    pieces = build_pieces(grid, problem.bodies, cracks)
    t1 = time.perf_counter()
    build_covers(grid, pieces)
    t2 = time.perf_counter()
    edges = cut_edges(pieces)
    tol = boundary_tolerance(problem)
    for d in problem.dirichlet:
        edges.subset(on_segments(edges, pieces.body, d.segments, tol))
    crack_faces(edges, cracks, problem.h)
    t3 = time.perf_counter()
    t["pieces"], t["covers"], t["edges"] = t1 - t0, t2 - t1, t3 - t2
    return t


def assembly_split(problem: Problem, disc, comm) -> dict[str, float]:
    """The assembly steps of ``solve_static`` (the same call), timed one by one."""
    t0 = time.perf_counter()
    assembly = assemble_static(problem, disc, comm)
    total = time.perf_counter() - t0
    assembly.destroy()
    split = {k: v for k, v in assembly.timings.items() if k != "reused"}
    return {**split, "total": total}


def column_check(problem: Problem, disc, sol) -> float:
    """Relative error of u_y against the uniaxial-strain column, over the covers' nodes."""
    lay = sol.layout
    nodes = disc.covers.node[lay.local_covers[: lay.n_owned]]
    y = disc.grid.node_xy(nodes)[:, 1] - OFFSET[1]
    M = YOUNG * (1 - POISSON) / ((1 + POISSON) * (1 - 2 * POISSON))
    exact = -UNIT_WEIGHT / M * (HEIGHT * y - 0.5 * y * y)
    inside = (y >= 0) & (y <= HEIGHT)
    scale = UNIT_WEIGHT / M * 0.5 * HEIGHT**2
    err = np.abs(sol.cover_u[: lay.n_owned, 1] - exact)[inside]
    return float(err.max(initial=0.0) / scale)


def skfem_mesh(disc):
    """A scikit-fem MeshTri of the grid triangles of the pieces (one triangle per piece here)."""
    tris = np.unique(disc.pieces.tri)
    tn = disc.grid.triangle_nodes(tris)
    nodes, t = np.unique(tn, return_inverse=True)
    p = disc.grid.node_xy(nodes)
    return MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.reshape(-1, 3).T),
                   sort_t=False, validate=False)


def skfem_assembly(disc, repeat: int) -> dict[str, float]:
    """Best-of-``repeat`` times of the Basis and of asm(linear_elasticity) on the same triangles."""
    mesh = skfem_mesh(disc)
    lam, mu = lame_parameters(YOUNG, POISSON)        # plane strain Lame constants
    form = linear_elasticity(lam, mu)
    t_basis, basis = best_of(repeat, lambda: Basis(mesh, ElementVector(ElementTriP1())))
    t_asm, K = best_of(repeat, lambda: asm(form, basis))
    return {"triangles": int(mesh.t.shape[1]), "dofs": int(K.shape[0]), "basis": min(t_basis),
            "asm": min(t_asm), "asm_first": t_asm[0], "nnz": int(K.nnz)}


def output_step(problem: Problem, disc, sol, comm) -> dict:
    """One step of the pieces' series, as a run writes it: bytes (all ranks' .vtu files) per
    piece, and the seconds to write it (the slowest rank)."""
    mpi = comm.tompi4py()
    tmp = Path(mpi.bcast(tempfile.mkdtemp(prefix="pmm-bench-") if mpi.rank == 0 else None))
    try:
        writer = SeriesWriter(tmp, "column", comm=mpi)
        t0 = time.perf_counter()
        writer.write(0.0, piece_fields(problem, disc, sol, mpi.rank, mpi.size))
        seconds = mpi.allreduce(time.perf_counter() - t0, op=_mpi_max())
        size = sum(f.stat().st_size for f in (tmp / "column").glob("*.vtu"))
        mpi.barrier()
    finally:
        if mpi.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    return {"bytes": size, "bytes_per_piece": size / len(disc.pieces), "seconds": seconds}


def _mpi_max():
    from mpi4py import MPI
    return MPI.MAX


def peak_rss_mib(comm) -> list[float]:
    """Peak resident memory (MiB) of each rank so far."""
    mine = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0    # KiB on Linux
    return comm.tompi4py().allgather(mine)


def run_size(target: int, comm, repeat: int, do_skfem: bool) -> dict:
    problem = column_problem(target)
    t_geom, disc = best_of(repeat, lambda: discretize(problem))
    split = geometry_split(problem, repeat)
    t_asm, splits = [], []
    for _ in range(repeat):
        splits.append(assembly_split(problem, disc, comm))
        t_asm.append(splits[-1]["total"])
    asm_best = splits[int(np.argmin(t_asm))]
    try:
        sol = solve_static(problem, disc, comm)
    except SolverError as err:       # report it and go on with the other sizes
        sol = None
        error = str(err)
    row = {
        "target": target, "h": problem.h, "pieces": len(disc.pieces),
        "cut_pieces": int(disc.pieces.cut.sum()), "covers": int(disc.covers.n),
        "dofs": int(disc.n_dofs), "geometry": min(t_geom), "geometry_first": t_geom[0],
        "geometry_split": split, "assembly": asm_best["total"], "assembly_first": t_asm[0],
        "assembly_split": asm_best,
    }
    if sol is not None:
        row.update({"solve_static_assemble": sol.timings["assemble"],
                    "solve": sol.timings["solve"], "iterations": sol.iterations,
                    "residual": sol.residual, "column_error": column_check(problem, disc, sol),
                    "output": output_step(problem, disc, sol, comm)})
    else:
        row.update({"solve_static_assemble": float("nan"), "solve": float("nan"),
                    "iterations": -1, "residual": float("nan"), "column_error": float("nan"),
                    "solve_error": error})
    if do_skfem:
        sk = skfem_assembly(disc, repeat)
        row["skfem"] = sk
        row["skfem_over_pmm"] = sk["asm"] / row["assembly"]
    row["pre_over_solve"] = (row["geometry"] + row["assembly"]) / row["solve"]
    row["peak_rss_mib"] = peak_rss_mib(comm)
    return row


def profile_size(target: int, comm, top: int, root: bool) -> None:
    """cProfile of one discretize and one assembly: the top functions by cumulative time."""
    problem = column_problem(target)
    disc = _profiled(f"geometry at {label(target)} pieces", top, root,
                     lambda: discretize(problem))
    _profiled(f"assembly at {label(target)} pieces", top, root,
              lambda: assembly_split(problem, disc, comm))


def _profiled(title: str, top: int, root: bool, fn):
    prof = cProfile.Profile()
    prof.enable()
    out = fn()
    prof.disable()
    if root:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).strip_dirs().sort_stats("cumulative").print_stats(top)
        text = buf.getvalue()
        text = text[text.find("   ncalls"):] if "   ncalls" in text else text
        print(f"\n-- profile of the {title} (top {top} by cumulative time) --")
        print(text.rstrip())
        sys.stdout.flush()
    return out


def _plain(x):
    """JSON-safe copy: NaN becomes null, numpy scalars become Python numbers."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def fmt(x: float) -> str:
    return f"{x:.3f}" if x < 100 else f"{x:.1f}"


def print_row(r: dict) -> None:
    g, a = r["geometry_split"], r["assembly_split"]
    print(f"\n== {label(r['target'])} pieces (h = {r['h']:.5g}) ==")
    lines = [
        ("pieces", f"{r['pieces']}  ({r['cut_pieces']} cut)"),
        ("covers", f"{r['covers']}"),
        ("dofs", f"{r['dofs']}"),
        ("geometry s", f"{fmt(r['geometry'])}  (pieces {fmt(g['pieces'])}, covers "
                       f"{fmt(g['covers'])}, edges {fmt(g['edges'])}; first run "
                       f"{fmt(r['geometry_first'])})"),
        ("pmm assembly s", f"{fmt(r['assembly'])}  (layout {fmt(a['layout'])}, contributions "
                           f"{fmt(a['contributions'])}, matrix {fmt(a['matrix'])}, vector "
                           f"{fmt(a['vector'])}; first run {fmt(r['assembly_first'])}, "
                           f"in solve_static {fmt(r['solve_static_assemble'])})"),
        ("solve s", f"{fmt(r['solve'])}  ({r['iterations']} iterations, residual "
                    f"{r['residual']:.1e}, column error {r['column_error']:.1e})"
         if "solve_error" not in r else f"FAILED: {r['solve_error']}"),
    ]
    if "skfem" in r:
        sk = r["skfem"]
        lines += [
            ("skfem assembly s", f"{fmt(sk['asm'])}  (asm on {sk['triangles']} triangles, "
                                 f"{sk['dofs']} dofs; first run {fmt(sk['asm_first'])}; "
                                 f"Basis {fmt(sk['basis'])} more)"),
            ("skfem/pmm assembly", f"{r['skfem_over_pmm']:.2f}  (target >= 3)"),
        ]
    else:
        why = "scikit-fem not installed" if skfem is None else "not asked for, or not serial"
        lines += [("skfem assembly s", f"skipped ({why})"),
                  ("skfem/pmm assembly", "-")]
    lines.append(("(geom+asm)/solve", f"{r['pre_over_solve']:.3f}  (target < 0.25 at 500k)"))
    if "output" in r:
        o = r["output"]
        lines.append(("output step", f"{o['bytes_per_piece']:.1f} bytes/piece  ({o['bytes']} bytes, "
                                     f"written in {fmt(o['seconds'])} s; target <= 100)"))
    lines.append(("peak RSS MiB", " ".join(f"{m:.0f}" for m in r["peak_rss_mib"])
                  + "  (per rank, this process so far)"))
    for k, v in lines:
        print(f"  {k:<20s} {v}")


def print_summary(rows: list[dict]) -> None:
    head = ["size", "pieces", "covers", "dofs", "geom s", "pmm asm s", "solve s",
            "skfem asm s", "skfem/pmm", "(g+a)/solve"]
    print("\n" + " | ".join(head))
    for r in rows:
        sk = r.get("skfem")
        cells = [label(r["target"]), str(r["pieces"]), str(r["covers"]), str(r["dofs"]),
                 fmt(r["geometry"]), fmt(r["assembly"]), fmt(r["solve"]),
                 fmt(sk["asm"]) if sk else "-",
                 f"{r['skfem_over_pmm']:.2f}" if sk else "-", f"{r['pre_over_solve']:.3f}"]
        print(" | ".join(cells))


PLATE = 16.0                        # the event plate: 16 x 16, inclined centre crack
CRACK = np.array([[-0.71, -0.69], [0.7, 0.72]])
GROWTH_DIRECTION = np.array([0.35, -0.03]) / np.hypot(0.35, -0.03)


def plate_problem(target_pieces: int) -> Problem:
    """The cracked plate (as in the re-cut test) with about ``target_pieces`` pieces."""
    h = float(np.sqrt(PLATE * PLATE / (SQRT3 / 4.0 * target_pieces)))
    a = PLATE / 2
    body = body_polygon([(-a, -a), (a, -a), (a, a), (-a, a)])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3, UNIT_WEIGHT)],
                   cracks=[CrackData(CRACK, pressure=1e4)],
                   dirichlet=[Dirichlet(np.array([[0, 0, -a, -a, a, -a]], float), "xy")],
                   neumann=[Neumann(np.array([[0, 0, -a, a, a, a]], float), traction=(0.0, 1e4))])


def grown(problem: Problem) -> tuple[Problem, np.ndarray]:
    """The plate after one event: the tip grows by three elements."""
    from dataclasses import replace
    pts = problem.cracks[0].points
    to = pts[-1] + 3.0 * problem.h * GROWTH_DIRECTION
    crack = replace(problem.cracks[0], points=np.vstack([pts, to]))
    return replace(problem, cracks=[crack]), np.stack([pts[-1], to])


def run_event(target: int, comm, repeat: int) -> dict:
    """Best-of-``repeat`` times of a full rebuild and of an event, geometry + assembly."""
    p0 = plate_problem(target)
    d0 = discretize(p0)
    a0 = assemble_static(p0, d0, comm)
    p1, seg = grown(p0)
    best_full, best_event = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        fresh = discretize(p1)
        t1 = time.perf_counter()
        af = assemble_static(p1, fresh, comm)
        t2 = time.perf_counter()
        full = {"geometry": t1 - t0, **af.timings, "total": t2 - t0}
        t0 = time.perf_counter()
        d1, stats = rediscretize(p1, d0, [seg])
        t1 = time.perf_counter()
        ae = reassemble_static(p1, d1, a0, comm)
        t2 = time.perf_counter()
        event = {"geometry": t1 - t0, **ae.timings, "total": t2 - t0}
        if best_full is None or full["total"] < best_full["total"]:
            best_full = full
        if best_event is None or event["total"] < best_event["total"]:
            best_event = event
        same = _same_system(af, ae)
        af.destroy()
        ae.destroy()
    a0.destroy()
    return {"target": target, "h": p0.h, "pieces": len(d1.pieces), "covers": int(d1.covers.n),
            "event_stats": stats, "full": best_full, "event": best_event,
            "ratio": best_event["total"] / best_full["total"], "same_system": same}


def _same_system(a, b) -> bool:
    """The two assemblies have the same matrix (pattern and values) and right-hand side."""
    if getattr(a.dist, "csr", None) is None or getattr(b.dist, "csr", None) is None:
        return False
    x, y = a.dist.csr, b.dist.csr
    scale = np.abs(x.data).max(initial=1.0)
    return bool(np.array_equal(x.indptr, y.indptr) and np.array_equal(x.indices, y.indices)
                and np.allclose(x.data, y.data, rtol=1e-13, atol=1e-13 * scale)
                and np.allclose(a.dist.rhs, b.dist.rhs, rtol=1e-13,
                                atol=1e-13 * np.abs(a.dist.rhs).max(initial=1.0)))


def print_event(r: dict) -> None:
    f, e = r["full"], r["event"]

    def split(t):
        return (f"geometry {fmt(t['geometry'])}, layout {fmt(t['layout'])}, contributions "
                f"{fmt(t['contributions'])}, matrix {fmt(t['matrix'])}, vector {fmt(t['vector'])}")

    st = r["event_stats"]
    print(f"\n== growth event at {label(r['target'])} pieces (h = {r['h']:.5g}) ==")
    for k, v in [
        ("pieces", f"{r['pieces']}  ({r['covers']} covers)"),
        ("event redid", f"{st['triangles_recut']} triangles, {st['pieces_recut']} pieces, "
                        f"{st['covers_refound']} covers"),
        ("full rebuild s", f"{f['total']:.4f}  ({split(f)})"),
        ("event s", f"{e['total']:.4f}  ({split(e)}; assembly "
                    f"{'patched' if e['reused'] else 'in full'})"),
        ("event/rebuild", f"{r['ratio']:.3f}  (target < 0.10 at 100k)"),
        ("same system", "yes" if r["same_system"] else "NO"),
    ]:
        print(f"  {k:<20s} {v}")


def vm_hwm_mib() -> float:
    """Peak resident memory (VmHWM) of this process, MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class PhaseClock:
    """Wall and CPU seconds (this process) of consecutive phases: on a machine shared with
    other jobs the CPU time is the steadier measure of the work."""

    def __init__(self):
        self.times: dict[str, float] = {}
        self._last = (time.perf_counter(), time.process_time())

    def lap(self, name: str) -> None:
        now = (time.perf_counter(), time.process_time())
        self.times[name] = now[0] - self._last[0]
        self.times[f"cpu_{name}"] = now[1] - self._last[1]
        self._last = now


def pmm_pipeline(target: int, comm) -> dict:
    """One static solve of the column as a run does it: geometry, assembly, solve."""
    problem = column_problem(target)
    mpi = comm.tompi4py()
    mpi.barrier()
    clock = PhaseClock()
    disc = discretize(problem)
    clock.lap("geometry")
    peak = {"geometry": vm_hwm_mib()}
    assembly = assemble_static(problem, disc, comm)
    clock.lap("assembly")
    peak["assembly"] = vm_hwm_mib()
    sol = solve_static(problem, disc, comm, assembly=assembly)
    clock.lap("solve")
    assembly.destroy()
    return {"pieces": len(disc.pieces), "dofs": int(disc.n_dofs), **clock.times,
            "peak_rss_mib_after": mpi.allgather(peak),
            "assembly_split": {k: v for k, v in assembly.timings.items() if k != "reused"},
            "iterations": sol.iterations, "residual": sol.residual,
            "column_error": column_check(problem, disc, sol)}


def plain_csr(elem_dofs: np.ndarray, Ke: np.ndarray, n: int):
    """Sum of element matrices by scipy's COO to CSR (the plain pipeline's way)."""
    from scipy.sparse import csr_matrix
    k = elem_dofs.shape[1]
    rows = np.repeat(elem_dofs, k, axis=1).ravel()
    cols = np.tile(elem_dofs, (1, k)).ravel()
    A = csr_matrix((Ke.ravel(), (rows, cols)), shape=(n, n))
    A.sum_duplicates()
    return A


def p1_pipeline(unknowns: int, comm, blocks: bool = False) -> dict:
    """The column by plain P1 finite elements with about ``unknowns`` unknowns: a structured
    mesh of the rectangle (nodes row by row), numpy element matrices, scipy's COO to CSR (with
    ``blocks``: pmm's block-pattern CSR instead), the matrix through the same PETSc layer
    (ownership by node rows), supports by MatZeroRowsColumns, and the same KSP as pmm."""
    mpi = comm.tompi4py()
    mpi.barrier()
    clock = PhaseClock()
    nodes = max(unknowns // 2, 4)
    nx = max(2, int(round(np.sqrt(nodes * WIDTH / HEIGHT))))
    ny = max(2, int(round(nodes / nx)))
    x = OFFSET[0] + np.linspace(0.0, WIDTH, nx)
    y = OFFSET[1] + np.linspace(0.0, HEIGHT, ny)
    xy = np.stack(np.meshgrid(x, y), -1).reshape(-1, 2)
    n00 = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)).ravel()
    tris = np.concatenate([np.stack([n00, n00 + 1, n00 + nx + 1], -1),
                           np.stack([n00, n00 + nx + 1, n00 + nx], -1)])
    tris = tris[np.argsort(tris.min(axis=1), kind="stable")]
    clock.lap("geometry")
    layout = build_layout(tris, len(xy), comm.rank, comm.size)
    dist = Distributed(layout, comm)
    txy = xy[tris[layout.pieces]]
    B = strain_matrix(txy)
    e1, e2 = txy[:, 1] - txy[:, 0], txy[:, 2] - txy[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    D = elastic_matrix(YOUNG, POISSON, "strain")
    Ke = area[:, None, None] * (B.transpose(0, 2, 1) @ (D @ B))
    fe = np.zeros((len(area), 6))
    fe[:, 1::2] = -UNIT_WEIGHT * area[:, None] / 3.0
    dofs = element_dofs(layout.piece_covers)
    dist.csr = (dist.local_csr(layout.piece_covers, Ke) if blocks
                else plain_csr(dofs, Ke, dist.n_local_dofs))
    A = dist.matrix_from_csr(dist.csr)
    owned = np.arange(layout.lo, layout.hi)
    dist.attach_rigid_body_modes(A, xy[owned])
    b = dist.vector(A, layout.piece_covers, fe)
    i, j = owned % nx, owned // nx
    fixed = np.sort(np.concatenate([2 * owned[j == 0] + 1, 2 * owned[(j == 0) | (i == 0)
                                                                   | (i == nx - 1)]]))
    u = A.createVecRight()
    A.zeroRowsColumns(fixed.astype(PETSc.IntType), 1.0, u, b)
    clock.lap("assembly")
    ksp = PETSc.KSP().create(comm=comm)
    ksp.setOperators(A)
    ksp.setFromOptions()
    ksp.solve(b, u)
    r = b.duplicate()
    A.mult(u, r)
    r.aypx(-1.0, b)
    residual = r.norm() / b.norm()
    uy = u.getArray(readonly=True).reshape(-1, 2)[:, 1].copy()
    clock.lap("solve")
    its = ksp.getIterationNumber()
    for obj in (ksp, r, u, b, A):
        obj.destroy()
    dist.destroy()
    yy = xy[owned, 1] - OFFSET[1]
    M = YOUNG * (1 - POISSON) / ((1 + POISSON) * (1 - 2 * POISSON))
    exact = -UNIT_WEIGHT / M * (HEIGHT * yy - 0.5 * yy * yy)
    err = mpi.allreduce(float(np.abs(uy - exact).max(initial=0.0)), op=_mpi_max())
    return {"elements": len(tris), "dofs": 2 * len(xy), **clock.times,
            "iterations": its, "residual": residual,
            "column_error": err / (UNIT_WEIGHT / M * 0.5 * HEIGHT**2)}


def run_pipeline(kind: str, size: int, comm) -> int:
    """One pipeline, timed, for the --fresh driver: its result line on rank 0 (phases: the
    slowest rank)."""
    result = (pmm_pipeline(size, comm) if kind == "pmm"
              else p1_pipeline(size, comm, blocks=kind == "p1-blocks"))
    mpi = comm.tompi4py()
    for k in (*PHASES, *CPU_PHASES):
        result[k] = mpi.allreduce(result[k], op=_mpi_max())
    result["total"] = sum(result[k] for k in PHASES)
    result["cpu_total"] = sum(result[k] for k in CPU_PHASES)
    result["peak_rss_mib"] = mpi.allgather(vm_hwm_mib())
    result["ranks"] = comm.size
    if comm.rank == 0:
        print(FRESH_TAG + json.dumps(_plain(result)))
        sys.stdout.flush()
    return 0


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10k,100k,500k",
                    help="comma-separated piece counts, e.g. 10k,100k,500k or 25000 "
                         "('none': no static benchmark)")
    ap.add_argument("--events", default="", metavar="SIZES",
                    help="also run the growth-event benchmark at these piece counts, e.g. 100k")
    ap.add_argument("--repeat", type=int, default=3,
                    help="best of this many runs for geometry and assembly (default 3)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    ap.add_argument("--no-skfem", action="store_true", help="skip the scikit-fem comparison")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also print the N functions of most cumulative time in the geometry "
                         "and in the assembly (one profiled run of each)")
    ap.add_argument("--pipeline", choices=PIPELINES,
                    help="(for --fresh) time one pipeline at the first of --sizes (pmm) or at "
                         "--unknowns (p1) and print its result line")
    ap.add_argument("--unknowns", type=int, default=0, help="(for --pipeline p1)")
    args, _petsc_args = ap.parse_known_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")

    comm = PETSc.COMM_WORLD
    if args.pipeline:             # a run's default solver for the size (both pipelines alike)
        size = (parse_size(args.sizes.split(",")[0]) if args.pipeline == "pmm"
                else args.unknowns)
        choose_default_solver(size, {})
        apply_solver_options({})
        return run_pipeline(args.pipeline, size, comm)
    choose_default_solver(0, {})          # as a run: -pc_type gamg gets pmm's GAMG defaults
    options = apply_solver_options({})
    db = PETSc.Options()
    options.update({k: db.getString(k) for k in (*ITERATIVE, *GAMG_DEFAULTS) if db.hasName(k)})
    root = comm.rank == 0
    do_skfem = skfem is not None and not args.no_skfem and comm.size == 1
    if root:
        print(f"column {WIDTH:g} x {HEIGHT:g} at {OFFSET}, plane strain, E = {YOUNG:g}, "
              f"nu = {POISSON:g}, unit weight = {UNIT_WEIGHT:g}; {comm.size} rank(s)")
        print("solver: " + ", ".join(f"-{k} {v}" for k, v in sorted(options.items())))
        if skfem is None:
            print("scikit-fem is not installed: the comparison is skipped "
                  "(pip install -e '.[bench]')")
        elif not do_skfem:
            print("scikit-fem comparison skipped" + (" (serial only)" if comm.size > 1 else ""))
        else:
            print(f"scikit-fem {skfem.__version__}: asm(linear_elasticity, "
                  "Basis(mesh, ElementVector(ElementTriP1()))) on the grid triangles")
        print(f"times are the best of {args.repeat} for geometry and assembly, "
              "one run for the solve")
        sys.stdout.flush()

    rows = []
    sizes = [] if args.sizes.strip().lower() in ("", "none") else args.sizes.split(",")
    for s in sizes:
        r = run_size(parse_size(s), comm, args.repeat, do_skfem)
        if comm.size > 1:  # the slowest rank sets the pace
            from mpi4py import MPI
            mpi = comm.tompi4py()
            for k in ("geometry", "assembly", "solve", "solve_static_assemble"):
                r[k] = mpi.allreduce(r[k], op=MPI.MAX)
            r["pre_over_solve"] = (r["geometry"] + r["assembly"]) / r["solve"]
        rows.append(r)
        if root:
            print_row(r)
            sys.stdout.flush()
        if args.profile:
            profile_size(parse_size(s), comm, args.profile, root)
    events = []
    for s in [x for x in args.events.split(",") if x.strip()]:
        events.append(run_event(parse_size(s), comm, args.repeat))
        if root:
            print_event(events[-1])
            sys.stdout.flush()
    failed = any("solve_error" in r for r in rows) or any(not e["same_system"] for e in events
                                                          if comm.size == 1)
    if root:
        if rows:
            print_summary(rows)
        if events:
            print("\nevent size | pieces | rebuild s | event s | event/rebuild")
            for e in events:
                print(f"{label(e['target'])} | {e['pieces']} | {e['full']['total']:.4f} | "
                      f"{e['event']['total']:.4f} | {e['ratio']:.3f}")
        if args.json:
            meta = {"python": platform.python_version(), "numpy": np.__version__,
                    "petsc4py": petsc4py.__version__, "ranks": comm.size,
                    "skfem": skfem.__version__ if skfem is not None else None,
                    "solver": options, "repeat": args.repeat,
                    "column": {"width": WIDTH, "height": HEIGHT, "offset": OFFSET}}
            with open(args.json, "w") as f:
                json.dump(_plain({"meta": meta, "sizes": rows, "events": events}), f, indent=2)
            print(f"\nwrote {args.json}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
