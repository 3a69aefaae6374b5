"""The small-strain check measures the body, not its corners' elastic singularities, and says
what it finds once per stage: the toe of the slope (a re-entrant corner) alone is beyond 1e-2
in the corner piece and is left out; a body strained beyond it at every step gets one warning
naming the count, the first step and the largest value with its place and step."""

from __future__ import annotations

import json
import re

import numpy as np

from pmm.problem import CrackData, MaterialData, Problem, body_polygon
from pmm.small_strain import singular_points
from runner import run_cli

SLOPE = [[0, 0], [60, 0], [60, 5], [31.31, 5], [30, 20], [0, 20]]

#: the slope of examples/slope.toml without its crack, at h = 0.8 and a softer ground (E / 1.5):
#: the piece at the toe has a strain of 0.0162, every piece beyond 2 h of it at most 0.0071
TOE = f"""
[scene]
name = "toe"
[mesh]
size = 0.8
[material]
young = 47.88e6
poisson = 0.3
unit_weight = 23.6e3
[domain]
boundary = {SLOPE}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
dynamic = "off"
"""

#: a soft box under its weight with water rising in a crack: 4 steps, each beyond small strain
SOFT = """
[scene]
name = "soft"
[mesh]
size = 0.5
[material]
young = 1.6e6
poisson = 0.3
unit_weight = 2e4
[domain]
boundary = [[0, 0], [6, 0], [6, 4], [0, 4]]
[[cracks]]
points = [[3.0, 4.0], [3.0, 2.5]]
[water]
level = 4.0
start_level = 3.0
increments = 3
[[supports]]
side = "bottom"
[analysis]
dynamic = "off"
"""


def run(tmp_path, text: str, name: str):
    (tmp_path / f"{name}.toml").write_text(text)
    res = run_cli([f"{name}.toml", "--out", "out"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads((tmp_path / "out" / "summary.json").read_text()), res.stdout + res.stderr


def test_singular_points_are_the_reentrant_corners_and_the_tips():
    hole = [[10, 10], [12, 10], [12, 12], [10, 12]]      # a hole: each corner re-entrant
    problem = Problem(h=0.5, bodies=[body_polygon(SLOPE, [hole])], body_material=np.array([0]),
                      materials=[MaterialData(1e7, 0.3, 2e4)],
                      cracks=[CrackData(np.array([[27.0, 20.0], [27.0, 16.0]])),
                              CrackData(np.array([[40.0, 2.0], [45.0, 3.0]]))])
    pts = {tuple(np.round(p, 6)) for p in singular_points(problem)}
    # the toe, the hole's four corners, the first crack's tip (its mouth is on the boundary),
    # both ends of the crack inside; not the convex corners (0, 0), (30, 20), ...
    assert pts == {(31.31, 5.0), (10, 10), (12, 10), (12, 12), (10, 12), (27.0, 16.0),
                   (40.0, 2.0), (45.0, 3.0)}


def test_the_toe_corner_alone_is_no_large_strain(tmp_path):
    summary, log = run(tmp_path, TOE, "toe")
    assert not [w for w in summary["warnings"] if "small-strain" in w], summary["warnings"]
    said = re.search(r"strain ([0-9.]+) at \(([0-9.]+), ([0-9.]+)\).*left out of the "
                     r"small-strain check", log)
    assert said, log[-3000:]
    value, x, y = map(float, said.groups())
    assert value > 0.01 and np.hypot(x - 31.31, y - 5.0) < 1.6      # the toe's piece


def test_a_body_beyond_small_strain_at_every_step_is_warned_once(tmp_path):
    summary, log = run(tmp_path, SOFT, "soft")
    notes = [w for w in summary["warnings"] if "small-strain" in w]
    assert len(notes) == 1, notes
    note = notes[0]
    assert note.startswith("static stage: ") and "in 4 of 4 step(s), from step 0 on" in note
    strain = re.search(r"largest strain ([0-9.e-]+) at \(.*?\) in body 'domain' \(step (\d)\)",
                       note)
    assert strain and float(strain.group(1)) > 0.01 and 0 <= int(strain.group(2)) <= 3
    # the log warns at the first step, not at every one
    assert len(re.findall(r"static step \d: largest strain", log)) == 1
