"""Imposed displacements on supports (``[[supports]] displacement``), the load of displaced grips.

A box pulled by its top edge (bottom on rollers in y, the left side on rollers in x, top
displaced by d in y) is in uniaxial stress in plane stress: sigma_yy = E d / H everywhere,
sigma_xx = 0, u_y = d y / H (a patch test: exact to round-off up to Nitsche's terms).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli

BOX = """
[scene]
name = "pull"
plane = "stress"
gravity = 0.0
[mesh]
size = 0.7
[material]
young = 2.0e9
poisson = 0.25
[domain]
boundary = [[0, 0], [6, 0], [6, 4], [0, 4]]
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "top"
fix = "y"
displacement = [0.0, 2.0e-3]
[[probes]]
name = "p"
point = [4.3, 2.9]
"""


def test_a_displaced_top_edge_gives_uniaxial_stress(tmp_path):
    (tmp_path / "pull.toml").write_text(BOX)
    done = run_cli(["pull.toml", "--out", "out"], tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    probe = summary["probes"]["p"][-1]
    assert probe["stress"][1] == pytest.approx(2.0e9 * 2.0e-3 / 4.0, rel=1e-8)
    assert abs(probe["stress"][0]) < 1e-8 * 1.0e6
    assert probe["displacement"][1] == pytest.approx(2.0e-3 * 2.9 / 4.0, rel=1e-8)
    assert probe["displacement"][0] == pytest.approx(-0.25 * 1.0e-3 / 2.0 * 4.3, rel=1e-8)
    resolved = (tmp_path / "out" / "scene.toml").read_text()
    assert "displacement = [0.0, 0.002]" in resolved


def test_a_displacement_of_a_free_component_is_refused(tmp_path):
    (tmp_path / "bad.toml").write_text(BOX.replace("displacement = [0.0, 2.0e-3]",
                                                   "displacement = [1.0e-3, 2.0e-3]"))
    done = run_cli(["bad.toml"], tmp_path)
    assert done.returncode == 2
    assert "bad.toml: supports[2].displacement: the x component" in done.stderr
    assert "Traceback" not in done.stderr
