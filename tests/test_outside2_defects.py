"""Outside checks, second pass: BENCHMARKS 10 cases that failed, kept as tests of the fix.
The column at rest, whose time step was cut again and again (the rotation correction's
settling judged against a right-hand side at round-off), steps on without cuts since the
dynamic stage settles its start.

A soft block (E = 2e7) resting on a stiff incline (E = 5e9) at 35 degrees with phi = 40 must
stay. It slid 0.178 m in 0.5 s on 1 and 2 ranks once the dynamic stage started (the energy
total jumping from -2.2 J to +569 J in the first step): the static stage sampled the
interface on the incline's edges only, leaving the block's lower corner unheld (it sank
4e-6 m into the incline, which the dynamic stage's springs pushed back at once), under an
automatic penalty of 100 x 5e9 / h, 25 000 x the block's E / h. Both faces are sampled now,
the automatic penalty of a pair is the softer body's, and the block stays
(tests/test_softblock.py).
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
    # it stays: the dynamic stage adds less than 1 % of the static stage's elastic offset
    # (1.3e-4 m) to it; measured 9e-15 m (0.178 m before)
    assert np.abs(d - d[0]).max() < 1e-6
    # nothing moves and the energy does not grow: the total changes only by the penalty term
    # as points at the friction limit swap stick and slip at rest, within 1 % of the gravity
    # term (4.3 J); measured +4e-3 J (+569 J in the first step before)
    e = s["dynamic"]["energy"]
    assert max(x["kinetic"] for x in e) < 1e-9
    total = [x["total"] for x in e]
    assert max(total) - total[0] < 0.01 * abs(e[0]["gravity"])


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
