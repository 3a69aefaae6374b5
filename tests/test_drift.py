"""A body in static equilibrium stays at rest in the dynamic stage (BENCHMARKS 10, phi > alpha,
or held by cohesion): the slab on the 30 degree incline of test_contact_cycle, started from its
converged static contact solve, must not move.

It crept before: the dynamic contact samples both faces, each against the other's edges, and
gave every pair its point's full length, so the interface had twice the normal spring of the
static solve (at u0 the faces pushed each other apart with 2 W cos(alpha), one weight's normal
too much), and the shear springs started from zero, dropping the W sin(alpha) the static
springs carried: the slab slid 0.24 mm in 30 ms and did 5.9 J of friction work. Now each pair
stands for half its point's length, and the pairs touching at the start take the shear offset
of the start displacement (its tangential jump since the reference configuration).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli
from test_contact_cycle import N, S, slab_scene

ORIGIN = np.array([0.013, 0.021])       # slab_scene's
DURATION = 0.1


def scene(phi: float, cohesion: float) -> str:
    slab, base = ORIGIN + 2.0 * S + 0.3 * N, ORIGIN + 2.0 * S - 0.3 * N
    text = slab_scene(phi, "on")
    text = text.replace("young = 1.0e7", "young = 1.0e9")
    text = text.replace("duration = 0.02", f"duration = {DURATION}")
    text = text.replace("time_step = 0.005", "time_step = 0.005\nbeta = 0.3025\ngamma = 0.6")
    return text.replace("[joints]", f"""[[probes]]
name = "slab"
point = [{slab[0]!r}, {slab[1]!r}]
[[probes]]
name = "base"
point = [{base[0]!r}, {base[1]!r}]
[joints]
cohesion = {cohesion!r}""")


@pytest.mark.parametrize("phi, cohesion", [(35.0, 0.0), (25.0, 5000.0)])
def test_a_slab_in_static_equilibrium_stays_at_rest_in_the_dynamic_stage(tmp_path, phi,
                                                                          cohesion):
    (tmp_path / "slab.toml").write_text(scene(phi, cohesion))
    res = run_cli(["slab.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["static"]["outcome"] == "stands"
    slide = [float(np.subtract(a["displacement"], b["displacement"]) @ S)
             for a, b in zip(s["probes"]["slab"], s["probes"]["base"])]
    static, dynamic = slide[0], slide[1:]
    assert abs(static) > 1e-6                       # the static shear springs are stretched
    # it stays where the static solve left it (it slid 2.4e-4 m before), to 1e-3 of the
    # elastic offset
    assert np.max(np.abs(np.subtract(dynamic, static))) < 1e-3 * abs(static)
    energy = s["dynamic"]["energy"]
    weight = 2.0e4 * 4.0 * 0.6
    assert max(e["kinetic"] for e in energy) < 1e-9 * weight * 1.0   # J: at rest (was 0.75 J)
    assert energy[-1]["friction"] < 1e-3                            # J (was 5.9 J)
