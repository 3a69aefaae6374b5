"""BENCHMARKS 9: the double cantilever beam's path veers off the centre line
(examples/dcb.toml, run from its scene file, fewer steps).

The T-stress ahead of a DCB crack is tensile, so its straight path is unstable (Cotterell &
Rice): a crack 0.05 m above the centre line y = 1 veers up, away from it (after 3 steps of
0.15 m the tip is at y = 1.08, kinks +4.4, +7.7, +11.8 deg), and one 0.05 m below veers down, the
mirror image (the grid is mirror-symmetric about the line). With no offset the set-up is
symmetric and the path stays on the line (K_II is 1e-12 K_I).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import ROOT, run_cli

EXAMPLE = (ROOT / "examples" / "dcb.toml").read_text()
OFFSET_CRACK = "points = [[0.0, 1.05], [2.0, 1.05]]"


def run(tmp_path, crack_y: float, events: int) -> dict:
    assert OFFSET_CRACK in EXAMPLE and "max_events = 8" in EXAMPLE
    scene = EXAMPLE.replace(OFFSET_CRACK, f"points = [[0.0, {crack_y}], [2.0, {crack_y}]]")
    (tmp_path / "dcb.toml").write_text(scene.replace("max_events = 8", f"max_events = {events}"))
    done = run_cli(["dcb.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads((tmp_path / "out" / "summary.json").read_text())


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_an_offset_crack_veers_away_from_the_centre_line(tmp_path, side):
    summary = run(tmp_path, 1.0 + 0.05 * side, 3)
    path = np.array(summary["cracks"][0]["points"])
    assert len(summary["events"]) == 3
    rise = side * (path[:, 1] - 1.0)            # distance from the line, on the offset's side
    assert np.all(np.diff(rise[1:]) > 0)        # ever farther from the line
    assert rise[-1] > 0.05 + 0.025              # 0.031 m beyond the offset after 0.45 m
    kinks = side * np.array([e["angle_deg"] for e in summary["events"]])
    assert np.all(np.diff(kinks) > 0) and kinks[-1] > 10.0   # and turning ever more


def test_with_no_offset_the_path_stays_on_the_line(tmp_path):
    summary = run(tmp_path, 1.0, 2)
    path = np.array(summary["cracks"][0]["points"])
    assert len(summary["events"]) == 2
    assert np.abs(path[:, 1] - 1.0).max() < 1e-9
    assert abs(summary["events"][-1]["K_II"]) < 1e-6 * summary["events"][-1]["K_I"]
