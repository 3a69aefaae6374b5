"""Hostile use of the command line, beyond tests/test_refuse.py: interrupted runs, two runs
into one output directory, growth and sampling lengths the geometry cannot resolve."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from runner import BOX_SCENE, run_cli, run_pmm, start_pmm  # noqa: E402

BASE = BOX_SCENE.replace("unit_weight = 2.0e4\n", "unit_weight = 2.0e4\ntensile_strength = 1.0\n")
# a crack that grows for many events on a fine mesh: a run that lasts long enough to interrupt
# (by the interaction integral: on steps of 0.07 h the K ring is 0.06 h and K_I 7 times low,
# 4.6e4 for 3.2e5, and the sampled stress at r0 = 0.1 m then falls below zero after one event)
LONG = BASE.replace("size = 1.0", "size = 0.15") + """
[[cracks]]
points = [[5, 5], [5, 3]]
pressure = 1e5
[fracture]
method = "interaction_integral"
growth_length = 0.01
"""


def _status(out: Path) -> str | None:
    try:
        return json.loads((out / "summary.json").read_text())["status"]
    except (OSError, ValueError, KeyError):
        return None


@pytest.mark.parametrize("ranks,sig", [(1, signal.SIGINT), (2, signal.SIGTERM)])
def test_interrupted_run_says_so_in_the_summary(tmp_path, ranks, sig):
    """Ctrl-C or a scheduler's SIGTERM (on 2 ranks: to every rank) mid-run: exit 1, summary.json
    "failed" with "interrupted", not a summary left "running"; every rank ends."""
    (tmp_path / "long.toml").write_text(LONG)
    out = tmp_path / "out"
    proc = start_pmm(["long.toml", "--out", str(out)], tmp_path, ranks)
    deadline = time.monotonic() + 60
    while _status(out) != "running" and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    if ranks == 1:
        proc.send_signal(sig)
    else:       # as a batch system does; mpirun's own SIGKILL follows its SIGTERM within 1 s
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                  text=True).stdout.split()
        assert len(children) == ranks, children
        for pid in children:
            os.kill(int(pid), sig)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    assert "interrupted" in err
    summary = json.loads((out / "summary.json").read_text())
    # on a loaded machine a rank may still be inside a long C call when the other's grace
    # (pmm.agree.FAILURE_GRACE) ends: that one records "interrupted (on rank R alone)"
    assert summary["status"] == "failed" and summary["error"].startswith("interrupted")


def test_second_run_into_a_busy_out_is_refused(tmp_path, ranks=2):
    """A second run into the --out of a run still going is exit 2 naming --out, and leaves the
    first run's summary and steps alone."""
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "box.toml").write_text(BASE)
    out = tmp_path / "out"
    first = start_pmm(["long.toml", "--out", str(out)], tmp_path, 1)
    deadline = time.monotonic() + 60
    while _status(out) != "running" and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    try:
        second = run_pmm(["box.toml", "--out", str(out)], tmp_path, ranks=ranks, timeout=60)
        assert second.returncode == 2, second.stderr
        assert "--out" in second.stderr and "in use by another pmm run" in second.stderr
        assert "Traceback" not in second.stderr
        assert _status(out) == "running"
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=20)


CRACK = "[[cracks]]\npoints = {points}\n"
# (id, scene text, exit status, words the one-line message must hold)
REFUSED = [
    ("growth_length below what the mesh resolves",
     BASE + CRACK.format(points="[[5, 5], [5, 3]]") + "[fracture]\ngrowth_length = 1e-9\n",
     2, ["fracture.growth_length", "1e-09 m", "mesh.size"]),
    ("the same crack twice",
     BASE + CRACK.format(points="[[5, 4], [5, 2]]") + CRACK.format(points="[[5, 4], [5, 2]]"),
     2, ["cracks[1].points", "runs along cracks[0]", "2 m"]),
    ("cracks overlapping in part, with different pressures",
     BASE + CRACK.format(points="[[5, 4], [5, 2]]") + "pressure = 1e4\n"
     + CRACK.format(points="[[5, 3], [5, 1]]"),
     2, ["cracks[1].points", "runs along cracks[0]", "1 m"]),
    ("a crack folding back on itself", BASE + CRACK.format(points="[[5, 4], [5, 2], [5, 3]]"),
     2, ["cracks[0].points", "back along itself", "1 m"]),
    # sigma_theta was taken beyond the body: -245 kPa (sampled) and the run said completed
    ("r0 beyond the body", BASE + CRACK.format(points="[[5, 5], [5, 3]]") + "[fracture]\nr0 = 7.1\n",
     2, ["fracture.r0", "7.1 m", "body 'domain'", "cracks[0]", "7.071 m"]),
]


@pytest.mark.parametrize("case,text,status,words", REFUSED, ids=[c[0] for c in REFUSED])
def test_refused_naming_the_key(tmp_path, case, text, status, words):
    (tmp_path / "scene.toml").write_text(text)
    r = run_cli(["scene.toml", "--quiet", "--out", str(tmp_path / "out")], tmp_path, timeout=60)
    err = r.stderr.strip()
    assert r.returncode == status, err
    assert "Traceback" not in r.stderr + r.stdout
    assert len(err.splitlines()) == 1, err
    assert err.startswith("pmm: error: scene.toml: ")
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "out" / "summary.json").exists()


def test_r0_within_the_body_is_accepted(tmp_path):
    """Just inside the farthest boundary point (7.071 m from the crack's mouth) r0 is taken."""
    (tmp_path / "scene.toml").write_text(BASE + CRACK.format(points="[[5, 5], [5, 3]]")
                                         + "[fracture]\nr0 = 7.0\nmax_events = 0\n")
    r = run_cli(["scene.toml", "--quiet", "--check"], tmp_path)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("points", ["[[3, 2.5], [7, 2.5]]\n[[cracks]]\npoints = [[5, 1], [5, 4]]",
                                    "[[3, 2.5], [7, 2.5]]\n[[cracks]]\npoints = [[5, 5], [5, 2.5]]"],
                         ids=["crossing", "meeting"])
def test_cracks_that_cross_or_meet_are_accepted(tmp_path, points):
    (tmp_path / "scene.toml").write_text(BASE + CRACK.format(points=points))
    r = run_cli(["scene.toml", "--quiet", "--out", str(tmp_path / "out")], tmp_path, timeout=60)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("content,args,words", [
    (None, ["-options_file", "missing.txt"], ["-options_file", "cannot read missing.txt"]),
    (None, ["-options_file"], ["-options_file", "needs a file name"]),
    ("ksp_type cg\n", ["-options_file", "opts.txt"], ["-options_file", "line 1", "'ksp_type'"]),
    ("-ksp_type cg -pc_type jacobi\n", ["-options_file", "opts.txt"], ["line 1", "per line"]),
    ("-ksp_type nonexistent\n", ["-options_file", "opts.txt"], ["-ksp_type", "nonexistent"]),
], ids=["missing", "no name", "no dash", "two on a line", "bad type in the file"])
def test_bad_options_file_exits_2_without_a_traceback(tmp_path, content, args, words):
    """PETSc reads -options_file while it starts: a file it cannot read stopped pmm with a
    PETSc error stack and a Python traceback."""
    (tmp_path / "box.toml").write_text(BASE)
    if content is not None:
        (tmp_path / "opts.txt").write_text(content)
    r = run_pmm(["box.toml", "--quiet", "--out", "out", *args], tmp_path, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "PETSC ERROR" not in r.stderr
    for w in words:
        assert w in r.stderr, (w, r.stderr)


def test_options_file_is_used(tmp_path):
    (tmp_path / "box.toml").write_text(BASE)
    (tmp_path / "opts.txt").write_text("# the solver\n-ksp_type cg\n-pc_type jacobi\n-bogus 1\n")
    r = run_pmm(["box.toml", "--out", "out", "-options_file", "opts.txt"], tmp_path, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "-ksp_type cg" in r.stdout + r.stderr
    assert "-bogus" in " ".join(json.loads((tmp_path / "out" / "summary.json").read_text())["warnings"])


@pytest.mark.parametrize("text,args,words", [
    (BASE, ["-pc_type", "lu", "-pc_factor_mat_solver_type", "petsc"],
     ["-pc_factor_mat_solver_type", "'petsc'", "2 ranks", "mumps"]),
    (BASE, ["-pc_type", "ilu"], ["-pc_type", "'ilu'", "2 ranks", "bjacobi"]),
    (BASE + '[solver]\npc_type = "icc"\nksp_type = "cg"\n', [], ["solver.pc_type", "'icc'"]),
], ids=["petsc lu", "ilu", "icc in [solver]"])
def test_serial_factorization_on_two_ranks_is_refused(tmp_path, text, args, words):
    """PETSc's own factorizations cannot take a distributed matrix: on 2 ranks this was an
    exit 1 with PETSc's error stack in summary.json, after the geometry was built."""
    (tmp_path / "box.toml").write_text(text)
    r = run_pmm(["box.toml", "--quiet", "--out", "out", *args], tmp_path, ranks=2, timeout=60)
    assert r.returncode == 2, r.stderr
    line = next(ln for ln in r.stderr.splitlines() if ln.startswith("pmm: error"))
    for w in words:
        assert w in line, (w, line)
    assert not (tmp_path / "out" / "summary.json").exists()


def test_cholesky_with_slipping_points_names_the_solver_not_a_mechanism(tmp_path):
    """Slipping points make the system unsymmetric: a Cholesky solve of it fails, and every rigid
    motion is held, so the cause is the solver, not "no static equilibrium"."""
    text = BASE + CRACK.format(points="[[2, 5], [8, 1]]") + \
        '[joints]\nfriction_angle = 10\n[[loads]]\nside = "top"\ntraction = [1e5, -1e5]\n'
    (tmp_path / "box.toml").write_text(text)
    r = run_cli(["box.toml", "--quiet", "--out", "out", "-pc_type", "cholesky"], tmp_path,
                timeout=60)
    assert r.returncode == 1, r.stderr
    error = json.loads((tmp_path / "out" / "summary.json").read_text())["error"]
    assert "no static equilibrium" not in error
    assert "unsymmetric" in error and "-pc_type cholesky" in error and "-pc_type lu" in error
    assert run_cli(["box.toml", "--quiet", "--out", "out"], tmp_path, timeout=60).returncode == 0


FLOATING = """
[scene]
name = "mixed"
gravity = 0
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.3
[[bodies]]
name = "held"
boundary = [[0, 0], [4, 0], [4, 2], [0, 2]]
[[bodies]]
name = "floating"
boundary = [[6, 0], [8, 0], [8, 2], [6, 2]]
[[supports]]
body = "held"
"""


@pytest.mark.parametrize("loads,motion", [
    ('[[loads]]\nbody = "floating"\ntraction = [100, 0]\n',
     "body 'floating' is free to move in x (pushed towards +x)"),
    ('[[loads]]\nsegment = [[6, 2], [8, 2]]\ntraction = [100, 0]\n'
     '[[loads]]\nsegment = [[6, 0], [8, 0]]\ntraction = [-100, 0]\n',
     "body 'floating' rotates clockwise about (7, 1)"),
], ids=["force through the centre", "couple"])
def test_driven_motion_is_the_one_the_load_starts(tmp_path, loads, motion):
    """A free body beside a held one: a force through its centre moves it (it was named a
    rotation about a point 11 m away, from the covers' centre), a couple turns it about its
    centre of area."""
    (tmp_path / "mixed.toml").write_text(FLOATING + loads)
    r = run_cli(["mixed.toml", "--quiet", "--out", "out"], tmp_path, timeout=60)
    assert r.returncode == 1, r.stderr
    error = json.loads((tmp_path / "out" / "summary.json").read_text())["error"]
    assert error.startswith("no static equilibrium: " + motion), error


@pytest.mark.parametrize("file", ["scene.toml", "summary.json"])
def test_run_never_overwrites_its_own_scene_file(tmp_path, file):
    """--out the scene's own directory, the scene named like an output: the resolved scene (or
    the summary) replaced the user's file, comments and all."""
    text = BASE + "# the user's notes\n"
    (tmp_path / file).write_text(text)
    r = run_cli([file, "--quiet", "--out", "."], tmp_path, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "--out" in r.stderr and "is the scene file itself" in r.stderr
    assert (tmp_path / file).read_text() == text
