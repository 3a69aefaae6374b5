"""The paper's slope (examples/slope.toml) across the variants a user tries, end to end.

Each variant is the example scene with a few keys changed: the mesh size, the water
increments, the growth length, the crack-tip criterion, the face angle, the crack's depth and
position, or the number of ranks. Each runs through ``python -m pmm`` (under ``nice``, one at a
time) into its own directory, and the sweep tabulates what the user reads in summary.json:
status, critical water level, events, where the path ends, the factor of safety and its
method, the outcome, the dynamic steps and the mass probe's displacement over the dynamic
stage, and the wall time.

    python scripts/slope_sweep.py [--only base,h0.5,...] [--duration 0.6] [--scratch /tmp/x]
                                  [--max-iterations 100] [--out table.md] [--list]

``--duration`` shortens the dynamic stage (the hand-over and the first motion show within
0.2 s; the example's 0.6 s takes most of a run's time). ``--max-iterations`` sets
``[contact] max_iterations`` in every variant (the static open-close iteration needs more
than its default at some mesh sizes). Results are appended to ``results.jsonl`` in the scratch
directory as each run ends, so a sweep that is stopped keeps what it has; ``--table`` prints
the table of what is there without running anything.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "examples" / "slope.toml"
CREST, TOP, TOE_Y = 30.0, 20.0, 5.0
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}


def face(data: dict, angle: float) -> None:
    """Put the face at ``angle`` degrees: the toe moves, the crest and the 15 m height stay."""
    toe_x = CREST + (TOP - TOE_Y) / math.tan(math.radians(angle)) if angle < 90 else CREST
    toe_x = round(toe_x, 4)
    data["domain"]["boundary"] = [[0, 0], [60, 0], [60, TOE_Y], [toe_x, TOE_Y], [CREST, TOP],
                                  [0, TOP]]
    for probe in data.get("probes", []):
        if probe["name"] == "toe":
            probe["point"] = [toe_x, TOE_Y]


def crack(data: dict, behind: float, depth: float) -> None:
    """The tension crack ``behind`` m behind the crest edge and ``depth`` m deep."""
    x = CREST - behind
    data["cracks"][0]["points"] = [[x, TOP], [x, TOP - depth]]
    data["water"]["start_level"] = TOP - depth


def setter(*path: str):
    def apply(data: dict, value) -> None:
        table = data
        for key in path[:-1]:
            table = table.setdefault(key, {})
        table[path[-1]] = value
    return apply


#: name -> (what it changes, how, ranks)
VARIANTS: dict[str, tuple[str, object, int]] = {"base": ("examples/slope.toml", None, 1)}
for _h in (0.3, 0.35, 0.45, 0.5, 0.6):
    VARIANTS[f"h{_h}"] = (f"mesh.size = {_h}", lambda d, v=_h: setter("mesh", "size")(d, v), 1)
for _n in (4, 16):
    VARIANTS[f"inc{_n}"] = (f"water.increments = {_n}",
                            lambda d, v=_n: setter("water", "increments")(d, v), 1)
for _g in (0.8, 1.6):
    VARIANTS[f"grow{_g}"] = (f"fracture.growth_length = {_g}",
                             lambda d, v=_g: setter("fracture", "growth_length")(d, v), 1)
VARIANTS["sampled"] = ("fracture.method = sampled_stress",
                       lambda d: setter("fracture", "method")(d, "sampled_stress"), 1)
for _a in (80, 90):
    VARIANTS[f"face{_a}"] = (f"face {_a} deg", lambda d, v=_a: face(d, v), 1)
VARIANTS["deep5"] = ("crack 3 m behind, 5 m deep", lambda d: crack(d, 3.0, 5.0), 1)
VARIANTS["behind2"] = ("crack 2 m behind, 4 m deep", lambda d: crack(d, 2.0, 4.0), 1)
VARIANTS["ranks2"] = ("examples/slope.toml on 2 ranks", None, 2)
VARIANTS["inc1"] = ("water.increments = 1 (16 m, then 20 m)",
                    lambda d: setter("water", "increments")(d, 1), 1)
VARIANTS["grow0.4"] = ("fracture.growth_length = 0.4 (= mesh.size)",
                       lambda d: setter("fracture", "growth_length")(d, 0.4), 1)
VARIANTS["deep2"] = ("crack 3 m behind, 2 m deep (the paper's depth)",
                     lambda d: crack(d, 3.0, 2.0), 1)
VARIANTS["behind1"] = ("crack 1 m behind, 4 m deep", lambda d: crack(d, 1.0, 4.0), 1)
VARIANTS["maxev5"] = ("fracture.max_events = 5", lambda d: setter("fracture", "max_events")(d, 5),
                      1)
VARIANTS["sampled-h0.5"] = ("sampled_stress, mesh.size = 0.5",
                            lambda d: (setter("fracture", "method")(d, "sampled_stress"),
                                       setter("mesh", "size")(d, 0.5)), 1)
VARIANTS["face80-ranks2"] = ("face 80 deg on 2 ranks", lambda d: face(d, 80), 2)


def variant_scene(name: str, duration: float | None, max_iterations: int | None) -> dict:
    """The example scene with the variant's change."""
    data = tomllib.loads(BASE.read_text())
    change = VARIANTS[name][1]
    if change is not None:
        change(data)
    if duration is not None:
        data["dynamic"]["duration"] = duration
    if max_iterations is not None:
        data.setdefault("contact", {})["max_iterations"] = max_iterations
    return data


def mass_motion(summary: dict) -> float | None:
    """The mass probe's displacement over the dynamic stage (m), or None without one."""
    history = summary.get("probes", {}).get("mass", [])
    dynamic = [p["displacement"] for p in history if p.get("stage") == "dynamic"]
    if not dynamic:
        return None
    return math.dist(dynamic[0], dynamic[-1])


def path_end(summary: dict) -> list[float] | None:
    """The end of the longest crack path (the one that grew)."""
    cracks = summary.get("cracks") or []
    if not cracks:
        return None
    points = max(cracks, key=lambda c: len(c["points"]))["points"]
    return [round(points[-1][0], 2), round(points[-1][1], 2)]


def row(name: str, summary: dict | None, wall: float, rc: int) -> dict:
    """What the table shows of one run."""
    if summary is None:
        return {"variant": name, "rc": rc, "status": "no summary", "wall_s": round(wall, 1)}
    static = summary.get("static") or {}
    safety = static.get("safety") or {}
    dynamic = summary.get("dynamic") or {}
    fs = static.get("factor_of_safety")
    motion = mass_motion(summary)
    return {
        "variant": name, "rc": rc, "status": summary.get("status"),
        "error": (summary.get("error") or "")[:160],
        "critical_water": static.get("critical_water_level"),
        "events": static.get("events"), "path_end": path_end(summary),
        "fs": None if fs is None else round(fs, 3), "method": safety.get("method"),
        "overturning": None if safety.get("overturning") is None
        else round(safety["overturning"], 3),
        "outcome": static.get("outcome"), "dyn_steps": dynamic.get("steps"),
        "mass_dyn_m": None if motion is None else round(motion, 3),
        "wall_s": round(wall, 1), "warnings": len(summary.get("warnings") or []),
    }


def run(name: str, scratch: Path, duration: float | None, max_iterations: int | None) -> dict:
    """Write the variant's TOML, run it, read its summary."""
    data = variant_scene(name, duration, max_iterations)
    toml = scratch / f"{name}.toml"
    out = scratch / name
    toml.write_text(tomli_w.dumps(data))
    ranks = VARIANTS[name][2]
    command = ["nice", sys.executable, "-m", "pmm", str(toml), "--out", str(out), "--quiet"]
    env = dict(os.environ)
    if ranks > 1:
        command = ["nice", "mpirun", "-n", str(ranks), sys.executable, "-m", "pmm", str(toml),
                   "--out", str(out), "--quiet"]
        env.update(MPI_ENV)
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    (scratch / f"{name}.log").write_text(done.stdout + done.stderr)
    summary_file = out / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.exists() else None
    return row(name, summary, wall, done.returncode)


COLUMNS = ("variant", "status", "critical_water", "events", "path_end", "fs", "method",
           "overturning", "outcome", "dyn_steps", "mass_dyn_m", "wall_s")


def table(rows: list[dict]) -> str:
    """A Markdown table of the rows, the change each variant makes first."""
    head = ["change"] + list(COLUMNS)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        change = VARIANTS.get(r["variant"], ("?",))[0]
        cells = [change] + ["" if r.get(c) is None else str(r.get(c)) for c in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
        if r.get("error"):
            lines.append(f"|  | error: {r['error']} |" + " |" * (len(head) - 2))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=",".join(VARIANTS), help="comma-separated variants")
    parser.add_argument("--duration", type=float, default=None,
                        help="dynamic.duration, s (default: the example's)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="contact.max_iterations in every variant")
    parser.add_argument("--scratch", default="/tmp/slopes-sweep")
    parser.add_argument("--out", default=None, help="write the Markdown table here too")
    parser.add_argument("--list", action="store_true", help="list the variants and exit")
    parser.add_argument("--table", action="store_true",
                        help="print the table of the results already in the scratch dir")
    args = parser.parse_args(argv)
    if args.list:
        for name, (change, _, ranks) in VARIANTS.items():
            print(f"{name:10s} {change} ({ranks} rank{'s' if ranks > 1 else ''})")
        return 0
    scratch = Path(args.scratch)
    scratch.mkdir(parents=True, exist_ok=True)
    results = scratch / "results.jsonl"
    if not args.table:
        for name in args.only.split(","):
            if name not in VARIANTS:
                parser.error(f"unknown variant {name!r} (see --list)")
            r = run(name, scratch, args.duration, args.max_iterations)
            with results.open("a") as f:
                f.write(json.dumps(r) + "\n")
            print(json.dumps(r), flush=True)
    rows = [json.loads(line) for line in results.read_text().splitlines()] if results.exists() \
        else []
    text = table(rows)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
