"""Checkpoint and restart of the dynamic stage (pmm.checkpoint), through the command line.

A run is stopped halfway, either by a step limit (the same scene with half the duration: the
lost job) or by SIGKILL after a checkpoint, and continued with ``--restart``: it ends with the
probe histories of the uninterrupted run, bit for bit on one rank (the same operator, factors
and contact state), to round-off on two; the series and summary are continued, not repeated.
Bad restarts are exit 2 with one line, on one rank and on two.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import ROOT, run_pmm

needs_mpirun = pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")


def incline(duration: float, checkpoint_every: int = 4) -> str:
    """The block sliding down the incline (contact found again at every step), 20 ms steps."""
    return B.incline_scene(10.0, duration=duration, dt=0.02, every=5).replace(
        "every = 5", f"every = 5\ncheckpoint_every = {checkpoint_every}")


def strip(duration: float) -> str:
    """A 2 x 4 m strip pulled at its top with an edge crack at mid-height: in the static stage
    the crack grows across it (2 events) and cuts it apart; the dynamic stage runs on the re-cut
    geometry, with contact and turning pieces."""
    return f"""
[scene]
name = "strip"
gravity = 0.0
[mesh]
size = 0.2
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 1.0e3
density = 2000.0
[domain]
boundary = [[0, 0], [2, 0], [2, 4], [0, 4]]
[[cracks]]
points = [[0.0, 2.03], [0.5, 2.03]]
[[supports]]
side = "bottom"
fix = "xy"
[[loads]]
side = "top"
traction = [0.0, 1.0e5]
[fracture]
method = "interaction_integral"
growth_length = 0.8
max_events = 10
[dynamic]
duration = {duration}
time_step = 0.004
[output]
every = 2
checkpoint_every = 2
[[probes]]
name = "top"
point = [1.0, 4.0]
[[probes]]
name = "bottom"
point = [1.0, 0.5]
"""


def column(duration: float) -> str:
    return B.column_scene(duration, 0.01, 10).replace("every = 10",
                                                     "every = 10\ncheckpoint_every = 10")


def pmm(tmp_path: Path, text: str, args: list[str], name: str = "scene", ranks: int = 1):
    (tmp_path / f"{name}.toml").write_text(text)
    return run_pmm([f"{name}.toml", "--quiet", *args], tmp_path, ranks)


def ok(res) -> None:
    assert res.returncode == 0, res.stdout + res.stderr


def csv(directory: Path) -> np.ndarray:
    return np.loadtxt(directory / "probes.csv", delimiter=",", skiprows=1, ndmin=2)


def summary(directory: Path) -> dict:
    return json.loads((directory / "summary.json").read_text())


@pytest.fixture(scope="module")
def incline_runs(tmp_path_factory):
    """The uninterrupted incline run (20 steps) and the lost job: the same scene stopped
    after 10 steps (checkpoints at 4 and 8, its steps 9 and 10 written after the last one)."""
    root = tmp_path_factory.mktemp("incline")
    ok(pmm(root, incline(0.4), ["--out", "full"], "full"))
    ok(pmm(root, incline(0.2), ["--out", "run"], "half"))
    return root


def lost_job(incline_runs: Path, tmp_path: Path) -> None:
    """A copy of the lost job's directory and the scenes in tmp_path."""
    shutil.copytree(incline_runs / "run", tmp_path / "run")
    (tmp_path / "full.toml").write_text(incline(0.4))


def test_restart_after_a_step_limit_gives_the_same_histories(incline_runs, tmp_path):
    """The restart continues from step 8, replaces the lost job's steps 9 and 10, and ends
    with the uninterrupted run's probe histories, energies, contact counts and series, bit for
    bit."""
    lost_job(incline_runs, tmp_path)
    run, full = tmp_path / "run", incline_runs / "full"
    assert sorted(os.listdir(run / "checkpoints")) == ["step_000004", "step_000008"]
    assert csv(run).shape[0] == 11
    ok(run_pmm(["full.toml", "--quiet", "--restart", "run"], tmp_path))
    a, b = csv(full), csv(run)
    assert a.shape == b.shape == (21, 11)
    assert np.array_equal(a, b)                              # measured: equal
    s, r = summary(full), summary(run)
    assert r["status"] == "completed"
    assert r["restarts"] == [{"step": 8, "time": pytest.approx(0.16), "checkpoint": "step_000008",
                              "ranks_before": 1, "ranks": 1}]
    assert r["probes"] == s["probes"] and r["dynamic"]["energy"] == s["dynamic"]["energy"]
    assert r["contact"] == s["contact"] and r["dynamic"]["steps"] == 20
    assert abs(B.incline_slide(b)[-1]) > 0.1                 # it slid
    for name in ("incline.pvd", "incline_cracks.pvd"):
        assert (run / name).read_text() == (full / name).read_text()
    assert sorted(os.listdir(run / "incline")) == sorted(os.listdir(full / "incline"))
    # the newest two up to the last step are kept
    assert sorted(os.listdir(run / "checkpoints")) == ["step_000012", "step_000016"]


@needs_mpirun
def test_restart_after_growth_and_separation_on_two_ranks(tmp_path):
    """The strip: static growth events cut it apart, the dynamic stage starts on the re-cut
    geometry. A checkpoint of one rank continued on two (the grid re-cut as the static stage
    cut it, the vectors read in the covers' global numbering) ends with one rank's probe
    histories to round-off (measured 5e-13 of each column's largest value)."""
    ok(pmm(tmp_path, strip(0.04), ["--out", "full"], "full"))
    ok(pmm(tmp_path, strip(0.02), ["--out", "run"], "half"))
    ok(pmm(tmp_path, strip(0.04), ["--restart", "run"], "full", ranks=2))
    a, b = csv(tmp_path / "full"), csv(tmp_path / "run")
    assert a.shape == b.shape and len(a) == 11
    scale = np.abs(a).max(axis=0)
    assert np.all(np.abs(b - a) <= 1e-9 * scale)
    r = summary(tmp_path / "run")
    assert r["static"]["separated"] is True and r["static"]["events"] == 2
    assert r["ranks"] == 2
    assert r["restarts"][0]["step"] == 4 and r["restarts"][0]["ranks_before"] == 1
    steps = (tmp_path / "run" / "strip.pvd").read_text()
    full = (tmp_path / "full" / "strip.pvd").read_text()
    assert steps.count("<DataSet") == full.count("<DataSet")
    assert "strip_000005.vtu" in steps and "strip_000006.pvtu" in steps


def test_restart_after_the_job_is_killed(tmp_path):
    """The column, killed (SIGKILL, no chance to tidy up) once its first checkpoint exists:
    the restart from the newest whole checkpoint ends with the uninterrupted histories."""
    ok(pmm(tmp_path, column(1.0), ["--out", "full"], "scene"))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    job = subprocess.Popen([sys.executable, "-m", "pmm", "scene.toml", "--quiet", "--out", "run"],
                           cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    first = tmp_path / "run" / "checkpoints" / "step_000010"
    deadline = time.monotonic() + 60
    while not first.exists() and job.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    job.send_signal(signal.SIGKILL)
    assert job.wait() == -signal.SIGKILL, "the run ended before it could be killed"
    assert summary(tmp_path / "run")["status"] == "running"
    # the run's own resolved scene will do
    ok(run_pmm(["run/scene.toml", "--quiet", "--restart", "run"], tmp_path))
    a, b = csv(tmp_path / "full"), csv(tmp_path / "run")
    assert a.shape == b.shape == (101, 6)
    assert np.array_equal(a, b)
    assert summary(tmp_path / "run")["restarts"][0]["step"] >= 10


def one_line_error(res, *parts: str) -> None:
    assert res.returncode == 2, res.stdout + res.stderr
    lines = [x for x in res.stderr.splitlines() if x.startswith("pmm: error")]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    for part in parts:
        assert part in lines[0], lines[0]


def test_damaged_and_half_written_checkpoints_are_not_used(incline_runs, tmp_path):
    """The newest whole checkpoint wins: a half-written one (its temporary directory) is not
    seen, a damaged one is passed over for the one before it, with a warning; with none whole
    left, the restart is refused naming why."""
    from pmm.checkpoint import CheckpointError, find

    lost_job(incline_runs, tmp_path)
    root = tmp_path / "run" / "checkpoints"
    (root / ".step_000012.tmp").mkdir()
    assert find(tmp_path / "run").path.name == "step_000008"
    vectors = root / "step_000008" / "vectors.dat"
    data = bytearray(vectors.read_bytes())
    data[len(data) // 2] ^= 0xFF
    vectors.write_bytes(bytes(data))
    found = find(tmp_path / "run")
    assert found.path.name == "step_000004"
    assert found.skipped == ["step_000008: vectors.dat is damaged (its SHA-256 is not the one "
                             "recorded)"]
    (root / "step_000004" / "state.json").write_text("{")
    with pytest.raises(CheckpointError, match="no whole checkpoint in .*: step_000008: "
                                              "vectors.dat is damaged"):
        find(tmp_path / "run")
    (tmp_path / "empty").mkdir()
    with pytest.raises(CheckpointError, match="no checkpoint in .*empty"):
        find(tmp_path / "empty")
    shutil.rmtree(root / "step_000008")
    with pytest.raises(CheckpointError, match="step_000004: state.json cannot be read"):
        find(tmp_path / "run")


def test_restart_from_a_damaged_newest_checkpoint(incline_runs, tmp_path):
    """The command line: the restart passes over the damaged step 8, continues from step 4,
    says so in the summary's warnings, and still ends with the uninterrupted histories."""
    lost_job(incline_runs, tmp_path)
    (tmp_path / "run" / "checkpoints" / "step_000008" / "vectors.dat").write_bytes(b"")
    ok(run_pmm(["full.toml", "--quiet", "--restart", "run"], tmp_path))
    r = summary(tmp_path / "run")
    assert r["restarts"][0]["step"] == 4
    assert any("step_000008: vectors.dat is damaged" in w for w in r["warnings"])
    assert np.array_equal(csv(tmp_path / "run"), csv(incline_runs / "full"))


def test_a_different_scene_is_refused(incline_runs, tmp_path):
    """Only [output], [solver] and dynamic.duration may change; the message names the first
    key that differs, both values and the checkpoint."""
    from pmm.checkpoint import check_scene, find
    from pmm.scene import SceneError, parse_scene
    import tomllib

    found = find(incline_runs / "run")

    def scene(text):
        return parse_scene(tomllib.loads(text), "s.toml")

    check_scene(scene(incline(0.8, checkpoint_every=3).replace("every = 5", "every = 2")), found)
    for old, new, key in (("size = 0.3", "size = 0.25", "mesh.size"),
                          ("friction_angle = 10.0", "friction_angle = 12.0",
                           "joints.friction_angle"),
                          ("time_step = 0.02", "time_step = 0.01", "dynamic.time_step"),
                          ('name = "base"', 'name = "bed"', "bodies[0].name")):
        with pytest.raises(SceneError) as err:
            check_scene(scene(incline(0.4).replace(old, new)), found)
        assert err.value.key == key
        assert "differs from the run being restarted" in str(err.value)
    with pytest.raises(SceneError, match="dynamic.duration: 0.1 s ends before the checkpoint"):
        check_scene(scene(incline(0.1)), found)


def test_bad_restarts_on_the_command_line(incline_runs, tmp_path):
    lost_job(incline_runs, tmp_path)
    (tmp_path / "other.toml").write_text(incline(0.4).replace("size = 0.3", "size = 0.25"))
    one_line_error(run_pmm(["other.toml", "--restart", "run"], tmp_path),
                   "other.toml: mesh.size: differs from the run being restarted", "0.25 here")
    one_line_error(run_pmm(["full.toml", "--restart", "run", "--out", "x"], tmp_path), "--out")


@needs_mpirun
def test_bad_restarts_on_two_ranks_end_every_rank_with_2(incline_runs, tmp_path):
    lost_job(incline_runs, tmp_path)
    (tmp_path / "other.toml").write_text(incline(0.4).replace("friction_angle = 10.0",
                                                              "friction_angle = 12.0"))
    one_line_error(run_pmm(["other.toml", "--restart", "run"], tmp_path, ranks=2),
                   "joints.friction_angle: differs from the run being restarted")


def test_checkpoints_of_a_static_scene_are_refused():
    from pmm.scene import SceneError, parse_scene
    import tomllib

    text = B.column_scene(0.1, 0.01, 1).replace('dynamic = "on"', 'dynamic = "off"').replace(
        "static = false", "static = true").replace("every = 1", "every = 1\ncheckpoint_every = 5")
    with pytest.raises(SceneError, match="output.checkpoint_every: checkpoints are written in "
                                         "the dynamic stage only"):
        parse_scene(tomllib.loads(text), "s.toml")
    assert parse_scene(tomllib.loads(text.replace("checkpoint_every = 5", "checkpoint_every = 0")),
                       "s.toml").output.checkpoint_every == 0
