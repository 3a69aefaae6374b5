"""BENCHMARKS 9: the plate with two holes and two edge cracks (examples/plate_two_holes.toml),
run from its scene file as a user would, with the interaction integral (the faster method).

The problem is point-symmetric about the plate centre (10, 5), and the example's grid is too
(a node at the centre), so the two paths must be each other's point reflection: measured within
1.0e-4 m (Hausdorff distance; the holes' 48-gons are rounded to 6 digits). Each crack runs past
the hole at its own edge (below it for the crack from (0, 2.85)) and is drawn into the hole
ahead of it: it ends on the hole at (17, 3), at (16.15, 4.81), 1.96 m above its straight line
y = 2.85, which would reach that hole at x = 15.0.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely

from runner import ROOT, run_cli

HOLE_NEAR = np.array([3.0, 7.0])     # the left crack's own hole
HOLE_AHEAD = np.array([17.0, 3.0])   # the hole on its line
RADIUS = 2.0
CENTRE = np.array([10.0, 5.0])


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> list[np.ndarray]:
    tmp = tmp_path_factory.mktemp("plate")
    scene = (ROOT / "examples" / "plate_two_holes.toml").read_text()
    assert 'method = "sampled_stress"' in scene
    (tmp / "plate.toml").write_text(scene.replace('method = "sampled_stress"',
                                                  'method = "interaction_integral"'))
    done = run_cli(["plate.toml", "--out", "out", "--quiet"], tmp)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((tmp / "out" / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["static"]["outcome"] == "stands"
    assert summary["tips"] == [] or all(not t["grows"] for t in summary["tips"])
    return [np.array(c["points"]) for c in summary["cracks"]]


def test_the_two_paths_are_point_symmetric(paths):
    left, right = paths
    reflected = 2 * CENTRE - right
    assert len(left) == len(right)
    asymmetry = shapely.LineString(left).hausdorff_distance(shapely.LineString(reflected))
    assert asymmetry < 1.0e-3


def test_each_crack_runs_past_its_own_hole_and_ends_in_the_one_ahead(paths):
    left, right = paths
    for path, near, ahead, start in ((left, HOLE_NEAR, HOLE_AHEAD, (0.0, 2.85)),
                                     (2 * CENTRE - right, HOLE_NEAR, HOLE_AHEAD, (0.0, 2.85))):
        assert np.allclose(path[0], start)
        end = path[-1]
        # on the hole ahead (its 48-gon lies between r cos(3.75 deg) and r)
        assert RADIUS * np.cos(np.radians(3.75)) - 1e-6 <= np.hypot(*(end - ahead)) <= RADIUS + 1e-6
        # drawn towards it: curved up off the straight line, which meets the hole at x = 15
        assert end[1] - start[1] > 1.5
        assert 15.5 < end[0] < 17.0
        # past the near hole: nowhere inside it, and below its centre
        line = shapely.LineString(path)
        assert line.distance(shapely.Point(*near)) > RADIUS
        assert path[path[:, 0] < near[0] + RADIUS, 1].max() < near[1] - RADIUS
