"""Outside checks, sixth pass: the command line and inputs at their extremes.

- SCENE.md's "Running": `--check` prints the counts a run then reports in summary.json and
  writes nothing; `--out` beats `[output] dir`; a PETSc option on the command line beats the
  scene's `[solver]` table (the log names the solver used); an option nobody reads is a
  warning in summary.json, naming where it came from; an iterative solver (CG + GAMG from
  `[solver]`) gives the direct solver's answer.
- Values no earlier pass tried: NaN and infinity (TOML's `nan`, `inf`) in every kind of
  number and point, negative gravity and weights, a bowtie boundary or hole, holes outside,
  across the boundary or overlapping, a body inside another, a crack inside a hole, a probe in
  a hole, an unsafe scene name: each is one line naming the file, the key path and what is
  wrong, exit 2, no traceback, nothing written.
"""

from __future__ import annotations

import json

import pytest

from runner import BOX_SCENE as BOX, run_cli

pytest.importorskip("petsc4py")

COLUMN = """[scene]
name = "col"
[mesh]
size = 0.2
origin = [0.013, 0.029]
[material]
young = 3.0e7
poisson = 0.25
unit_weight = 2.0e4
[domain]
boundary = [[0.1, 0.0], [0.7, 0.0], [0.7, 4.0], [0.1, 4.0]]
[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[analysis]
dynamic = "off"
[output]
dir = "scene_out"
[[probes]]
name = "top"
point = [0.4, 4.0]
[solver]
ksp_type = "cg"
pc_type = "gamg"
ksp_rtol = 1.0e-12
"""
SETTLE = 2.0e4 * 4.0**2 / (2 * 3.0e7 * 0.75 / (1.25 * 0.5))      # gamma H^2 / (2 M)


def test_check_counts_out_solver_precedence_and_unused_options(tmp_path):
    """Measured: --check 191 pieces, 124 covers, 248 unknowns, as the run's summary; CG + GAMG
    settles the top by 4.444739 mm, LU by the same to 1e-13 (gamma H^2 / 2M = 4.4444 mm plus
    the rollers' share); `-bogus_opt` and the [solver] `ksp_rtol` that LU does not read are
    named in the warning."""
    (tmp_path / "c.toml").write_text(COLUMN)
    check = run_cli(["c.toml", "--check"], tmp_path)
    assert check.returncode == 0, check.stderr
    assert "191 pieces" in check.stderr + check.stdout
    assert "124 covers, 248 unknowns" in check.stderr + check.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]

    run = run_cli(["c.toml"], tmp_path)
    assert run.returncode == 0, run.stderr
    assert "-ksp_type cg -pc_type gamg" in run.stdout + run.stderr
    a = json.loads((tmp_path / "scene_out" / "summary.json").read_text())
    assert a["mesh"] == {"elements": 191, "covers": 124, "dofs": 248}
    assert a["warnings"] == []

    over = run_cli(["c.toml", "--out", "o2", "-ksp_type", "preonly", "-pc_type", "lu",
                    "-bogus_opt", "3"], tmp_path)
    assert over.returncode == 0, over.stderr
    log = over.stdout + over.stderr
    assert "solver: as given (-ksp_type preonly -pc_type lu)" in log
    assert "1 iteration(s)" in log
    b = json.loads((tmp_path / "o2" / "summary.json").read_text())
    (w,) = b["warnings"]
    assert "-bogus_opt (command line)" in w and "[solver] ksp_rtol" in w
    ua = a["probes"]["top"][-1]["displacement"][1]
    ub = b["probes"]["top"][-1]["displacement"][1]
    assert ua == pytest.approx(ub, rel=1e-9)
    assert ub == pytest.approx(-SETTLE, rel=1e-3)


def body(boundary: str, holes: str = "") -> str:
    return BOX.replace("boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]",
                       f"boundary = {boundary}" + (f"\nholes = {holes}" if holes else ""))


HOLE = "[[[2, 1], [4, 1], [4, 3], [2, 3]]]"
TWO = ('[[bodies]]\nname = "a"\nboundary = [[0, 0], [10, 0], [10, 5], [0, 5]]\n'
       '[[bodies]]\nname = "b"\nboundary = {}')
BAD = [
    ("material.young: must be a number > 0, got nan", BOX.replace("1.0e7", "nan")),
    ("material.young: must be a number > 0, got inf", BOX.replace("1.0e7", "inf")),
    ("material.unit_weight: must be a number >= 0, got -20000.0",
     BOX.replace("2.0e4", "-2.0e4")),
    ("scene.gravity: must be a number >= 0, got -9.81",
     BOX.replace("[mesh]", "gravity = -9.81\n[mesh]")),
    ("scene.gravity: must be a number >= 0, got inf", BOX.replace("[mesh]", "gravity = inf\n[mesh]")),
    ("mesh.size: must be a number > 0, got nan", BOX.replace("size = 1.0", "size = nan")),
    ("mesh.origin: must be a point [x, y] of two numbers",
     BOX.replace("size = 1.0", "size = 1.0\norigin = [inf, 0]")),
    ("domain.boundary[2]: must be a point [x, y] of two numbers, got [10, NaN]",
     body("[[0, 0], [10, 0], [10, nan], [0, 5]]")),
    ("domain.boundary: the ring intersects itself", body("[[0, 0], [10, 5], [10, 0], [0, 5]]")),
    ("domain.boundary: degenerate ring", body("[[0, 0], [5, 0], [10, 0]]")),
    ("domain.holes[0]: the hole is not inside the boundary",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]", "[[[20, 1], [22, 1], [22, 3]]]")),
    ("domain.holes[0]: the hole is not inside the boundary",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]", "[[[9, 1], [12, 1], [12, 3]]]")),
    ("domain.holes[0]: the ring intersects itself",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]", "[[[2, 1], [4, 3], [4, 1], [2, 3]]]")),
    ("domain.holes[1]: the hole overlaps holes[0]",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]",
          "[[[2, 1], [4, 1], [4, 3], [2, 3]], [[3, 2], [5, 2], [5, 4], [3, 4]]]")),
    ("bodies[1].boundary: overlaps body \"a\"",
     BOX.replace("[domain]\nboundary = [[0, 0], [10, 0], [10, 5], [0, 5]]",
                 TWO.format("[[2, 1], [4, 1], [4, 3], [2, 3]]"))),
    ("cracks[0].points: the crack lies outside every body",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]", HOLE) + "[[cracks]]\npoints = [[2.5, 2], [3.5, 2]]\n"),
    ("cracks[0].points[1]: must be a point [x, y] of two numbers, got [5, NaN]",
     BOX + "[[cracks]]\npoints = [[5, 5], [5, nan]]\n"),
    ("probes[0].point: the point [3.0, 2.0] lies outside every body",
     body("[[0, 0], [10, 0], [10, 5], [0, 5]]", HOLE) + '[[probes]]\nname = "p"\npoint = [3, 2]\n'),
    ("probes[0].point: must be a point [x, y] of two numbers, got [NaN, 2]",
     BOX + '[[probes]]\nname = "p"\npoint = [nan, 2]\n'),
    ("loads[0].traction: must be a point [x, y] of two numbers, got [0, NaN]",
     BOX + '[[loads]]\nside = "top"\ntraction = [0, nan]\n'),
    ("loads[0].pressure: must be a number, got inf", BOX + '[[loads]]\nside = "top"\npressure = inf\n'),
    ("water.level: must be a number, got nan",
     BOX + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[water]\nlevel = nan\n"),
    ("contact.penalty: must be a number >= 0, got nan",
     BOX + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[contact]\npenalty = nan\n"),
    ("fracture.growth_length: must be a number > 0, got nan",
     BOX + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[fracture]\ngrowth_length = nan\n"),
    ("joints.cohesion: must be a number >= 0, got nan",
     BOX + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[joints]\ncohesion = nan\n"),
    ("dynamic.duration: must be a number > 0, got inf",
     BOX + '[analysis]\ndynamic = "on"\n[dynamic]\nduration = inf\n'),
    ("material.density: must be a number > 0, got nan",
     BOX.replace("poisson = 0.3", "poisson = 0.3\ndensity = nan")),
    ("scene.name: must start with a letter or digit", BOX.replace('name = "box"', 'name = "../x"')),
    ("solver.ksp_rtol: must be a string, number or boolean, got [1, 2]",
     BOX + "[solver]\nksp_rtol = [1, 2]\n"),
    ("TOML syntax error at line 5", BOX.replace("size = 1.0", "size = = 1.0")),
]


@pytest.mark.parametrize("message,text", BAD, ids=[m.split(":")[0] + f"-{i}"
                                                   for i, (m, _) in enumerate(BAD)])
def test_extreme_and_broken_values_are_one_line_naming_file_and_key(tmp_path, message, text):
    (tmp_path / "bad.toml").write_text(text)
    done = run_cli(["bad.toml", "--out", "out"], tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("pmm: error: bad.toml: ")
    assert message in lines[0]
    assert "Traceback" not in done.stderr + done.stdout
    assert not (tmp_path / "out").exists()
