"""The command line under attack: what a user gets for bad input, on one rank and on two."""

from __future__ import annotations

import pytest

from tests.runner import BOX_SCENE, run_cli, run_pmm


def _pmm_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith(("pmm", "usage:"))]


@pytest.mark.parametrize("args, words, status", [
    (["box.toml", "-options_file", "missing.opts"], "-options_file: cannot read", 2),
    (["--version"], "pmm ", 0),
], ids=["usage error", "version"])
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


def _joints(n: int) -> str:
    """A 100 m square with n short joints (1 m, random places and directions, seed 1)."""
    import numpy as np

    rng = np.random.default_rng(1)
    c, ang = rng.uniform(5, 95, (n, 2)), rng.uniform(0, np.pi, n)
    d = 0.5 * np.stack([np.cos(ang), np.sin(ang)], 1)
    cracks = "".join(f"[[cracks]]\npoints = [[{p[0] - q[0]!r}, {p[1] - q[1]!r}], "
                     f"[{p[0] + q[0]!r}, {p[1] + q[1]!r}]]\ngrow = false\n" for p, q in zip(c, d))
    return BOX_SCENE.replace("[[0, 0], [10, 0], [10, 5], [0, 5]]",
                             "[[0, 0], [100, 0], [100, 100], [0, 100]]") + cracks


def test_a_jointed_mass_of_many_cracks_is_read_and_cut(tmp_path):
    """1000 joints: the overlap check compared every pair (7.5 s to read the scene) and the
    crack faces were found crack by crack over every edge (12 s of a 15 s build); both now
    compare only what a tree query pairs (0.2 s and 2 s). Here 300 joints: every one has its
    two faces, each on its own crack."""
    import numpy as np

    from pmm.analysis import build
    from pmm.scene import load_scene

    (tmp_path / "joints.toml").write_text(_joints(300))
    scene = load_scene(tmp_path / "joints.toml")
    _, disc, _ = build(scene)
    per_crack = np.bincount(disc.face_crack, weights=disc.faces.length, minlength=300)
    assert np.allclose(per_crack, 2.0, rtol=1e-6)      # faces 1e-8 apart


def test_overlapping_cracks_name_the_first_pair():
    """Among several overlapping pairs the message names the first crack (by index) that runs
    along an earlier one, and the earliest of those."""
    from pmm.scene import SceneError, parse_scene
    import tomllib

    text = BOX_SCENE + "".join(f"[[cracks]]\npoints = {p}\n" for p in (
        "[[1, 1], [4, 1]]", "[[6, 4], [9, 4]]", "[[7, 4], [8, 4]]", "[[2, 1], [3, 1]]"))
    with pytest.raises(SceneError) as info:
        parse_scene(tomllib.loads(text), "s.toml")
    assert str(info.value).startswith("s.toml: cracks[2].points: the crack runs along cracks[1] "
                                      "for 1 m near (7, 4)")


def test_an_assembly_of_blocks_names_the_first_overlap():
    """A wall of 1000 touching blocks is read without comparing every pair (4.7 s of 6 s went
    to it); a block that overlaps two others names the first it overlaps."""
    import tomllib

    from pmm.scene import SceneError, parse_scene

    blocks = "".join(f'[[bodies]]\nname = "b{i}_{j}"\nboundary = [[{i}, {j}], [{i + 1}, {j}], '
                     f"[{i + 1}, {j + 1}], [{i}, {j + 1}]]\n" for i in range(40) for j in range(25))
    head = BOX_SCENE.split("[domain]")[0]
    scene = parse_scene(tomllib.loads(head + blocks + '[[supports]]\nside = "bottom"\n'), "w.toml")
    assert len(scene.bodies) == 1000
    extra = '[[bodies]]\nname = "x"\nboundary = [[0.5, 0.2], [1.5, 0.2], [1.5, 0.8], [0.5, 0.8]]\n'
    with pytest.raises(SceneError) as info:
        parse_scene(tomllib.loads(head + blocks + extra + '[[supports]]\nside = "bottom"\n'),
                    "w.toml")
    assert str(info.value) == ('w.toml: bodies[1000].boundary: overlaps body "b0_0" (bodies[0]) '
                               "over an area of 0.3 m^2; bodies may touch but not overlap")


def test_r0_below_what_the_coordinates_resolve_is_refused(tmp_path):
    """r0 = 1e-300 m: the sampling circle rounded onto the tip, sigma_theta came out NaN (null
    in summary.json, numpy's divide warnings on stderr) and the tip stood although its K_I at
    r0 is unbounded."""
    (tmp_path / "box.toml").write_text(
        BOX_SCENE.replace("unit_weight = 2.0e4", "unit_weight = 2.0e4\ntensile_strength = 1.0e4")
        + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[fracture]\nr0 = 1.0e-300\n")
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 2
    assert "box.toml: fracture.r0: 1e-300 m is shorter than 0.0001 x mesh.size" in r.stderr
