"""The command line under attack: what a user gets for bad input, on one rank and on two."""

from __future__ import annotations

import pytest

from tests.runner import BOX_SCENE, run_cli, run_pmm


def _pmm_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith(("pmm", "usage:"))]


@pytest.mark.parametrize("args, words, status", [
    ([], "no scene file given", 2),
    (["--bogus", "box.toml"], "unknown argument '--bogus'", 2),
    (["box.toml", "-options_file", "missing.opts"], "-options_file: cannot read", 2),
    (["--version"], "pmm ", 0),
])
def test_what_is_printed_before_mpi_starts_is_printed_once_on_two_ranks(tmp_path, args, words,
                                                                          status):
    (tmp_path / "box.toml").write_text(BOX_SCENE)
    r = run_pmm(args, tmp_path, ranks=2, timeout=120)
    assert r.returncode == status
    printed = _pmm_lines(r.stdout + r.stderr)
    assert sum(words in line for line in printed) == 1, printed
    assert "Traceback" not in r.stderr


def test_usage_error_on_one_rank_is_one_error_line_and_the_usage(tmp_path):
    r = run_cli(["--bogus", "box.toml"], tmp_path)
    assert r.returncode == 2
    lines = _pmm_lines(r.stderr)
    assert lines[0] == "pmm: error: unknown argument '--bogus'"
    assert len(lines) == 2 and lines[1].startswith("usage: python -m pmm SCENE.toml")


@pytest.mark.parametrize("size", ["1.0e5", "1.0e8"])
def test_mesh_far_larger_than_the_bodies_is_refused(tmp_path, size):
    """A 10 x 5 box at h = 1e5 m (a mistake of units): refused naming mesh.size, instead of a
    run where round-off decides what the supports hold (h = 1e8: 'supports[0].side selects no
    piece'; a confined column at 1e6 x its extent: 'free to rotate')."""
    (tmp_path / "box.toml").write_text(BOX_SCENE.replace("size = 1.0", f"size = {size}"))
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 2
    assert "box.toml: mesh.size: " in r.stderr and "extent of the bodies" in r.stderr
    assert not (tmp_path / "out").exists()


def test_mesh_larger_than_the_bodies_still_runs(tmp_path):
    """Up to 1000 extents the scene runs (a body within one triangle is solved exactly)."""
    (tmp_path / "box.toml").write_text(BOX_SCENE.replace("size = 1.0", "size = 1.0e4"))
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr


def test_an_open_crack_runs_without_numpy_warnings(tmp_path):
    """Every contact point open and no joint strength: the law's scale is its tiny floor; the
    judgement of the state printed 'RuntimeWarning: overflow encountered in scalar divide' in
    an ordinary run (a crack from the surface, or water below the body)."""
    import warnings

    (tmp_path / "box.toml").write_text(BOX_SCENE + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], \
        [str(w.message) for w in caught]


def test_a_scene_name_too_long_for_a_file_name_is_refused(tmp_path):
    """A 300-character name failed the run (exit 1, 'File name too long') after the solve; a
    name makes NAME_cracks_NNNNNN_rRRRR.vtu, so at most 200 characters are accepted."""
    (tmp_path / "box.toml").write_text(BOX_SCENE.replace('name = "box"', f'name = "{"a" * 201}"'))
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 2
    assert "box.toml: scene.name: 201 characters is longer than 200" in r.stderr


def test_a_boundary_of_many_vertices_is_cut_in_seconds(tmp_path):
    """A circle of 20000 vertices with a support on the whole body: clipping the pieces' edges
    to the selected segments was a loop over the segments, each over every edge (over 300 s for
    --check; 0.14 s at 2000 vertices now, 6.9 s before). The edges found are those of the body's
    whole boundary: the support's length is the polygon's perimeter."""
    import numpy as np

    from pmm.analysis import build
    from pmm.scene import load_scene

    t = np.linspace(0.0, 2 * np.pi, 20000, endpoint=False)
    ring = ", ".join(f"[{10 + 5 * np.cos(a):.9f}, {10 + 5 * np.sin(a):.9f}]" for a in t)
    text = BOX_SCENE.replace("[[0, 0], [10, 0], [10, 5], [0, 5]]", f"[{ring}]").replace(
        'side = "bottom"', 'body = "domain"').replace("size = 1.0", "size = 0.5")
    (tmp_path / "circle.toml").write_text(text)
    scene = load_scene(tmp_path / "circle.toml")
    _, disc, _ = build(scene)
    perimeter = 20000 * 2 * 5 * np.sin(np.pi / 20000)
    assert disc.supports[0].length.sum() == pytest.approx(perimeter, rel=1e-9)


DYNAMIC_BOX = BOX_SCENE + '[analysis]\ndynamic = "on"\n[dynamic]\nduration = 0.05\ntime_step = 0.01\n'


@pytest.mark.parametrize("extra, key, words", [
    ("beta = 1.0e-6\n", "dynamic.beta", "below gamma / 2"),
    ("gamma = 0.4\nbeta = 0.25\n", "dynamic.gamma", "below 1/2"),
], ids=["conditionally stable beta", "gamma below 1/2"])
def test_newmark_parameters_that_let_the_energy_grow_are_refused(tmp_path, extra, key, words):
    """beta = 1e-6 (gamma = 1/2) at dt = 0.01 s on the box: the run completed with its total
    energy grown from -6.7e3 to 1.5e7 J/m (kinetic 1.2e7), no warning."""
    (tmp_path / "box.toml").write_text(DYNAMIC_BOX + extra)
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 2, r.stderr
    assert f"box.toml: {key}: " in r.stderr and words in r.stderr


@pytest.mark.parametrize("text, key", [
    (DYNAMIC_BOX.replace("time_step = 0.01", "time_step = 1.0e-12"), "dynamic.time_step"),
    (DYNAMIC_BOX.replace("duration = 0.05", "duration = 1.0e99"), "dynamic.time_step"),
    (BOX_SCENE + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[water]\nlevel = 5\nstart_level = 4\n"
     "increments = 100000000000\n", "water.increments"),
], ids=["1e12 steps", "duration 1e99", "1e11 water increments"])
def test_runs_that_would_never_end_are_refused(tmp_path, text, key):
    """These ran until killed (1e12 dynamic steps; 1e11 water levels, a tuple of them made
    before the first solve)."""
    (tmp_path / "box.toml").write_text(text)
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 2, r.stderr
    assert f"box.toml: {key}: " in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_a_pager_closed_on_the_log_does_not_end_the_run(tmp_path):
    """'python -m pmm box.toml | head -1': PETSc caught the SIGPIPE of the next log line and
    aborted (exit 59, a PETSc error stack, summary.json left "running"); now the log goes to
    /dev/null from then on and the run completes."""
    import json
    import os
    import subprocess
    import sys

    from tests.runner import ROOT

    (tmp_path / "box.toml").write_text(BOX_SCENE)
    p = subprocess.Popen([sys.executable, "-m", "pmm", "box.toml", "--out", "out"], cwd=tmp_path,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().startswith("pmm: ")
    p.stdout.close()                     # the reader goes away while the run logs on
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert "PETSC ERROR" not in err and "Traceback" not in err and "BrokenPipe" not in err
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["status"] == "completed"
