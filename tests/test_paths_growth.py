"""Two tips growing in the same step see each other's new segments (pmm.fracture.growth.step_events).

Two edge cracks head on (a 10 x 4 plate, cracks of 1 from both sides at mid-height, top
displaced, steps of 1.5): after two steps the tips are at x = 4 and 6, and the third steps
would overlap on [4.5, 5.5]. Each used to run out to the other's tip (to 6 and to 4), leaving the
cracks doubled over 2 m (two faces on one line, which a scene may not have); now both stop
where they meet, x = 5, and the plate is cut in two there.
"""

from __future__ import annotations

import json

import numpy as np
import shapely

from runner import run_cli

HEAD_ON = """
[scene]
name = "headon"
plane = "stress"
gravity = 0.0
[mesh]
size = 0.25
origin = [5.0, 2.0]
[material]
young = 2.0e11
poisson = 0.3
tensile_strength = 1.0e6
[domain]
boundary = [[0, 0], [10, 0], [10, 4], [0, 4]]
[[cracks]]
points = [[0.0, 2.0], [1.0, 2.0]]
[[cracks]]
points = [[10.0, 2.0], [9.0, 2.0]]
[[supports]]
side = "bottom"
[[supports]]
side = "top"
displacement = [0.0, 1.0e-3]
[fracture]
method = "interaction_integral"
growth_length = 1.5
max_events = 20
[analysis]
dynamic = "off"
"""


def test_head_on_cracks_meet_and_stop_where_they_meet(tmp_path):
    (tmp_path / "headon.toml").write_text(HEAD_ON)
    done = run_cli(["headon.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    left, right = (np.array(c["points"]) for c in summary["cracks"])
    assert np.allclose(left[-1], [5.0, 2.0]) and np.allclose(right[-1], [5.0, 2.0])
    overlap = shapely.LineString(left).intersection(shapely.LineString(right))
    assert overlap.length == 0.0
    last = [e for e in summary["events"] if e["step"] == 3]
    assert len(last) == 2 and all(e["reached"] == "boundary or crack" for e in last)
    assert summary["static"]["separated"] and summary["static"]["held_parts"] == 1


def test_where_two_new_segments_meet():
    """Crossing: at the crossing; along each other (within round-off of one line, as when each
    ran out to the other's tip): the middle of the overlap; a T or apart: nowhere."""
    from pmm.fracture.growth import _meeting_point

    p = np.array
    tol = 1e-9
    assert np.allclose(_meeting_point(p([4, 2.0]), p([6, 2.0]), p([6, 2.0]), p([4, 2 + 1e-13]),
                                      tol), [5.0, 2.0])
    assert np.allclose(_meeting_point(p([4, 2.0]), p([5.5, 2.0]), p([6, 2.0]), p([4.5, 2.0]),
                                      tol), [5.0, 2.0])
    # one run-out ends a hair (beyond tol) short of the other's start: still the middle (it
    # read 5.333, the mean of the three ends found, in a two-rank run)
    assert np.allclose(_meeting_point(p([4, 2.0]), p([6, 2.0]), p([6, 2.0]), p([4 + 1e-7, 2.0]),
                                      tol), [5.0, 2.0], atol=1e-6)
    assert np.allclose(_meeting_point(p([0, 0.0]), p([2, 2.0]), p([0, 2.0]), p([2, 0.0]), tol),
                       [1.0, 1.0])
    assert _meeting_point(p([0, 0.0]), p([1, 1.0]), p([0, 2.0]), p([2, 0.0]), tol) is None
    assert _meeting_point(p([0, 0.0]), p([1, 0.0]), p([0, 1.0]), p([1, 1.0]), tol) is None
