"""Outside checks, second pass: BENCHMARKS 10 cases that fail today, kept as strict expected
failures so that the fix shows (and the marker must then go). The column at rest, whose time
step was cut again and again (the rotation correction's settling judged against a right-hand
side at round-off), steps on without cuts since the dynamic stage settles its start.

A soft block (E = 2e7) resting on a stiff incline (E = 5e9) at 35 degrees with phi = 40 must
stay: its static contact solve (automatic penalty 100 x 5e9 / h, 25 000 x the block's E / h)
settles with 8 of 15 points open and 6 slipping, and the dynamic stage started from that
equilibrium sends the block down the slope (0.178 m in 0.5 s on 1 and 2 ranks; the energy
total jumps from -2.2 J to +569 J in the first step).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli
from test_outside2 import history, incline, slid

pytest.importorskip("petsc4py")


def test_a_soft_block_in_static_equilibrium_on_a_stiff_incline_stays(tmp_path):
    text = incline(35.0, 40.0).replace("static = false\n", "")
    (tmp_path / "stay.toml").write_text(text)
    done = run_cli(["stay.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["static"]["outcome"] == "stands"
    h = history(s, "c")
    d = slid(h, 35.0)
    assert np.abs(d - d[0]).max() < 1e-3                       # measured 0.178 m
    energy = [e["total"] for e in s["dynamic"]["energy"]]
    assert np.ptp(energy) < 10.0                               # J; measured 573


def test_a_column_in_static_equilibrium_steps_on_without_cuts(tmp_path):
    """BENCHMARKS 17's column after its static stage (dynamic = "on"): it stays at the static
    settlement (7e-9 m of drift). Before the dynamic start was settled, every few steps the
    time step was cut ("the rotation correction did not settle in 30 iterations"): the
    settling test is relative to ||f - K u||, round-off for a state in equilibrium; 289 steps
    and 55 factorizations where 88 steps of T1 / 80 do."""
    from test_outside2 import T1, column

    text = column(T1 / 80, 1.1 * T1).replace("static = false\n", "")
    (tmp_path / "col.toml").write_text(text)
    done = run_cli(["col.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    top = history(s, "top")[:, 2]
    static = [r for r in s["probes"]["top"] if r["stage"] == "static"][-1]["displacement"][1]
    assert np.abs(top - static).max() < 1e-6 * abs(static)
    assert s["dynamic"]["steps"] <= 89                         # measured 289
