"""The critical water level of a rain whose growth starts at its first level is only an upper
bound (the crack may grow at lower water, or dry): summary.json warns, naming the level.
A coarse copy of examples/slope.toml with a vertical face (h = 0.8, one event), where the crack
grows at the rain's first level."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import tomli_w

from pmm.static_stage import first_level_critical
from runner import ROOT, run_cli


def test_first_level_critical_only_at_the_first_level_of_a_rain():
    levels = (16.0, 18.0, 20.0)
    assert "16 m" in first_level_critical(levels, 16.0)
    assert first_level_critical(levels, 18.0) is None          # a critical level found
    assert first_level_critical(levels, None) is None          # no growth
    assert first_level_critical((20.0,), 20.0) is None         # no rain: one level


def vertical_face(tmp: Path, start_level: float, increments: int) -> Path:
    data = tomllib.loads((ROOT / "examples" / "slope.toml").read_text())
    data["mesh"]["size"] = 0.8
    data["domain"]["boundary"] = [[0, 0], [60, 0], [60, 5], [30, 5], [30, 20], [0, 20]]
    data["fracture"].update(growth_length=2.4, max_events=1)
    data["water"].update(start_level=start_level, increments=increments)
    data["analysis"]["dynamic"] = "off"
    data.pop("probes")
    data.pop("dynamic")
    path = tmp / "vertical.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def test_growth_at_the_first_level_warns(tmp_path):
    scene = vertical_face(tmp_path, 16.0, 2)
    res = run_cli([str(scene), "--out", str(tmp_path / "out"), "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    static = summary["static"]
    assert static["events"] == 1
    assert static["critical_water_level"] == 16.0
    hits = [w for w in summary["warnings"] if "growth started at the first water level" in w]
    assert len(hits) == 1 and "16 m" in hits[0]
