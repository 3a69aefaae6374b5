"""A crack path that cuts a body apart with every part it cuts off held by supports (fixed in
x and y) leaves nothing to slide: the static stage goes on on the cut geometry (its parts have
a static equilibrium) and dynamic = "auto" does not take over; summary.json says so
(separated, held_parts, the reason). A part cut off that is free still ends the stage."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmm.discretize import discretize
from pmm.mechanisms import cut_off_parts
from pmm.problem import CrackData, Dirichlet, MaterialData, Problem, body_polygon
from runner import run_cli
from test_held_parts import CUT

AUTO = CUT.replace('dynamic = "off"', 'dynamic = "auto"') + """
[[probes]]
name = "right"
point = [8.0, 4.0]
"""


def run(tmp_path, text: str):
    (tmp_path / "cut.toml").write_text(text)
    res = run_cli(["cut.toml", "--out", "out"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads((tmp_path / "out" / "summary.json").read_text()), res.stdout + res.stderr


def test_parts_held_by_supports_carry_on_statically(tmp_path):
    """The box of test_held_parts, cut in two by its crack, both halves on the fixed base."""
    summary, log = run(tmp_path, AUTO)
    static = summary["static"]
    assert static["separated"] is True and summary["bodies"] == 2
    assert static["held_parts"] == 1
    assert static["outcome"] == "stands" and static["factor_of_safety"] is None
    assert "no free mass, nothing to slide" in static["reason"]
    assert "the static stage goes on on the cut geometry" in log
    assert "dynamic_start" not in static
    assert summary["dynamic"]["steps"] == 0                      # auto did not take over
    # the cut geometry was solved: the last step is a static solve, not an unsolved frame
    assert static["steps"] == 2 and summary["events"][-1]["unstable"] is True
    right = [r for r in summary["probes"]["right"] if r["stage"] == "static"]
    assert [r["step"] for r in right] == [0, 1] and all(r["stage"] == "static"
                                                       for r in summary["probes"]["right"])
    assert np.abs(right[-1]["displacement"]).max() > 0
    assert "the growth is unstable" not in log      # the cut, not a tip that still grows


def test_cut_off_parts_tell_held_from_free():
    """A box cut across by a crack: the part under it on the fixed base is held; the part above,
    fixed only in x on its side, is a free mass (it may fall)."""
    body = body_polygon([(0, 0), (4, 0), (4, 4), (0, 4)])
    bottom = np.array([[0, 0, 0.0, 0.0, 4.0, 0.0]])   # [body, ring, x0, y0, x1, y1]
    left_top = np.array([[0, 0, 0.0, 3.0, 0.0, 4.0]])
    for fixes, free in ((("xy", "x"), True), (("xy", "xy"), False)):
        problem = Problem(h=0.5, bodies=[body], body_material=np.array([0]),
                          materials=[MaterialData(1e7, 0.3, 2e4)],
                          cracks=[CrackData(np.array([[0.0, 2.01], [4.0, 2.01]]))],
                          dirichlet=[Dirichlet(bottom, fixes[0]), Dirichlet(left_top, fixes[1])])
        disc = discretize(problem)
        cut_off, held = cut_off_parts(disc, list(fixes))
        assert len(cut_off) == 2 and cut_off.sum() == 1
        assert bool((cut_off & ~held).any()) is free
        assert held[~cut_off].all()      # the lower part, on the base
