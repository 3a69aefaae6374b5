"""Stability cases: stiff and extreme problems, each with a physical check that passes or fails.

Every case returns (value, passed, detail): the number the check is about, whether it holds, and
in words what was measured. A case that raises fails with the error as its detail. A case
registered with ``needs`` and no ``run`` is reported as not run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..scene import COORDINATE_LIMIT
from . import builders as B
from . import exact
from .solve import solve, solve_contact


@dataclass(frozen=True)
class StabilityCase:
    case: str
    check: str
    run: Callable[[], tuple[float, bool, str]] | None = None
    needs: str | None = None
    quick: bool = True                      # part of --quick


def _column_error(h: float, **kw) -> float:
    corner = kw.pop("corner", (0.013, 0.017))
    s = solve(B.column(h, corner=corner, **kw))
    C = dict(B.COLUMN, **{k: v for k, v in kw.items() if k in B.COLUMN})
    ref = exact.column_settlement(C["gamma"], C["H"], C["E"], C["nu"])
    return float(s.u_at([B.column_top(corner, C["B"], C["H"])])[0, 1] / ref - 1)


def contrast() -> tuple[float, bool, str]:
    from ..contact.law import joint_law

    p, h = 1.0e5, 0.2
    problem = B.stacked(h, 1.0e10, 1.0e4, p)
    s = solve_contact(problem, joint_law(1.0e10, h, 0.0, 30.0, 0.0, 0.0))
    err = float(np.abs(s.stress()[:, 1] + p).max() / p)
    return err, err < 1e-3, f"max |sigma_yy + p| / p = {err:.2e} over both bodies"


def incompressible(nu: float) -> Callable[[], tuple[float, bool, str]]:
    def run():
        err = _column_error(0.25, nu=nu)
        return err, abs(err) < 1e-2, f"settlement error {err:+.2e} at h = 0.25 (nu = 0.3: 8e-6)"
    return run


def locking() -> tuple[float, bool, str]:
    T = B.TIMOSHENKO
    nu = 0.499
    s = solve(B.timoshenko(1.0, nu=nu, plane="strain"))
    v = s.u_at([(T["L"] - 1e-9, 0.0)])[0, 1]
    ref = exact.timoshenko_displacement(np.array([[T["L"], 0.0]]), T["L"], T["D"], T["P"],
                                        T["E"], nu, "strain")[0, 1]
    err = float(v / ref - 1)
    return err, abs(err) < 0.05, f"tip deflection error {err:+.2%} at h = D/12"


def penalty(factor: float) -> Callable[[], tuple[float, bool, str]]:
    def run():
        from ..contact.law import PENALTY_FACTOR, joint_law

        E, p, h = 1.0e7, 1.0e5, 0.2
        k_n = factor * PENALTY_FACTOR * E / h
        s = solve_contact(B.stacked(h, E, E, p), joint_law(E, h, k_n, 30.0, 0.0, 0.0))
        r = s.contact
        g_n = np.einsum("mk,mk->m", r.jump, r.points.normal)
        pen = float(np.max(np.abs(-g_n * k_n / p - 1)))
        err = float(np.abs(s.stress()[:, 1] + p).max() / p)
        ok = pen < 1e-3 and err < 1e-4 and r.solution.residual < 1e-9
        return pen, ok, (f"penetration / (p / k_n) - 1 = {pen:.2e}, stress error {err:.2e}, "
                         f"residual {r.solution.residual:.1e}")
    return run


def slivers() -> tuple[float, bool, str]:
    h = 0.5
    corner = (0.25, 0.5)
    ref = _column_error(h, corner=corner, origin=(0.0, corner[1]))
    err = _column_error(h, corner=corner, origin=(0.0, corner[1] + 1e-9 * h))
    diff = abs(err - ref)
    return diff, diff < 1e-6, (f"base 1e-9 h below a grid row: settlement {err:+.3e} vs "
                               f"{ref:+.3e} on the row")


def slender_bar() -> tuple[float, bool, str]:
    t = 2.5e5
    s = solve(B.bar(0.5, 1000.0, 1.0, t))
    err = float(np.abs(s.stress() - [t, 0.0, 0.0]).max() / t)
    return err, err < 1e-8, f"max |sigma - (t, 0, 0)| / t = {err:.2e} over {len(s.disc.pieces)} pieces"


def _cantilever_error(L: float, D: float, h: float) -> float:
    s = solve(B.timoshenko(h, L=L, D=D, P=1.0, n_end=4))
    T = B.TIMOSHENKO
    ref = exact.timoshenko_displacement(np.array([[L, 0.0]]), L, D, 1.0, T["E"], T["nu"],
                                        "stress")[0, 1]
    return float(s.u_at([(L - 1e-9, 0.0)])[0, 1] / ref - 1)


def slender_cantilever() -> tuple[float, bool, str]:
    """The slenderness must not add to the mesh error: 1:1000 against 1:10 at the same h / D."""
    err, short = _cantilever_error(1000.0, 1.0, 0.25), _cantilever_error(10.0, 1.0, 0.25)
    diff = abs(err - short)
    return diff, diff < 0.01, (f"tip deflection error {err:+.2%} at 1:1000, {short:+.2%} at 1:10 "
                               "(h = D/4: the mesh error of constant-strain bending)")


def fine_mesh() -> tuple[float, bool, str]:
    err = _column_error(B.COLUMN["H"] / 400)
    return err, abs(err) < 1e-5, f"settlement error {err:+.2e} at h = H/400"


def _bar_u(t: float, E: float) -> np.ndarray:
    s = solve(B.bar(0.5, 5.0, 1.3, t, E=E))
    return s.u_at([(5.0, 0.5), (2.5, 1.0)])


def huge_load() -> tuple[float, bool, str]:
    u1, u12 = _bar_u(1.0, 3.0e7), _bar_u(1.0e12, 3.0e7)
    diff = float(np.abs(u12 / 1e12 - u1).max() / np.abs(u1).max())
    summary = _run_cli(HUGE_LOAD)
    if summary is None or summary["status"] != "completed":
        said = "the command-line run did not complete"
        warned = False
    else:
        warned = any("small-strain" in w for w in summary.get("warnings", []))
        said = ("summary.json warns of small strain" if warned else
                "summary.json has no small-strain warning (strain 3e4)")
    return diff, diff < 1e-10 and warned, f"u(1e12 Pa) / 1e12 - u(1 Pa) = {diff:.1e} relative; {said}"


def tiny_modulus() -> tuple[float, bool, str]:
    u1, u0 = _bar_u(1.0, 1.0), _bar_u(1.0, 3.0e7)
    diff = float(np.abs(u1 / 3.0e7 - u0).max() / np.abs(u0).max())
    return diff, diff < 1e-10, f"u(E = 1 Pa) / 3e7 - u(E = 3e7 Pa) = {diff:.1e} relative"


def far_coordinates() -> tuple[float, bool, str]:
    """The column and its grid moved together by -1e9 m (and -1e6 m): the same cut pattern, so any
    change is round-off. -1e9 keeps the body inside the coordinates a scene accepts."""
    o = B.generic_origin(0.5)

    def moved(off: float) -> float:
        return _column_error(0.5, corner=(off + 0.013, off + 0.017), origin=(off + o[0], off + o[1]))

    ref, mid, off = moved(0.0), moved(-1e6), moved(-COORDINATE_LIMIT)
    diff = abs(off - ref)
    return diff, diff < 1e-4, (f"settlement error {off:+.3e} at -1e9 m, {mid:+.3e} at -1e6 m, "
                               f"{ref:+.3e} at the origin (same grid placement)")


def scale(factor: float) -> Callable[[], tuple[float, bool, str]]:
    def run():
        C = B.COLUMN
        ref = _column_error(0.5)
        err = _column_error(0.5 * factor, B=C["B"] * factor, H=C["H"] * factor,
                            corner=(0.013 * factor, 0.017 * factor))
        diff = abs(err - ref)
        return diff, diff < 1e-8, f"settlement error {err:+.3e} at {factor:g} x the size vs {ref:+.3e}"
    return run


def crack_near_row() -> tuple[float, bool, str]:
    h, a = 0.1, 1.0
    # a crack along y = 1e-9 h with the grid origin at 0: it passes 1e-9 h above row-0 nodes
    G = B.GRIFFITH
    s = solve(B.griffith(h, half_width=5.0, centre=(0.0, 1e-9 * h), origin=(0.0, 0.0)))
    ref = solve(B.griffith(h, half_width=5.0))
    cod = s.jump((0.0, 1e-9 * h), (0.0, 1.0))[1]
    cod_ref = ref.jump(B.GRIFFITH_CENTRE, (0.0, 1.0))[1]
    K = np.mean([t.K_I for t in s.tips()]) / exact.griffith_K(G["p"], a) - 1
    diff = float(cod / cod_ref - 1)
    ok = bool(np.isfinite(cod) and abs(diff) < 0.05 and abs(K) < 0.05)
    return diff, ok, (f"opening {diff:+.2%} from the generic position, K_I error {K:+.2%}, "
                      f"residual {s.residual:.1e}")


def _slanted(h: float, centre, beta_deg: float = 23.0, origin=(0.0, 0.0)):
    G = B.GRIFFITH
    return solve(B.cracked_plate(h, 1.0, beta_deg, (0.0, 0.0, 0.0), G["p"], 5.0, G["E"], G["nu"],
                                 centre, origin))


def crack_near_node() -> tuple[float, bool, str]:
    """A crack at 23 degrees whose middle passes 1e-9 h from grid node (0, 0)."""
    h = 0.1
    near = np.array([0.6, 0.8]) * 1e-9 * h
    s, ref = _slanted(h, near), _slanted(h, B.GRIFFITH_CENTRE)
    t = np.radians(23.0)
    n = (-np.sin(t), np.cos(t))
    diff = float(s.jump(near, n) @ n / (ref.jump(B.GRIFFITH_CENTRE, n) @ n) - 1)
    return diff, abs(diff) < 0.05, f"opening {diff:+.2%} from a generic position's"


def tip_on_node() -> tuple[float, bool, str]:
    """A crack at 23 degrees whose tip lies 1e-9 h from grid node (10, 0)."""
    h, a = 0.1, 1.0
    t = np.radians(23.0)
    tip = np.array([10 * h, 0.0]) + np.array([0.6, 0.8]) * 1e-9 * h
    s = _slanted(h, tip - a * np.array([np.cos(t), np.sin(t)]))
    K = [st.K_I / exact.griffith_K(B.GRIFFITH["p"], a) - 1 for st in s.tips()]
    near = K[int(np.argmin([np.hypot(*(st.tip.point - tip)) for st in s.tips()]))]
    return near, abs(near) < 0.05, f"K_I error {near:+.2%} at that tip ({K[0]:+.2%}, {K[1]:+.2%})"


def tiny_body() -> tuple[float, bool, str]:
    err = _column_error(1.0, B=0.1, H=0.2)
    return err, abs(err) < 0.1, f"a 0.1 x 0.2 column on h = 1: settlement error {err:+.2%}"


def _run_cli(scene: str, ranks: int = 1) -> dict | None:
    """Run ``python -m pmm`` on a scene text (on ``ranks`` MPI ranks); its summary.json or None."""
    with tempfile.TemporaryDirectory(prefix="pmm-verify-") as tmp:
        path = Path(tmp) / "scene.toml"
        path.write_text(scene)
        env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
        cmd = [sys.executable, "-m", "pmm", str(path), "--out", str(Path(tmp) / "out"), "--quiet"]
        if ranks > 1:
            cmd = ["mpirun", "-n", str(ranks), *cmd]
        subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
        summary = Path(tmp) / "out" / "summary.json"
        return json.loads(summary.read_text()) if summary.exists() else None


WET_BLOCK = """
[scene]
name = "wet"
[mesh]
size = 0.2
origin = [0.0071, 0.0113]
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
tensile_strength = 1.0e9
[domain]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0]]
[[cracks]]
points = [[3.0137, 5.0], [3.0137, 2.7]]
[water]
level = 5.0
[fracture]
method = "interaction_integral"
[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[probes]]
name = "mouth"
point = [3.1, 4.9]
"""


def two_ranks() -> tuple[float, bool, str]:
    one, two = _run_cli(WET_BLOCK, 1), _run_cli(WET_BLOCK, 2)
    if one is None or two is None or one["status"] != "completed" or two["status"] != "completed":
        return float("nan"), False, "a run did not complete"
    u1 = np.array(one["probes"]["mouth"][-1]["displacement"])
    u2 = np.array(two["probes"]["mouth"][-1]["displacement"])
    k1, k2 = one["tips"][0]["K_I"], two["tips"][0]["K_I"]
    diff = float(max(np.abs(u2 - u1).max() / np.abs(u1).max(), abs(k2 / k1 - 1)))
    return diff, diff < 1e-8, (f"probe displacement and K_I ({k1:.6g}) of a water-filled crack "
                               f"under gravity differ by {diff:.1e} between 1 and 2 ranks")


HUGE_LOAD = """
[scene]
name = "strain"
gravity = 0.0
[mesh]
size = 0.5
[material]
young = 3.0e7
poisson = 0.3
[domain]
boundary = [[0.0, 0.0], [5.0, 0.0], [5.0, 1.3], [0.0, 1.3]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "right"
traction = [1.0e12, 0.0]
"""


def _energy(moved) -> tuple[np.ndarray, float]:
    """Total energy records and max |work of gravity| of a dynamic run."""
    e = moved.energy
    return (np.array([x["total"] for x in e]), float(np.max(np.abs([x["gravity"] for x in e]))))


DYNAMIC_STEPS = (1e-5, 1e-4, 1e-3, 1e-2, 1e-1)


def dynamic_steps() -> tuple[float, bool, str]:
    """The confined column under sudden gravity, 100 steps of each size from 1e-5 s (T/50000) to
    1e-1 s (T/5; the mesh's highest modes are stepped far past their period): the total energy
    after the first step never above its value there, against the largest work of gravity."""
    from .solve import run_dynamic

    _, T, _ = B.column_constants()
    worst, parts = -np.inf, []
    runs = [run_dynamic(B.column_scene(100 * dt, dt, 1)) for dt in DYNAMIC_STEPS]
    scale = max(_energy(m)[1] for m in runs)
    for dt, m in zip(DYNAMIC_STEPS, runs):
        total, _ = _energy(m)
        grow = float(np.max(total[1:] - total[1]) / scale)
        worst = max(worst, grow)
        parts.append(f"{dt:g} s: {grow:+.1e}")
    return worst, worst < 1e-6, ("largest rise of the energy after the first step / max work "
                                 "of gravity, 100 steps each: " + ", ".join(parts))


def planar_failure() -> tuple[float, bool, str]:
    """Priest's slope (BENCHMARKS 14) by pmm.stability's rigid block (the linear program of
    contact forces, as a separated mass is judged) against the published 1.049 and the closed
    form; the planar form alongside."""
    from ..stability import factor_of_safety

    P = B.PRIEST
    mass, surface, water = B.priest_slope()
    tp = np.tan(np.radians(P["phi"]))
    rigid = factor_of_safety(mass, surface, P["c"], tp, water, P["gamma"], method="rigid")
    planar = factor_of_safety(mass, surface, P["c"], tp, water, P["gamma"])
    closed = exact.hoek_bray_planar(**P)
    err = rigid.factor / closed - 1
    return err, abs(rigid.factor - 1.049) < 5e-4 and abs(err) < 1e-6, (
        f"rigid block {rigid.factor:.6f}, {planar.method} {planar.factor:.6f}, closed form "
        f"{closed:.6f} (Priest: 1.049); rigid / closed - 1 = {err:+.1e}")


LONG_STEPS = 10_000


def long_run() -> tuple[float, bool, str]:
    """10^4 steps of T/40 (250 periods) of the confined column at h = 1: the drift of the
    total energy from the first step on."""
    from .solve import run_dynamic

    _, T, _ = B.column_constants()
    dt = T / 40
    m = run_dynamic(B.column_scene(LONG_STEPS * dt, dt, LONG_STEPS // 100, h=1.0))
    total, scale = _energy(m)
    drift = float(np.max(np.abs(total[1:] - total[1])) / scale)
    return drift, m.steps == LONG_STEPS and drift < 1e-6, (
        f"{m.steps} steps in {m.seconds:.1f} s ({1e3 * m.seconds / m.steps:.2f} ms a step): "
        f"max |E - E(first step)| / max work of gravity = {drift:.1e}; the first step "
        f"{(total[1] - total[0]) / scale:+.1e}")

CASES: list[StabilityCase] = [
    StabilityCase("Young's modulus contrast 1e6, stacked bodies",
                  "uniform sigma_yy = -p in both bodies to 1e-3", contrast),
    StabilityCase("nu = 0.499, plane strain, confined column",
                  "settlement within 1% of -gamma H^2 / (2 M)", incompressible(0.499)),
    StabilityCase("nu = 0.4999999, plane strain, confined column",
                  "settlement within 1% of -gamma H^2 / (2 M)", incompressible(0.4999999)),
    StabilityCase("nu = 0.499, plane strain, cantilever (locking)",
                  "tip deflection within 5% of Timoshenko's at h = D/12", locking),
    StabilityCase("contact penalty 1e-3 x default",
                  "penetration p / k_n to 1e-3, uniform stress to 1e-4", penalty(1e-3)),
    StabilityCase("contact penalty 1e4 x default",
                  "penetration p / k_n to 1e-3, uniform stress to 1e-4", penalty(1e4)),
    StabilityCase("slivers of 1e-9 h", "settlement equal to the unslivered grid's to 1e-6",
                  slivers),
    StabilityCase("1:1000 bar in tension", "sigma = (t, 0, 0) in every piece to 1e-8",
                  slender_bar),
    StabilityCase("1:1000 cantilever", "tip deflection error within 1% of a 1:10 beam's at the "
                  "same h = D/4", slender_cantilever),
    StabilityCase("h = L/400", "settlement within 1e-5 of the closed form", fine_mesh),
    StabilityCase("load of 1e12 Pa", "u linear in the load to 1e-10, and a small-strain warning",
                  huge_load),
    StabilityCase("Young's modulus of 1 Pa", "u proportional to 1/E to 1e-10", tiny_modulus),
    StabilityCase("coordinates offset by 1e9 m", "settlement error changes by < 1e-4",
                  far_coordinates),
    StabilityCase("body 1e-6 times the size", "settlement error changes by < 1e-8", scale(1e-6)),
    StabilityCase("body 1e4 times the size", "settlement error changes by < 1e-8", scale(1e4)),
    StabilityCase("crack 1e-9 h from a grid node", "opening within 5% of a generic position's",
                  crack_near_node),
    StabilityCase("crack tip 1e-9 h from a grid node", "K_I within 5% of p sqrt(pi a)",
                  tip_on_node),
    StabilityCase("crack 1e-9 h above a row of grid nodes",
                  "opening within 5% of a generic position's, K_I within 5%", crack_near_row),
    StabilityCase("body smaller than one triangle", "settlement within 10%", tiny_body),
    StabilityCase("two MPI ranks against one", "probe and K_I equal to 1e-8", two_ranks),
    StabilityCase("dynamic steps from 1e-5 to 1e-1 s",
                  "energy does not grow (average acceleration): no rise above 1e-6 of the work "
                  "of gravity", dynamic_steps),
    StabilityCase("planar failure with a water-filled tension crack (BENCHMARKS 14), rigid "
                  "block", "factor of safety within 5e-4 of Priest's 1.049 and within 1e-6 of "
                  "Hoek & Bray's closed form", planar_failure),
    StabilityCase("long dynamic run", f"energy drift over {LONG_STEPS} steps below 1e-6 of the "
                  "work of gravity", long_run),
]


def run_case(c: StabilityCase) -> dict:
    """The report entry of one case."""
    entry = {"case": c.case, "check": c.check, "value": None, "passed": None}
    if c.run is None:
        entry["detail"] = f"not run: needs {c.needs}"
        return entry
    t0 = time.perf_counter()
    try:
        value, passed, detail = c.run()
        entry.update(value=float(value), passed=bool(passed), detail=detail)
    except Exception as err:  # a case that fails to run is a failing case, with what failed
        entry.update(passed=False, detail=f"failed to run: {type(err).__name__}: {err}")
    entry["seconds"] = time.perf_counter() - t0
    return entry
