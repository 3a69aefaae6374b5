"""Bad inputs and extreme cases through the command line: each is refused (exit 2) or fails
(exit 1) with one message that names the key, the option or the cause, never a traceback; on
two ranks every rank ends, with the same status, within seconds."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from runner import BOX_SCENE, ROOT, run_cli, run_pmm  # noqa: E402

BOX = "[[0, 0], [10, 0], [10, 5], [0, 5]]"
BASE = BOX_SCENE
assert BOX in BASE
TWO = BASE.replace("[domain]", '[[bodies]]\nname = "base"').replace(
    "[[supports]]", f'[[bodies]]\nname = "top"\nboundary = NEEDLE\n[[supports]]')
NEEDLE_UP = "[[0, 5], [10, 5], [10, 6], [5.000000001, 6], [5, 8], [4.999999999, 6], [0, 6]]"


def sub(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new)


# (id, scene text, extra arguments, exit status, words the one-line message must hold)
CASES = [
    # degenerate geometry
    ("needle in the boundary",
     sub(BOX, "[[0, 0], [10, 0], [10, 5], [5.000000001, 5], [5, 8], [4.999999999, 5], [0, 5]]"),
     [], 2, ["domain.boundary", "2e-09 m wide", "(5, 5)"]),
    ("slit into the boundary",
     sub(BOX, "[[0, 0], [10, 0], [10, 5], [5.000000001, 5], [5, 2], [4.999999999, 5], [0, 5]]"),
     [], 2, ["domain.boundary", "wide", "crack"]),
    ("thin wall between hole and boundary",
     sub(f"boundary = {BOX}", f"boundary = {BOX}\nholes = [[[1, 1e-9], [2, 1e-9], [2, 1], [1, 1]]]"),
     [], 2, ["domain.holes[0]", "1e-09 m wide"]),
    ("narrow neck",
     sub(BOX, "[[0, 0], [10, 0], [10, 5], [5.0000001, 5], [5.0000001, 2.5], [4.9999999, 2.5], "
              "[4.9999999, 5], [0, 5]]"),
     [], 2, ["domain.boundary", "wide"]),
    ("needle on the second body", TWO.replace("NEEDLE", NEEDLE_UP), [], 2,
     ["bodies[1].boundary", "wide"]),
    # mesh size, memory and grid indices
    ("mesh.size 1e-5 on a 10 x 5 body", sub("size = 1.0", "size = 1e-5"), [], 2,
     ["mesh.size", "pieces", "GiB"]),
    ("mesh.size 1e-5 with --check", sub("size = 1.0", "size = 1e-5"), ["--check"], 2,
     ["mesh.size", "pieces"]),
    ("mesh.size 1e-300", sub("size = 1.0", "size = 1e-300"), [], 2, ["mesh.size", "pieces"]),
    ("mesh.size 1e300", sub("size = 1.0", "size = 1e300"), [], 2, ["mesh.size", "overflow"]),
    ("origin far from the bodies", sub("size = 1.0", "size = 0.1\norigin = [1e9, 1e9]"), [], 2,
     ["mesh.origin", "cells"]),
    # numbers that overflow
    ("boundary coordinate 1e300", sub(BOX, "[[0, 0], [1e300, 0], [1e300, 5], [0, 5]]"), [], 2,
     ["domain.boundary[1]", "1e+300"]),
    ("mesh.origin 1e300", sub("size = 1.0", "size = 1.0\norigin = [1e300, 1e300]"), [], 2,
     ["mesh.origin", "1e+300"]),
    ("crack point 1e12", BASE + "[[cracks]]\npoints = [[5, 5], [5, 1e12]]\n", [], 2,
     ["cracks[0].points[1]"]),
    ("segment end 1e300", sub('side = "bottom"', "segment = [[0, 0], [1e300, 0]]"), [], 2,
     ["supports[0].segment[1]"]),
    ("probe 1e300", BASE + '[[probes]]\nname = "p"\npoint = [1e300, 0]\n', [], 2,
     ["probes[0].point"]),
    ("young 1e300", sub("young = 1.0e7", "young = 1e300"), [], 2, ["material.young", "overflow"]),
    ("unit weight 1e300", sub("unit_weight = 2.0e4", "unit_weight = 1e300"), [], 2,
     ["material.unit_weight"]),
    ("pressure 1e300", BASE + '[[loads]]\nside = "top"\npressure = 1e300\n', [], 2,
     ["loads[0].pressure"]),
    ("traction 1e308", BASE + '[[loads]]\nside = "top"\ntraction = [1e308, 0]\n', [], 2,
     ["loads[0].traction"]),
    ("water level 1e200", BASE + "[water]\nlevel = 1e200\n", [], 2, ["water.level"]),
    # selectors that select nothing
    ("load segment touches at a point", BASE + '[[loads]]\nsegment = [[10, 5], [12, 7]]\n'
     'pressure = 1.0\n', [], 2, ["loads[0].segment", "matches no boundary"]),
    ("load segment beyond the edge", BASE + '[[loads]]\nsegment = [[11, 5], [12, 5]]\n'
     'pressure = 1.0\n', [], 2, ["loads[0].segment", "matches no boundary"]),
    ("load segment of 1e-12 m", BASE + '[[loads]]\nsegment = [[4, 5], [4.000000000001, 5]]\n'
     'pressure = 1.0\n', [], 2, ["loads[0].segment", "matches no boundary"]),
    ("support segment off the boundary", sub('side = "bottom"', "segment = [[0, 1], [10, 1]]"),
     [], 2, ["supports[0].segment"]),
    # PETSc options
    ("ksp_type nonexistent (scene)", BASE + '[solver]\nksp_type = "nonexistent"\n', [], 2,
     ["solver.ksp_type", "nonexistent"]),
    ("-ksp_type nonexistent", BASE, ["-ksp_type", "nonexistent"], 2, ["-ksp_type", "nonexistent"]),
    ("-pc_type nonexistent", BASE, ["-pc_type", "nonexistent"], 2, ["-pc_type"]),
    ("solver package nonexistent (scene)", BASE + '[solver]\npc_factor_mat_solver_type = "nope"\n',
     [], 2, ["solver.pc_factor_mat_solver_type", "nope"]),
    ("-pc_factor_mat_solver_type nope", BASE, ["-pc_factor_mat_solver_type", "nope"], 2,
     ["-pc_factor_mat_solver_type"]),
    ("-ksp_type without a value", BASE, ["-ksp_type"], 2, ["-ksp_type"]),
    ("-ksp_rtol abc", BASE, ["-ksp_type", "cg", "-ksp_rtol", "abc"], 2, ["-ksp_rtol", "abc"]),
    ("ksp_max_it many (scene)", BASE + '[solver]\nksp_type = "cg"\nksp_max_it = "many"\n', [], 2,
     ["solver.ksp_max_it"]),
    # --out and the output directory
    ("--out is a file", BASE, ["--out", "FILE"], 2, ["--out", "is a file"]),
    ("--out under a file", BASE, ["--out", "FILE/sub"], 2, ["--out", "is a file"]),
    ("--out empty", BASE, ["--out", ""], 2, ["--out"]),
    ("output.dir is a file", BASE + '[output]\ndir = "FILE"\n', ["--no-out"], 2,
     ["output.dir", "is a file"]),
    ("--out is a file with --check", BASE, ["--out", "FILE", "--check"], 2, ["--out"]),
    ("gravity 1e200", sub("[scene]", "[scene]\ngravity = 1e200"), [], 2, ["scene.gravity"]),
    ("mesh.size 1e-9 with --check", sub("size = 1.0", "size = 1e-9"), ["--check"], 2,
     ["mesh.size", "1.15e+20 pieces"]),
    # a run that fails is exit 1 with the cause
    ("contact penalty 1e99", BASE + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[contact]\n"
     "penalty = 1e99\n", [], 1, ["run failed", "not accurate"]),
    ("solver gives up", BASE + '[solver]\nksp_type = "cg"\npc_type = "none"\nksp_max_it = 1\n',
     [], 1, ["run failed", "did not converge"]),
]


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    (tmp_path / "FILE").write_text("not a directory\n")
    return tmp_path


def _args(tmp: Path, extra: list[str]) -> list[str]:
    args = [a.replace("FILE", str(tmp / "FILE")) if a.startswith("FILE") else a for a in extra]
    if "--no-out" in args:
        return [a for a in args if a != "--no-out"]
    return args if "--out" in args else args + ["--out", str(tmp / "out")]


#: the cases also run as a process of their own: no traceback on the way out of one
IN_A_PROCESS = ("needle in the boundary", "-ksp_type nonexistent", "solver gives up")


@pytest.mark.parametrize("case,text,extra,status,words", CASES, ids=[c[0] for c in CASES])
def test_refused_with_a_message_naming_the_cause(workdir, case, text, extra, status, words):
    scene = workdir / "scene.toml"
    scene.write_text(text.replace('dir = "FILE"', f'dir = "{workdir / "FILE"}"'))
    run = run_pmm if case in IN_A_PROCESS else run_cli
    r = run([str(scene), "--quiet", *_args(workdir, extra)], workdir, timeout=60)
    err = "\n".join(ln for ln in r.stderr.strip().splitlines() if not ln.startswith("usage:"))
    assert r.returncode == status, err
    assert "Traceback" not in r.stderr + r.stdout
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("kind", ["directory", "binary"])
def test_unreadable_scene_file(workdir, kind):
    scene = workdir / "scene.toml"
    if kind == "directory":
        scene.mkdir()
    else:
        scene.write_bytes(b"\xff\xfe\x00")
    r = run_cli([str(scene)], workdir, timeout=60)
    assert r.returncode == 2 and str(scene) in r.stderr and "Traceback" not in r.stderr


def test_unused_options_are_named_at_the_end(workdir):
    scene = workdir / "scene.toml"
    scene.write_text(BASE + '[solver]\nksp_typ = "cg"\n')
    out = workdir / "out"
    r = run_cli([str(scene), "--out", str(out), "-bogus_option", "1"], workdir, timeout=60)
    assert r.returncode == 0, r.stderr
    warnings = json.loads((out / "summary.json").read_text())["warnings"]
    text = " ".join(warnings)
    assert "-bogus_option (command line)" in text and "[solver] ksp_typ" in text
    assert "bogus_option" in r.stdout and "ksp_typ" in r.stdout
    assert "ksp_type" not in text.replace("ksp_typ ", "").replace("ksp_typ", "")


def test_help_lists_the_options_and_exit_codes(workdir):
    r = run_cli(["--help"], workdir)
    assert r.returncode == 0
    for word in ("--out", "--check", "--quiet", "--version", "--scene-reference", "exit status",
                 "0 ", "1 ", "2 ", "PETSc"):
        assert word in r.stdout, word


def test_scene_reference_is_printed_and_is_docs_scene_md(workdir):
    r = run_cli(["--scene-reference"], workdir)
    assert r.returncode == 0
    assert r.stdout == (ROOT / "docs" / "scene.md").read_text()


def test_built_package_ships_the_scene_reference(tmp_path):
    """The wheel carries docs/scene.md as pmm/docs/scene.md, byte for byte."""
    import subprocess
    import sys
    import zipfile

    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=120)
    if r.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {r.stderr[-200:]}")
    shutil.rmtree(ROOT / "build", ignore_errors=True)
    for egg in ROOT.glob("*.egg-info"):
        shutil.rmtree(egg, ignore_errors=True)
    wheel = next(tmp_path.glob("pmm-*.whl"))
    with zipfile.ZipFile(wheel) as z:
        assert z.read("pmm/docs/scene.md") == (ROOT / "docs" / "scene.md").read_bytes()


#: one case of each way a run ends before or after the geometry (a [solver] key, an overflow and
#: a mesh too fine end like the bad option and the needle: the same check on every rank, the
#: same agreement; they are refused on one rank in CASES)
TWO_RANK = [
    ("--out is a file", BASE, ["--out", "FILE"], 2, "--out"),
    ("bad PETSc option", BASE, ["-ksp_type", "nonexistent"], 2, "-ksp_type"),
    ("needle", sub(BOX, "[[0, 0], [10, 0], [10, 5], [5.000000001, 5], [5, 8], [4.999999999, 5], "
                        "[0, 5]]"), [], 2, "domain.boundary"),
    ("solver gives up", BASE + '[solver]\nksp_type = "cg"\npc_type = "none"\nksp_max_it = 1\n',
     [], 1, "did not converge"),
]


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
@pytest.mark.parametrize("case,text,extra,status,word", TWO_RANK, ids=[c[0] for c in TWO_RANK])
def test_two_ranks_end_together(workdir, case, text, extra, status, word):
    scene = workdir / "scene.toml"
    scene.write_text(text)
    # a hang raises subprocess.TimeoutExpired: every rank must have ended within 10 s
    r = run_pmm([str(scene), "--quiet", *_args(workdir, extra)], workdir, ranks=2, timeout=10)
    assert r.returncode == status, r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("pmm:")]
    assert len(lines) == 1 and word in lines[0], r.stderr


def test_fragments_are_refused_when_a_narrow_feature_gets_through(monkeypatch):
    """The second line of defence: with the width rule switched off, the needle's pieces come
    out as parts attached to nothing, and the scene is refused naming them (before: 6 parts
    and displacements of 1.5e13 m, exit 0)."""
    import tomllib

    import pmm.scene
    from pmm.analysis import check
    from pmm.scene import SceneError, parse_scene

    monkeypatch.setattr(pmm.scene, "MIN_FEATURE", 0.0)
    text = sub(BOX, "[[0, 0], [10, 0], [10, 5], [5.000000001, 5], [5, 8], [4.999999999, 5], "
                    "[0, 5]]").replace("size = 1.0", "size = 0.5")
    scene = parse_scene(tomllib.loads(text), "needle.toml")
    with pytest.raises(SceneError) as err:
        check(scene)
    message = str(err.value)
    assert "domain.boundary" in message and "attached to nothing" in message
    assert "near (5, " in message


DRIVER = '''
import sys
from mpi4py import MPI
import pmm.static_stage as stage

refuse = stage.refuse_unsound


def failing_on_rank_1(*args):
    """Rank 1 fails right after the pieces are cut; rank 0 goes on to the assembly."""
    if MPI.COMM_WORLD.rank == 1:
        raise RuntimeError("injected failure on rank 1")
    return refuse(*args)


stage.refuse_unsound = failing_on_rank_1
from pmm.cli import main
sys.exit(main())
'''


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
def test_a_failure_on_one_rank_alone_ends_every_rank(workdir):
    """Rank 1 fails in the static stage while rank 0 waits in a collective of the assembly: the
    job ends with status 1 within seconds, and summary.json says failed."""
    import subprocess
    import sys

    (workdir / "driver.py").write_text(DRIVER)
    (workdir / "scene.toml").write_text(BASE)
    out = workdir / "out"
    r = subprocess.run(["mpirun", "-n", "2", sys.executable, str(workdir / "driver.py"),
                        str(workdir / "scene.toml"), "--out", str(out), "--quiet"],
                       cwd=workdir, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 1, r.stderr
    assert "injected failure on rank 1" in r.stderr and "Traceback" not in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "injected failure" in summary["error"]


@pytest.mark.parametrize("options", [["-ksp_type", "gmres", "-pc_type", "ilu"],
                                     ["-ksp_type", "cg", "-pc_type", "gamg"],
                                     ["-pc_type", "bjacobi", "-sub_pc_type", "lu"]],
                         ids=["ilu", "gamg", "bjacobi"])
def test_usual_solver_options_are_accepted(workdir, options):
    """The early check refuses nothing that works (MUMPS, pmm's default package, is only put in
    for LU and Cholesky: it has no ILU)."""
    (workdir / "scene.toml").write_text(BASE)
    r = run_cli([str(workdir / "scene.toml"), "--check", *options], workdir, timeout=60)
    assert r.returncode == 0, r.stderr
