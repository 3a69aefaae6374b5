"""The slope's story on coarsened copies of the examples (h = 0.5 in place of 0.4, growth 1.5 m
= 3 h in place of 1.2, a few large dynamic steps): rain raises the water in steps,
examples/slope.toml grows its crack from a critical level on along a smooth path to the toe,
the column separates with a factor of safety below 1 and the dynamic stage moves it; the dry
slope has no growth event, the 60 degree slope stands and says why. Also: the [water] rain
keys, the resolved scene's [run] record, the crack faces' displacement, the part field and a
non-blank separated frame.
"""

from __future__ import annotations

import json
import re
import shutil
import tomllib
from pathlib import Path

import meshio
import numpy as np
import pytest

from pmm.scene import SceneError, load_scene, parse_scene
from runner import ROOT, run_cli, run_pmm

COARSE = 0.5


def coarsened(name: str, tmp: Path, **replace: str) -> Path:
    """A copy of examples/NAME.toml with h = COARSE (and other literal replacements)."""
    text = (ROOT / "examples" / f"{name}.toml").read_text()
    text = re.sub(r"^size = 0\.4", f"size = {COARSE}", text, flags=re.M)
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp / f"{name}.toml"
    path.write_text(text)
    return path


def run(name: str, tmp: Path, **replace: str) -> tuple[dict, str, Path]:
    scene = coarsened(name, tmp, **replace)
    out = tmp / f"out_{name}"
    res = run_cli([str(scene), "--out", str(out)], cwd=tmp)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads((out / "summary.json").read_text()), res.stdout + res.stderr, out


#: at h = 0.5 the open-close iteration cycles between about 16.5 and 17.1 m of water (the dry
#: upper faces slip back and forth); the coarse copy starts the rain above that. Growth 3 h (the
#: paper's "three times that of an element"; 1.2 m would leave the K ring below 2.5 h), and 0.4 s
#: of motion in 40 ms steps
RAIN = {"start_level = 16.0": "start_level = 16.6", "increments = 8 ": "increments = 6 ",
        "growth_length = 1.2 ": "growth_length = 1.5 ", "time_step = 0.01 ": "time_step = 0.04 "}
#: a few dynamic steps after separation (the examples run 0.4-1 s)
SHORT = {"duration = 1.0 ": "duration = 0.03 "}


@pytest.fixture(scope="module")
def slope(tmp_path_factory):
    return run("slope", tmp_path_factory.mktemp("slope"), **RAIN)


def test_slope_grows_from_a_critical_water_level(slope):
    summary, log, out = slope
    static = summary["static"]
    levels = [float(m) for m in re.findall(r"water level ([0-9.]+) m \(\d+ of 7\)", log)]
    assert levels == pytest.approx([16.6 + 3.4 / 6 * k for k in range(len(levels))], abs=1e-3)
    # the crack stands at the first levels and starts growing at a critical one below the crest
    # (h = 0.4 on two ranks: 17.5 m)
    critical = static["critical_water_level"]
    assert critical is not None and 16.0 < critical < 20.0
    assert f"growth starts at water level {critical:g} m" in log
    assert static["water_level"] == pytest.approx(levels[-1], abs=1e-3)
    first = int(np.argmin(np.abs(np.array(levels) - critical)))
    assert levels[first] == pytest.approx(critical, abs=1e-3)
    assert first >= 1                      # the first level stands
    assert all(e["step"] >= first + 1 for e in summary["events"])
    assert len(summary["events"]) >= 3
    assert static["reason"]
    # every level up to the critical one is a solved step, and so is every event but the last,
    # whose cut geometry is the last static step (written unsolved)
    assert static["steps"] == first + 1 + len(summary["events"])
    assert static["outcome"] == "separated" and static["separated"]


def test_slope_path_is_smooth_and_the_mass_moves_with_a_factor_below_one(slope):
    """The path curves down to the toe without a zigzag: every turn between steps but the
    exit one is towards the face and grows as the tip nears the toe (h = 0.5: +1.3, +4.2 ...
    +12, +26 on the step before the exit, then +70 at the exit; h = 0.4: up to +25, then +61;
    before the tip node, whose K turns the path more sharply to the free surface: +0.2 ... +18,
    then +55). A zigzag turns back (the second bound). The separated column's factor of safety (rigid block,
    water at the critical level, drained at the exit) is below 1 (h = 0.5: 0.54; h = 0.4: see
    examples/slope.toml), and the dynamic
    stage moves the probe on it by more than 0.1 m from the stable start (0.136 m in 0.4 s here;
    0.1 m in the first 0.32 s at h = 0.4)."""
    summary, log, out = slope
    static = summary["static"]
    angles = np.array([e["angle_deg"] for e in summary["events"]])
    turns = np.diff(angles)
    assert np.all(np.abs(turns[:-1]) < 30.0) and np.all(turns[:-1] > -5.0), angles
    assert summary["events"][-1]["reached"] == "boundary or crack"
    assert summary["events"][-1]["to"][0] > 30.0          # out through the face, at the toe
    assert static["safety"]["method"] == "rigid block"
    assert not static["safety"]["interlocked"]
    fs = static["factor_of_safety"]
    assert 0.0 < fs < 1.0
    assert f"factor of safety {fs:.3f} (rigid block)" in static["reason"]
    mass = summary["probes"]["mass"]
    start = next(r for r in mass if r["stage"] == "dynamic")["displacement"]
    end = mass[-1]["displacement"]
    assert mass[-1]["stage"] == "dynamic" and summary["dynamic"]["steps"] >= 5
    assert np.hypot(end[0] - start[0], end[1] - start[1]) > 0.1
    assert end[0] - start[0] > 0.05                      # out of the slope (+x)


def test_unstable_run_hands_the_stable_state_to_the_dynamic_stage(slope):
    """At the critical level the crack does not arrest: every event there is unstable, and the
    dynamic stage starts from the solve before the first of them (the last equilibrium), not
    from the last solve on the vanishing ligament, which has tilted the column much further."""
    summary, log, out = slope
    static, events = summary["static"], summary["events"]
    start = static["dynamic_start"]
    critical = static["critical_water_level"]
    assert start["water_level"] == pytest.approx(critical)
    assert start["events_before"] == 0                    # growth started at this level
    assert start["unstable_events"] == list(range(1, len(events) + 1))
    assert all(e["unstable"] for e in events)
    assert start["static_step"] == events[0]["step"] - 1
    assert f"starts at rest from static step {start['static_step']}" in log
    assert "the growth is unstable" in log
    mass = summary["probes"]["mass"]
    static_u = {r["step"]: np.array(r["displacement"]) for r in mass if r["stage"] == "static"}
    first = np.array(next(r for r in mass if r["stage"] == "dynamic")["displacement"])
    written = sorted(static_u)      # the last record: the cut written unsolved, the stable
    stable, last = static_u[start["static_step"]], static_u[written[-2]]    # state carried
    assert np.abs(first - stable).max() <= 1e-9 * np.abs(stable).max()
    assert np.abs(static_u[written[-1]] - stable).max() <= 1e-9 * np.abs(stable).max()
    assert np.hypot(*(last - stable)) > 10 * np.hypot(*stable)   # the run's tilt is left out


def test_slope_outputs_carry_part_and_face_displacement(slope):
    summary, _, out = slope
    steps = sorted((out / "slope").glob("slope_*.vtu"))
    last = meshio.read(steps[-1])
    assert "part" in last.cell_data
    faces = sorted((out / "slope_cracks").glob("slope_cracks_*.vtu"))
    mesh = meshio.read(faces[-1])
    u = mesh.point_data["displacement"]
    assert np.abs(u).max() > 0          # the faces move with the bodies
    record = tomllib.loads((out / "scene.toml").read_text())["run"]
    assert record["out"] == str(out)
    assert record["penalty"] == pytest.approx(100 * 71.82e6 / COARSE)
    assert record["r0"] == [pytest.approx(0.05 * 4.0)]      # 0.1 x half the initial crack
    assert {"pmm", "petsc", "numpy"} <= set(record)
    assert load_scene(out / "scene.toml") == load_scene(coarsened("slope", out, **RAIN))


def test_dry_slope_has_no_growth_event(tmp_path):
    summary, log, _ = run("slope_dry", tmp_path)
    assert summary["events"] == []
    assert summary["static"]["critical_water_level"] is None
    assert summary["static"]["outcome"] == "stands"
    assert summary["static"]["factor_of_safety"] is None


def test_slope_60_stands_and_says_why(tmp_path):
    summary, log, _ = run("slope_60", tmp_path)
    static = summary["static"]
    assert summary["events"] == []
    assert static["critical_water_level"] is None and static["water_level"] == 20.0
    assert static["outcome"] == "stands"
    # "crack 0 closed: 22 of 22 points in contact, sigma_theta -24.9 kPa against 12.0 at
    # water level 20 m"
    m = re.fullmatch(r"crack 0 (closed|partly open|open): (\d+) of (\d+) points in contact, "
                     r"sigma_theta (-?[0-9.]+) kPa against 12\.0 at water level 20 m",
                     static["reason"])
    assert m, static["reason"]
    assert float(m.group(4)) < 0          # the ground's weight keeps the tip in compression
    assert static["reason"] in log


def test_separation_frame_is_not_blank_and_reports_a_factor_of_safety(tmp_path):
    """The water-only slope cuts through to the face: the separated step carries the last
    solved fields, the summary gives a factor of safety on the crack path and says so."""
    summary, log, out = run("slope_water_only", tmp_path, **SHORT)
    static = summary["static"]
    assert summary["dynamic"]["steps"] >= 3          # the dynamic stage took over
    assert static["separated"] and static["outcome"] == "separated"
    steps = sorted((out / "slope_water_only").glob("slope_water_only_*.vtu"))
    last = meshio.read(steps[-1])
    assert np.abs(last.point_data["displacement"]).max() > 0
    assert np.concatenate(last.cell_data["von_mises"]).max() > 0
    assert len(np.unique(np.concatenate(last.cell_data["part"]))) == 2
    if static["factor_of_safety"] is not None:
        assert static["factor_of_safety"] > 0
        assert "factor of safety" in static["reason"]


@pytest.mark.parametrize("water, key, message", [
    ({"level": 20.0, "start_level": 21.0}, "water.start_level", "must not be above"),
    ({"level": 20.0, "increments": 3}, "water.increments", "needs start_level"),
    ({"level": 20.0, "start_level": 16.0, "increments": 0}, "water.increments", ">= 1"),
])
def test_rain_keys_are_checked(water, key, message):
    doc = tomllib.loads((ROOT / "examples" / "slope.toml").read_text())
    doc["water"] = water
    with pytest.raises(SceneError) as err:
        parse_scene(doc, "s.toml")
    assert err.value.key == key and message in str(err.value)


def test_rain_levels():
    doc = tomllib.loads((ROOT / "examples" / "slope.toml").read_text())
    assert parse_scene(doc).water.levels() == tuple(16.0 + 0.5 * k for k in range(9))
    doc["water"] = {"level": 20.0}
    assert parse_scene(doc).water.levels() == (20.0,)


def test_run_record_is_read_but_checked():
    doc = tomllib.loads((ROOT / "examples" / "slope.toml").read_text())
    plain = parse_scene(doc)
    doc["run"] = {"out": "somewhere", "r0": [0.2], "penalty": 1.0e10, "pmm": "0.1.0"}
    assert parse_scene(doc) == plain                  # a record only: the scene is the same
    doc["run"]["seed"] = 3
    with pytest.raises(SceneError) as err:
        parse_scene(doc, "s.toml")
    assert err.value.key == "run.seed"


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
def test_two_ranks_tell_the_same_story(tmp_path):
    """The rain loop and the reason on two ranks are those of one rank (slope_60, coarse)."""
    scene = coarsened("slope_60", tmp_path)
    r1 = run_cli([str(scene), "--out", str(tmp_path / "n1")], cwd=tmp_path)
    r2 = run_pmm([str(scene), "--out", str(tmp_path / "n2")], cwd=tmp_path, ranks=2)
    assert r1.returncode == 0 and r2.returncode == 0, r2.stderr[-2000:]
    s1, s2 = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("n1", "n2"))
    assert s2["ranks"] == 2
    assert s1["static"] == s2["static"]
    assert tomllib.loads((tmp_path / "n2" / "scene.toml").read_text())["run"]["ranks"] == 2
