"""The verification report: runs the registry, fits the rates, writes verify.json, a Markdown
page and PNG plots (matplotlib, the ``verify`` extra; imported only to plot)."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .cases import BENCHMARKS, Benchmark, clear_solves
from .stability import CASES, run_case


def relative_error(value: float, reference: float) -> float:
    """value / reference - 1: positive when the magnitude is too large, negative when too small
    (whatever the sign of the quantity); the plain difference when the reference is 0."""
    return value / reference - 1 if reference != 0 else value - reference


def fitted_rate(steps, errors) -> float | None:
    """The order p of |error| ~ C step^p by log-log least squares (None with < 2 usable runs)."""
    s = np.asarray(steps, float)
    e = np.abs(np.asarray(errors, float))
    ok = (e > 0) & np.isfinite(e) & (s > 0)
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(s[ok]), np.log(e[ok]), 1)[0])


def _runs(measure, steps, reference: float, resolution: str, log) -> list[dict]:
    from .cases import SOLVE_SECONDS

    runs = []
    for step in steps:
        before = dict(SOLVE_SECONDS)
        t0 = time.perf_counter()
        value = float(measure(step))
        seconds = time.perf_counter() - t0
        # a cached solve: its own time counts too
        seconds += sum(v for k, v in SOLVE_SECONDS.items() if k[1] == step and k in before)
        runs.append({"h": step if resolution == "h" else None,
                     "dt": step if resolution == "dt" else None, "ranks": 1, "value": value,
                     "error": relative_error(value, reference), "seconds": seconds})
        log(f"    {resolution} = {step:g}: {value:.6g} (error {runs[-1]['error']:+.3e}, "
            f"{seconds:.2f} s)")
    return runs


def run_benchmark(b: Benchmark, quick: bool, log=print) -> dict:
    """The verify.json entry of one benchmark (runs, rate; the P1 comparison under "fem")."""
    entry = {"name": b.name, "quantity": b.quantity, "reference": float(b.reference),
             "source": b.source, "runs": [], "rate": None, "resolution": b.resolution,
             "note": b.note, "status": "run"}
    if b.a is not None:
        entry["a"] = b.a
    if b.duration is not None:
        entry["duration"] = b.duration
    if b.measure is None:
        entry["status"] = f"not run: needs {b.needs}"
        return entry
    log(f"  {b.name}")
    if not b.reuse:
        clear_solves()
    steps = b.quick if quick else b.full
    try:
        entry["runs"] = _runs(b.measure, steps, b.reference, b.resolution, log)
    except Exception as err:   # a benchmark that fails stays in the report, failing
        entry["status"] = f"failed: {type(err).__name__}: {err}"
        return entry
    entry["rate"] = fitted_rate([r[b.resolution] for r in entry["runs"]],
                                [r["error"] for r in entry["runs"]])
    if b.fem is not None:
        from .fem_p1 import available

        if available():
            log("    P1 finite elements (scikit-fem):")
            fem_steps = b.fem_quick if quick else b.fem_full
            runs = _runs(b.fem, fem_steps, b.reference, b.resolution, log)
            entry["fem"] = {"method": "P1 finite elements on a body-fitted mesh (scikit-fem)",
                            "runs": runs,
                            "rate": fitted_rate([r["h"] for r in runs], [r["error"] for r in runs])}
    return entry


def warm_up() -> None:
    """One small solve (and one P1 solve) before the clock runs: imports and PETSc set-up are
    not the first run's cost."""
    from . import builders, fem_p1
    from .solve import solve

    solve(builders.column(1.0))
    if fem_p1.available():
        fem_p1.column_settlement(1.0)


def run_suite(quick: bool, log=print) -> dict:
    """The whole report as the dict written to verify.json."""
    t0 = time.perf_counter()
    warm_up()
    log("benchmarks:")
    benchmarks = [run_benchmark(b, quick, log) for b in BENCHMARKS]
    log("stability:")
    stability = []
    for c in CASES:
        e = run_case(c)
        state = "not run" if e["passed"] is None else ("pass" if e["passed"] else "FAIL")
        log(f"  {state:7s} {c.case}: {e['detail']}")
        stability.append(e)
    clear_solves()
    return {"benchmarks": benchmarks, "stability": stability,
            "mode": "quick" if quick else "full", "seconds": time.perf_counter() - t0}


# -- writing -------------------------------------------------------------------------------------

def write_json(report: dict, out: Path) -> Path:
    path = out / "verify.json"
    path.write_text(json.dumps(report, indent=1, allow_nan=False, default=_none))
    return path


def _none(x):
    return None


def _fmt(x, spec: str = ".4g") -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _cell(text: str) -> str:
    """Text for a Markdown table cell (a bar would end the cell)."""
    return text.replace("|", "\\|")


def one_percent_h(entry: dict) -> float | None:
    """The largest h whose run and every finer run are within 1%."""
    runs = sorted(entry["runs"], key=lambda r: -r["h"])
    for k, r in enumerate(runs):
        if all(abs(q["error"]) < 0.01 for q in runs[k:]):
            return r["h"]
    return None


def markdown(report: dict, images: list[str]) -> str:
    mode = report["mode"]
    lines = [f"# Accuracy and stability of pmm",
             "",
             f"Generated by `python -m pmm.verify{' --quick' if mode == 'quick' else ''} --out DIR "
             "--docs docs/accuracy.md` "
             f"(the {mode} run, {report['seconds']:.0f} s on one rank). Errors are relative, "
             "signed: value / reference - 1 (positive: the magnitude is too large). Seconds are the wall time of one run "
             "(cutting, assembly, MUMPS solve, evaluation; for the dynamic benchmarks the whole "
             "run through pmm's stages, its outputs included), on one rank of a shared 2-core "
             "machine. Rate: the fitted order of |error| against h, or against the time step dt for "
             "the dynamic benchmarks (log-log least squares). "
             "h is pmm's mesh size (edge of the equilateral math triangles); for the P1 "
             "finite elements, the leg of the right triangles of a structured body-fitted mesh.",
             ""]
    for img in images:
        lines += [f"![{img}]({img})", ""]
    lines += ["## Benchmarks", "",
              "| benchmark | reference | h or dt | value | error | seconds | rate |",
              "|---|---|---|---|---|---|---|"]
    for b in report["benchmarks"]:
        if b["status"] != "run":
            lines.append(f"| {b['name']} ({b['quantity']}) | {_fmt(b['reference'])} | "
                         f"{b['status']} | | | | |")
            continue
        for k, r in enumerate(b["runs"]):
            name = f"{b['name']} ({b['quantity']})" if k == 0 else ""
            ref = _fmt(b["reference"]) if k == 0 else ""
            rate = _fmt(b["rate"], ".2f") if k == 0 else ""
            step = f"h = {r['h']:g}" if r["h"] is not None else f"dt = {r['dt']:.4g}"
            lines.append(f"| {name} | {ref} | {step} | {r['value']:.6g} | "
                         f"{r['error']:+.2e} | {r['seconds']:.2f} | {rate} |")
    lines += ["", "Sources and notes:", ""]
    for b in report["benchmarks"]:
        note = f" {b['note']}." if b.get("note") else ""
        lines.append(f"- **{b['name']}**: {b['source']}.{note}")
    fem = [b for b in report["benchmarks"] if "fem" in b]
    if fem:
        lines += ["", "## The same problems by plain P1 finite elements", "",
                  "| benchmark | h | value | error | seconds | rate |", "|---|---|---|---|---|---|"]
        for b in fem:
            for k, r in enumerate(b["fem"]["runs"]):
                lines.append(f"| {b['name'] if k == 0 else ''} | {r['h']:g} | {r['value']:.6g} | "
                             f"{r['error']:+.2e} | {r['seconds']:.3f} | "
                             f"{_fmt(b['fem']['rate'], '.2f') if k == 0 else ''} |")
    st = report["stability"]
    ran = [c for c in st if c["passed"] is not None]
    passed = sum(c["passed"] for c in ran)
    lines += ["", "## Stability", "",
              f"{passed} of {len(ran)} cases that ran pass; "
              f"{len(st) - len(ran)} did not run.", "",
              "| case | check | value | result | what was measured |", "|---|---|---|---|---|"]
    for c in st:
        res = "not run" if c["passed"] is None else ("pass" if c["passed"] else "**FAIL**")
        lines.append(f"| {_cell(c['case'])} | {_cell(c['check'])} | {_fmt(c['value'], '.3g')} | "
                     f"{res} | {_cell(c['detail'])} |")
    lines += ["", "## Reading", ""] + reading(report)
    return "\n".join(lines) + "\n"


def _h(entry: dict, h: float) -> str:
    """h, and as a fraction of the crack length when the benchmark has one."""
    return f"h = {h:g}" + (f" = a/{entry['a'] / h:.3g}" if entry.get("a") else "")


def reading(report: dict) -> list[str]:
    """What the numbers say, worked out from them (so the text follows the run)."""
    out = []
    by_name = {b["name"]: b for b in report["benchmarks"] if b["status"] == "run" and b["runs"]}
    for name, entry in by_name.items():
        if "K_I" not in entry["quantity"] and "kink" not in entry["quantity"]:
            continue
        h1 = one_percent_h(entry)
        last = min(entry["runs"], key=lambda r: r["h"])
        where = (f"{_h(entry, h1)} and finer give 1%" if h1 is not None else
                 f"no h of this run gives 1% ({_h(entry, last['h'])}: {last['error']:+.2%})")
        out.append(f"- {name}: {where}; rate {_fmt(entry['rate'], '.2f')}, "
                   f"{last['seconds']:.1f} s at {_h(entry, last['h'])}.")
    fem = [b for b in report["benchmarks"] if "fem" in b and b["status"] == "run"]
    for b in fem:
        pm, fe = min(b["runs"], key=lambda r: r["h"]), min(b["fem"]["runs"], key=lambda r: r["h"])
        out.append(f"- {b['name']}: at the finest h pmm's error is {pm['error']:+.1e} in "
                   f"{pm['seconds']:.2f} s, P1 finite elements {fe['error']:+.1e} in "
                   f"{fe['seconds']:.3f} s (see the plot for the error per second).")
    finest = lambda b: min(b["runs"], key=lambda r: r[b.get("resolution", "h")])  # noqa: E731
    weak = [b for b in by_name.values() if abs(finest(b)["error"]) > 0.02]
    if weak:
        out.append("- Weak: " + "; ".join(
            f"{b['name']} ({finest(b)['error']:+.1%} at the finest {b.get('resolution', 'h')}"
            + (f": {b['note']}" if b.get("note") else "") + ")" for b in weak) + ".")
    failed = [c for c in report["stability"] if c["passed"] is False]
    if failed:
        out.append("- Failing stability cases: " + "; ".join(
            f"{c['case']} ({c['detail']})" for c in failed) + ".")
    out += dynamic_reading(report)
    broken = [f"{b['name']} ({b['status']})" for b in report["benchmarks"]
              if b["status"] != "run"]
    broken += [f"{c['case']} ({c['detail']})" for c in report["stability"] if c["passed"] is None]
    if broken:
        out.append("- Not run or failed to run: " + "; ".join(broken) + ".")
    return out


def dynamic_reading(report: dict) -> list[str]:
    """What a dynamic step costs (seconds / (duration / dt)), and the rates against dt."""
    out = []
    for b in report["benchmarks"]:
        if b.get("resolution") != "dt" or b["status"] != "run" or not b["runs"]:
            continue
        cost = [r["seconds"] / max(round(b["duration"] / r["dt"]), 1) for r in b["runs"]]
        last = min(b["runs"], key=lambda r: r["dt"])
        out.append(f"- {b['name']}: {1e3 * min(cost):.1f} to {1e3 * max(cost):.1f} ms a dynamic "
                   f"step (run's wall time / steps); rate {_fmt(b['rate'], '.2f')} against dt, "
                   f"{last['error']:+.1e} at dt = {last['dt']:.4g} s.")
    return out


def plots(report: dict, out: Path, prefix: str = "") -> list[str]:
    """error_vs_time.png and error_vs_h.png; [] when matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        return []
    run = [b for b in report["benchmarks"] if b["status"] == "run" and b["runs"]]
    moving = [b for b in run if b.get("resolution") == "dt"]
    still = [b for b in run if b.get("resolution") != "dt"]
    groups = [("bulk elasticity", [b for b in still if "crack" not in b["name"]]),
              ("cracks and contact", [b for b in still if "crack" in b["name"]]),
              ("dynamics (against dt)", moving)]
    names = []
    for what, xkey, fname in (("wall time of a run (s)", "seconds", "error_vs_time.png"),
                              ("mesh size h (dynamics: time step dt, s)", "h", "error_vs_h.png")):
        fig, axes = plt.subplots(1, 3, figsize=(13.5, 3.8), dpi=72)
        for ax, (title, items) in zip(axes, groups):
            for k, b in enumerate(items):
                color = f"C{k % 10}"
                key = b.get("resolution", "h") if xkey == "h" else xkey
                x = [r[key] for r in b["runs"]]
                y = [max(abs(r["error"]), 1e-16) for r in b["runs"]]
                ax.loglog(x, y, "o-", color=color, ms=3, lw=1.2, label=b["name"])
                if "fem" in b:
                    xf = [r[xkey] for r in b["fem"]["runs"]]
                    yf = [max(abs(r["error"]), 1e-16) for r in b["fem"]["runs"]]
                    ax.loglog(xf, yf, "s--", color=color, ms=3, lw=1.0, label=f"{b['name']}, P1 FEM")
            ax.set_title(title, fontsize=9)
            ax.set_xlabel(what, fontsize=8)
            ax.set_ylabel("|relative error|", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.grid(True, which="major", lw=0.3)
            if items:
                ax.legend(fontsize=6, loc="best")
        fig.tight_layout()
        fig.savefig(out / f"{prefix}{fname}")
        plt.close(fig)
        names.append(f"{prefix}{fname}")
    return names
