"""The factor of safety of a mass the scene's own cracks cut off from the start (BENCHMARKS 14
written as a user would: the tension crack and the sliding plane as one pre-existing crack),
in summary.json ``static.factor_of_safety`` whether the mass stands or not; a body apart from
the start without a crack (a block on an incline) gets none."""

from __future__ import annotations

import json

import pytest

from pmm.verify import builders as B, exact
from runner import run_cli

pytest.importorskip("petsc4py")


planar_scene = B.planar_slope_scene


def hoek_bray(H, face, plane, z, zw, c, phi, gamma):
    return exact.hoek_bray_planar(H, face, plane, z, zw, c, phi, gamma, 9810.0)


def run(tmp_path, text: str, name: str):
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", f"out_{name}", "--quiet"], tmp_path)
    assert "Traceback" not in done.stderr
    return done.returncode, json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())


def test_priest_s_example_reads_hoek_and_bray_s_factor(tmp_path):
    """Priest's example (BENCHMARKS 14): FS = 1.049; the mass stands."""
    args = (30.0, 60.0, 30.0, 15.0, 3.75, 20e3, 30.0, 25e3)
    assert hoek_bray(*args) == pytest.approx(1.049, abs=5e-4)
    code, s = run(tmp_path, planar_scene(*args), "priest")
    assert code == 0 and s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] == pytest.approx(hoek_bray(*args), rel=1e-6)
    assert s["static"]["safety"]["method"].startswith("planar")
    assert "factor of safety on the crack 1.049" in s["static"]["reason"]


def test_a_mass_that_does_not_stand_has_its_factor_too(tmp_path):
    """Below FS = 1 the static stage finds no static equilibrium (exit 1); the factor says by
    how much."""
    args = (20.0, 70.0, 35.0, 8.0, 4.0, 27e3, 32.0, 26e3)
    code, s = run(tmp_path, planar_scene(*args), "slides")
    assert code == 1 and "no static equilibrium" in s["error"]
    assert s["static"]["factor_of_safety"] == pytest.approx(hoek_bray(*args), rel=1e-6)
    assert s["static"]["factor_of_safety"] < 1.0


def test_a_block_apart_without_a_crack_gets_no_factor(tmp_path):
    """Two bodies (a block on a base), no crack: nothing is cut off by a crack path."""
    text = """[scene]
name = "block"
[mesh]
size = 0.5
origin = [0.0137, 0.0291]
[material]
young = 1.0e8
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
boundary = [[0, 0], [6, 0], [6, 1], [0, 1]]
[[bodies]]
name = "block"
boundary = [[2, 1], [4, 1], [4, 2], [2, 2]]
[[supports]]
body = "base"
[joints]
friction_angle = 30.0
[analysis]
dynamic = "off"
"""
    code, s = run(tmp_path, text, "block")
    assert code == 0 and s["static"]["factor_of_safety"] is None
