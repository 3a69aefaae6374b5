"""The paper's slope by both crack-tip criteria: face angle, left support and water level.

For each face angle (the toe moves, the crest, the crack and the 15 m height stay) and each left
support (fixed in x and y, or a roller fixed in x), the tension crack of examples/slope.toml is
judged on the converged contact state with water standing to the crest, by the interaction
integral and by sampled stress: K_I, K_II, T, the largest sigma_theta at r0, the decision and
the kink. Then the water rises in the crack from its bottom to the crest, and the lowest level
at which each criterion lets the crack grow is found (a scan, then bisection).

    python scripts/slope_study.py [--h 0.4] [--angles 60,70,75,80,90] [--out table.md]

Prints a Markdown table (one row per angle, support and criterion).
"""

from __future__ import annotations

import argparse
import copy
import sys
import tomllib
from pathlib import Path

import numpy as np

import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.contact.iteration import scene_law, solve_with_contact  # noqa: E402
from pmm.discretize import discretize  # noqa: E402
from pmm.fracture.tips import crack_length, evaluate_tip, find_tips, tip_r0  # noqa: E402
from pmm.problem import problem_from_scene  # noqa: E402
from pmm.scene import parse_scene  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402

BASE = Path(__file__).resolve().parent.parent / "examples" / "slope.toml"
METHODS = ("interaction_integral", "sampled_stress")
#: levels scanned from the crack's bottom to the crest, then bisection steps
SCAN = 5
BISECT = 4


def slope_scene(base: dict, angle: float, left: str, level: float, h: float) -> dict:
    """The base scene with the face at ``angle`` degrees, the left side ``left`` ("xy" or "x")
    and the water at ``level``."""
    data = copy.deepcopy(base)
    crest, top, toe_y = 30.0, 20.0, 5.0
    toe_x = crest + (top - toe_y) / np.tan(np.radians(angle)) if angle < 90 else crest
    data["domain"]["boundary"] = [[0, 0], [60, 0], [60, toe_y], [float(toe_x), toe_y],
                                  [crest, top], [0, top]]
    data["mesh"]["size"] = h
    data["water"]["level"] = level
    data["supports"] = [{"side": "left", "fix": left}, {"side": "bottom", "fix": "xy"}]
    data.pop("probes", None)
    data["output"] = {"dir": "out/slope_study"}     # never written: the study solves in memory
    return data


def judge(data: dict) -> dict[str, object]:
    """Solve the scene with contact and judge its tip by both criteria."""
    scene = parse_scene(data, "slope_study")
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    contact = solve_with_contact(problem, disc, PETSc.COMM_SELF, scene_law(scene, problem),
                                 scene.contact.max_iterations if scene.contact else 50)
    u = contact.solution.all_piece_u(disc.covers.piece_covers)
    (tip,) = find_tips(problem)
    r0 = tip_r0(problem, tip, scene.fracture.r0, [crack_length(c.points) for c in problem.cracks])
    return {m: evaluate_tip(problem, disc, u, tip, m, r0, contact) for m in METHODS}


def critical_level(base: dict, angle: float, left: str, h: float, method: str,
                   bottom: float, top: float, cache: dict) -> float | None:
    """The lowest water level (bottom..top) at which ``method`` lets the crack grow, or None."""
    def grows(level: float) -> bool:
        key = round(level, 6)
        if key not in cache:
            cache[key] = judge(slope_scene(base, angle, left, level, h))
        return cache[key][method].grows

    levels = np.linspace(bottom, top, SCAN)
    flags = [grows(z) for z in levels]
    if not any(flags):
        return None
    k = flags.index(True)
    if k == 0:
        return float(levels[0])
    lo, hi = levels[k - 1], levels[k]
    for _ in range(BISECT):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return float(hi)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=0.4, help="mesh size, m")
    ap.add_argument("--angles", default="60,70,75,80,90", help="face angles, degrees")
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    apply_solver_options({})
    base = tomllib.loads(BASE.read_text())
    crack = np.array(base["cracks"][0]["points"], float)
    bottom, top = float(crack[:, 1].min()), float(base["water"]["level"])
    rows = ["| face deg | left | criterion | K_I kPa m^0.5 | K_II | T kPa | closed | "
            "sigma_theta(r0) kPa | strength kPa | kink deg | grows (water at crest) | "
            "critical water level m |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for angle in (float(a) for a in args.angles.split(",")):
        for left in ("xy", "x"):
            cache: dict = {}
            full = judge(slope_scene(base, angle, left, top, args.h))
            cache[round(top, 6)] = full
            for m in METHODS:
                st = full[m]
                crit = critical_level(base, angle, left, args.h, m, bottom, top, cache)
                rows.append(
                    f"| {angle:g} | {'fixed' if left == 'xy' else 'roller'} | {m} | "
                    f"{st.K_I / 1e3:.2f} | {st.K_II / 1e3:.2f} | {st.T / 1e3:.1f} | "
                    f"{'yes' if st.closed else 'no'} | {st.sigma_theta_max / 1e3:.2f} | "
                    f"{st.strength / 1e3:.2f} | {np.degrees(st.kink):.1f} | "
                    f"{'yes' if st.grows else 'no'} | "
                    f"{'none' if crit is None else f'{crit:.2f}'} |")
                print(rows[-1], file=sys.stderr, flush=True)
    table = "\n".join(rows)
    print(table)
    if args.out:
        Path(args.out).write_text(table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
