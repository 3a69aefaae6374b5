"""Outside checks, eighth pass: a refused scene writes nothing.

docs/scene.md ("Error messages"): every mistake is one line naming the file and the key path,
exit status 2, "before any work is done". The earlier passes checked the line and that no
`summary.json` appears; the output directory itself was not looked at. Measured before the fix
(pmm.cli.prepare took the output directory, creating it with its `.pmm.lock`, before its last
checks): a static scene without `[[supports]]`, `[fracture]` without a strength, a PETSc type
this PETSc does not know (in `[solver]` or on the command line) and a mesh too fine for the
memory each exited 2 with the right line and left the directory `out/` behind, holding
`.pmm.lock`. Now the directory is made and locked only once every check has passed.

A refusal that only the cut pieces show (a support cut away by a crack within round-off of
the boundary) is found after the run has started writing: it exits 2 with the right line,
but leaves `summary.json` ("failed"), `scene.toml` and empty series directories (strict
xfail below).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from runner import BOX_SCENE, run_cli, run_pmm

pytest.importorskip("petsc4py")

SUPPORTS = '[[supports]]\nside = "bottom"\n'
UNSUPPORTED = BOX_SCENE.replace(SUPPORTS, "")
CRACK = '[[cracks]]\npoints = [[5, 5], [5, 3]]\n'

#: (id, scene text, extra command-line arguments, the line's start after "pmm: error: ")
REFUSED = [
    ("no supports", UNSUPPORTED, [],
     "s.toml: supports: a static analysis needs at least one [[supports]] entry"),
    ("fracture without a strength", BOX_SCENE + CRACK + "[fracture]\n", [],
     "s.toml: material.tensile_strength: [fracture] needs tensile_strength or"),
    ("an unknown ksp_type in [solver]", BOX_SCENE + '[solver]\nksp_type = "nonexistent"\n', [],
     "s.toml: solver.ksp_type: 'nonexistent' is not known to this PETSc"),
    ("an unknown pc_type on the command line", BOX_SCENE, ["-pc_type", "nonsense"],
     "-pc_type: 'nonsense' is not known to this PETSc"),
    ("a mesh too fine for the memory", BOX_SCENE.replace("size = 1.0", "size = 1.0e-5"), [],
     "s.toml: mesh.size: 1e-05 m makes about"),
    ("static off and dynamic off", BOX_SCENE + '[analysis]\nstatic = false\ndynamic = "off"\n', [],
     "s.toml: analysis.dynamic: with static = false"),
]


def refused(tmp_path: Path, text: str, extra: list[str], ranks: int = 1):
    (tmp_path / "s.toml").write_text(text)
    args = ["s.toml", "--out", "out", "--quiet", *extra]
    if ranks == 1:
        return run_cli(args, tmp_path)
    return run_pmm(args, tmp_path, ranks=ranks, timeout=120)


def one_line(done, start: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pmm: error: " + start), lines


@pytest.mark.parametrize("case,text,extra,start", REFUSED, ids=[c[0] for c in REFUSED])
def test_a_refused_scene_creates_no_output_directory(tmp_path, case, text, extra, start):
    done = refused(tmp_path, text, extra)
    one_line(done, start)
    assert not (tmp_path / "out").exists(), sorted(p.name for p in (tmp_path / "out").iterdir())


@pytest.mark.parametrize("case,text,extra,start", REFUSED[:2], ids=[c[0] for c in REFUSED[:2]])
def test_a_refused_scene_leaves_an_existing_directory_as_it_was(tmp_path, case, text, extra,
                                                                start):
    """An earlier run's directory: nothing added (no lock), nothing removed."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    one_line(refused(tmp_path, text, extra), start)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_a_refused_scene_on_two_ranks_creates_nothing(tmp_path):
    """mpirun -n 2: the line once (mpirun adds its own note of the status), exit 2, no
    directory."""
    _, text, extra, start = REFUSED[0]
    done = refused(tmp_path, text, extra, ranks=2)
    assert done.returncode == 2
    assert done.stderr.count("pmm: error: " + start) == 1
    assert "Traceback" not in done.stderr + done.stdout
    assert not (tmp_path / "out").exists()


def test_a_valid_scene_still_makes_and_locks_its_directory(tmp_path):
    """The move of the lock did not lose it: a run writes its outputs and its lock."""
    done = refused(tmp_path, BOX_SCENE, [])
    assert done.returncode == 0, done.stderr
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"summary.json", "scene.toml", "box.pvd", ".pmm.lock"} <= names


@pytest.mark.xfail(strict=True, reason=(
    "a refusal found once the pieces are cut (supports[0].side: selects a part of the boundary "
    "that no piece of material lies on) exits 2 with the right line but leaves out/ with "
    "summary.json (status failed), scene.toml, .pmm.lock and the empty series directories box/ "
    "and box_cracks/: pmm.analysis.run writes them before the geometry is built and keeps "
    "them on a SceneError"))
def test_a_support_cut_away_by_a_crack_writes_nothing(tmp_path):
    text = BOX_SCENE + "[[cracks]]\npoints = [[-1, 1e-12], [11, 1e-12]]\n"
    done = refused(tmp_path, text, [])
    one_line(done, "s.toml: supports[0].side: selects a part of the boundary that no piece")
    assert not (tmp_path / "out").exists(), sorted(p.name for p in (tmp_path / "out").iterdir())
