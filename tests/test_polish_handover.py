"""With analysis.dynamic = "on", a static stage stopped by max_events while its tip still grows
hands the dynamic stage the last equilibrium (the first solve at the level, before the events
that did not arrest), carried onto the grown geometry, exactly as at separation, and says so
in static.dynamic_start; the last solve, on the run of events, is not where it starts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli
from test_growth import STRIP

#: the strip of test_growth (its crack runs across in 2 events, the second unstable), stopped
#: after the first event, then 4 ms of motion
ON = (STRIP.replace("FRACTURE", 'method = "interaction_integral"')
      .replace("max_events = 10", "max_events = 1")
      .replace('dynamic = "off"', 'dynamic = "on"')
      .replace("tensile_strength = 1.0e3", "tensile_strength = 1.0e3\ndensity = 2000.0")
      + """[dynamic]
duration = 0.004
time_step = 0.002
[[probes]]
name = "top"
point = [1.0, 4.0]
""")


def test_max_events_hands_over_the_last_equilibrium(tmp_path):
    (tmp_path / "on.toml").write_text(ON)
    res = run_cli(["on.toml", "--out", "out"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    log = res.stdout + res.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    static = s["static"]
    assert static["outcome"] == "max_events" and not static["separated"]
    assert len(s["events"]) == 1 and s["events"][0]["unstable"] is True
    start = static["dynamic_start"]
    assert start["static_step"] == 0 and start["events_before"] == 0
    assert start["unstable_events"] == [1] and start["cause"] == "max_events"
    assert start["reason"].startswith("max_events = 1 reached with tips still growing")
    assert "carried onto the grown geometry" in start["reason"] and start["reason"] in log
    top = s["probes"]["top"]
    static_u = {r["step"]: np.array(r["displacement"]) for r in top if r["stage"] == "static"}
    first = np.array(next(r for r in top if r["stage"] == "dynamic")["displacement"])
    assert sorted(static_u) == [0, 1]
    # the solve after the event (a longer crack) moved the top further: not the start
    assert np.hypot(*(static_u[1] - static_u[0])) > 0.05 * np.hypot(*static_u[0])
    np.testing.assert_allclose(first, static_u[0], rtol=1e-9, atol=1e-15)
    assert s["dynamic"]["time"] == pytest.approx(0.004)
