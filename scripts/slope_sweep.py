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
    if behind < 3.0:        # the example's mass probe (29, 15) would sit on the crack or behind it
        for probe in data.get("probes", []):
            if probe["name"] == "mass":
                probe["point"] = [CREST - 0.5 * behind, TOP - depth - 1.0]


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


def exit_angle(summary: dict) -> float | None:
    """The angle of the path's last segment above the horizontal, in the direction the path
    runs out (degrees; > 0: it climbs to its exit, the lip the rigid block leans on)."""
    cracks = summary.get("cracks") or []
    if not cracks:
        return None
    points = max(cracks, key=lambda c: len(c["points"]))["points"]
    (x0, y0), (x1, y1) = points[-2], points[-1]
    way = 1.0 if points[-1][0] >= points[0][0] else -1.0
    return round(math.degrees(math.atan2(y1 - y0, way * (x1 - x0))), 1)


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
        "events": static.get("events"), "path_end": path_end(summary), "exit_deg": exit_angle(summary),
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


def exit_lip(run_dir: Path, angles=(-15, 0, 10, 20, 30, 37, 45),
             insets_h=(0.0, 0.25, 0.5, 1.0)) -> list[str]:
    """How the factor of safety of a finished run's cut-off mass depends on the path's exit:
    the same rigid block (pmm.stability, the model's drained crack water at the run's level)
    with the contact points at other insets from the segment ends, and with the path's last
    segment replaced by a straight one from its start at other angles (degrees above the
    horizontal, towards the face) to where it meets the boundary. Also the direction of the
    resultant of weight and water."""
    import dataclasses

    import numpy as np
    import shapely
    import shapely.ops

    from pmm.fem.tractions import crack_water
    from pmm.problem import problem_from_scene
    from pmm.scene import parse_scene
    from pmm.stability import CONTACT_INSET_H, factor_of_safety, split_at_level

    summary = json.loads((run_dir / "summary.json").read_text())
    data = tomllib.loads((run_dir / "scene.toml").read_text())
    scene = parse_scene(data, str(run_dir / "scene.toml"))
    problem = problem_from_scene(scene)
    level = summary["static"]["water_level"]
    k = max(range(len(summary["cracks"])), key=lambda i: len(summary["cracks"][i]["points"]))
    path = np.asarray(summary["cracks"][k]["points"], float)
    law = scene.joints
    c, tp = law.cohesion, np.tan(np.radians(law.friction_angle))
    gamma = problem.materials[0].unit_weight
    body = problem.bodies[0]
    lines = [f"{run_dir.name}: water {level:g} m, reported factor "
             f"{summary['static'].get('factor_of_safety')}"]

    def fs(line: np.ndarray, inset: float):
        prob = dataclasses.replace(problem, water_level=level, cracks=[
            dataclasses.replace(problem.cracks[k], points=line)])
        water_in = crack_water(prob, 0)
        # the path a hair longer at both ends, so that it crosses the boundary it ends on
        ends = [line[1] - line[0], line[-1] - line[-2]]
        ends = [e / np.linalg.norm(e) * 1e-6 * problem.h for e in ends]
        cut = np.vstack([line[0] - ends[0], line[1:-1], line[-1] + ends[1]])
        parts = shapely.ops.split(body, shapely.LineString(cut)).geoms
        ring = min(parts, key=lambda g: g.area)          # the cut-off part: the smaller
        ring = np.asarray(ring.exterior.coords)[:-1]
        surface, cs, ts = split_at_level(line, level, c, tp)
        water = water_in.pressure(surface) if water_in is not None else np.zeros(len(surface))
        return factor_of_safety(ring, surface, cs, ts, water, gamma, inset=inset)

    r = fs(path, CONTACT_INSET_H * problem.h)
    d = path[-1] - path[-2]
    lines.append(f"  as run: last segment {np.degrees(np.arctan2(d[1], d[0])):.1f} deg, factor "
                 f"{r.factor:.3f}, overturning {r.overturning:.3f}, weight {r.weight / 1e3:.0f} "
                 f"kN/m, water {r.water_force / 1e3:.0f} kN/m")
    lines.append("  inset (mesh sizes) -> factor: " + ", ".join(
        f"{f:g}: {fs(path, f * problem.h).factor:.3f}" for f in insets_h))
    boundary = body.boundary
    for a in angles:
        u = np.array([np.cos(np.radians(a)), np.sin(np.radians(a))])
        if path[-1, 0] < path[0, 0]:
            u[0] = -u[0]
        ray = shapely.LineString([path[-2], path[-2] + 20.0 * problem.h * u])
        hit = shapely.get_coordinates(ray.intersection(boundary))
        if len(hit) == 0:
            lines.append(f"  last segment {a:5.1f} deg: misses the boundary")
            continue
        q = hit[np.argmin(np.linalg.norm(hit - path[-2], axis=1))]
        r = fs(np.vstack([path[:-1], q]), CONTACT_INSET_H * problem.h)
        lines.append(f"  last segment {a:5.1f} deg to ({q[0]:.2f}, {q[1]:.2f}): factor "
                     f"{r.factor:.3f}, overturning {r.overturning:.3f}")
    return lines


COLUMNS = ("variant", "status", "critical_water", "events", "path_end", "exit_deg", "fs", "method",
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
    parser.add_argument("--exit-lip", nargs="+", metavar="RUN_DIR", default=None,
                        help="for finished runs: the factor of safety against the inset of the "
                             "contact points and the angle of the path's last segment")
    args = parser.parse_args(argv)
    if args.exit_lip:
        for run_dir in args.exit_lip:
            print("\n".join(exit_lip(Path(run_dir))))
        return 0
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
    for i, r in enumerate(rows):       # from the summaries, so that new columns fill in
        summary_file = scratch / r["variant"] / "summary.json"
        if summary_file.exists():
            rows[i] = row(r["variant"], json.loads(summary_file.read_text()), r["wall_s"], r["rc"])
    text = table(rows)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
