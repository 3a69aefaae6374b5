"""Every probe of the scene is listed in summary.json's `probes`, with no records, when the run
fails before its first step (a script reading probes[name] finds the probe, not a KeyError)."""

from __future__ import annotations

import json

import pytest

from pmm.verify.builders import incline_scene
from runner import run_cli

pytest.importorskip("petsc4py")


def test_probes_listed_when_the_first_solve_fails(tmp_path):
    text = incline_scene(20.0, analysis='static = true\ndynamic = "off"')   # 30 deg > phi: slides
    (tmp_path / "box.toml").write_text(text)
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed" and "no static equilibrium" in summary["error"]
    assert summary["probes"] and all(v == [] for v in summary["probes"].values())
