#!/usr/bin/env python
"""Benchmark of examples/slope.toml: wall time, phase timings and the cost of a dynamic step.

Runs ``python -m pmm`` on the slope (and on copies with a longer ``[dynamic] duration``), on
1 or more ranks, best of ``--repeat`` runs, and prints for each: the wall time of the run,
the process times (user + system) of rank 0, summary.json ``timings``, the PETSc log stages
of pmm.profiling (from ``-log_view``), the dynamic stage's steps, factorizations,
back-substitutions and open-close iterations, and the wall time of a dynamic step (the
stage's own progress line: steps / rate). With two durations it also prints the marginal
cost of a step, (wall(long) - wall(short)) / (steps(long) - steps(short)).

    python scripts/bench_slope.py                            # 0.6 s and 3 s, 1 rank
    python scripts/bench_slope.py --ranks 2 --durations 0.6 --repeat 3
    python scripts/bench_slope.py --scene examples/slope.toml --out /tmp/bench

Nothing is asserted: the machine's load decides the times (give ``nice`` in front and look
at ``uptime``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_PROGRESS = re.compile(r"dynamic: t = \S+ of \S+ s, (\d+) steps, ([\d.]+) steps/s")
_STAGE = re.compile(r"^\s*\d+:\s+(pmm \w+|Main Stage):\s+(\S+)", re.M)


def scene_with_duration(scene: Path, duration: float, where: Path) -> Path:
    """A copy of ``scene`` whose [dynamic] duration is ``duration`` (s)."""
    text = scene.read_text()
    new, n = re.subn(r"(?m)^(\s*duration\s*=\s*)[0-9.eE+-]+", rf"\g<1>{duration!r}", text)
    if n != 1:
        raise SystemExit(f"{scene}: no single [dynamic] duration to change")
    path = where / f"{scene.stem}_{duration:g}s.toml"
    path.write_text(new)
    return path


def run_once(scene: Path, out: Path, ranks: int, extra: list[str]) -> dict:
    """One run: wall time, child process times, summary.json's numbers, the log stages."""
    cmd = [sys.executable, "-m", "pmm", str(scene), "--out", str(out), "-log_view", *extra]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    dyn = summary.get("dynamic") or {}
    progress = _PROGRESS.findall(proc.stderr + proc.stdout)
    step_wall = None
    if progress:
        steps, rate = int(progress[-1][0]), float(progress[-1][1])
        step_wall = 1.0 / rate if rate > 0 else None
    return {"wall": wall,
            "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "timings": summary.get("timings", {}),
            "stages": {k: float(v) for k, v in _STAGE.findall(proc.stdout)},
            "steps": dyn.get("steps"), "factorizations": dyn.get("factorizations"),
            "back_substitutions": dyn.get("back_substitutions"),
            "open_close": dyn.get("open_close_iterations"), "step_wall": step_wall}


def show(label: str, r: dict) -> None:
    print(f"{label}: wall {r['wall']:.2f} s, cpu (all ranks) {r['cpu']:.2f} s")
    print("  timings:", ", ".join(f"{k} {v:.2f}" for k, v in r["timings"].items()))
    print("  log stages:", ", ".join(f"{k} {v:.2f}" for k, v in r["stages"].items()))
    if r["steps"]:
        sw = f"{1e3 * r['step_wall']:.0f} ms" if r["step_wall"] else "?"
        print(f"  dynamic: {r['steps']} steps, {r['factorizations']} factorizations, "
              f"{r['back_substitutions']} back-substitutions, {r['open_close']} open-close "
              f"iterations, a step {sw} (the stage's rate)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", type=Path, default=ROOT / "examples" / "slope.toml")
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--durations", type=float, nargs="+", default=[0.6, 3.0],
                    help="[dynamic] duration of each variant (s)")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each; the best is shown")
    ap.add_argument("--out", type=Path, default=None, help="directory of the outputs")
    args, extra = ap.parse_known_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="pmm-bench-slope-"))
    out.mkdir(parents=True, exist_ok=True)
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}; "
          f"{args.ranks} rank(s); outputs in {out}")
    best = {}
    for duration in args.durations:
        scene = scene_with_duration(args.scene, duration, out)
        runs = [run_once(scene, out / f"{duration:g}s-{i}", args.ranks, extra)
                for i in range(args.repeat)]
        for i, r in enumerate(runs):
            print(f"  run {i}: wall {r['wall']:.2f} s, cpu {r['cpu']:.2f} s")
        best[duration] = min(runs, key=lambda r: r["wall"])
        show(f"duration {duration:g} s (best of {args.repeat})", best[duration])
    if len(best) >= 2:
        (d0, a), (d1, b) = sorted(best.items())[0], sorted(best.items())[-1]
        if a["steps"] and b["steps"] and b["steps"] > a["steps"]:
            per = (b["wall"] - a["wall"]) / (b["steps"] - a["steps"])
            print(f"marginal dynamic step ({d0:g} s -> {d1:g} s): {1e3 * per:.0f} ms wall")


if __name__ == "__main__":
    main()
