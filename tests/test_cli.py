"""The command line end to end: exit codes, messages that name the key, the files it writes."""

from __future__ import annotations

import json
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
from runner import BOX_SCENE, ROOT, run_cli, run_pmm  # noqa: E402


BASE = """
[scene]
name = "block"
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0.03, 0.02], [6.03, 0.02], [6.03, 4.02], [0.03, 4.02]]
[[cracks]]
points = [[3.03, 4.02], [3.03, 2.5]]
pressure = 5.0e4
[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[[probes]]
name = "top"
point = [1.0, 4.02]
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


BAD = [
    ("unknown key", BASE.replace('size = 0.5', 'size = 0.5\nsizee = 1'), "mesh.sizee"),
    ("wrong type", BASE.replace("size = 0.5", 'size = "big"'), "mesh.size"),
    ("missing required", BASE.replace('name = "block"', ""), "scene.name"),
    ("young <= 0", BASE.replace("young = 1.0e7", "young = 0.0"), "young"),
    ("poisson >= 0.5", BASE.replace("poisson = 0.3", "poisson = 0.5"), "poisson"),
    ("self-intersecting", BASE.replace("[[0.03, 0.02], [6.03, 0.02], [6.03, 4.02], [0.03, 4.02]]",
                                       "[[0, 0], [6, 4], [6, 0], [0, 4]]"), "domain.boundary"),
    ("degenerate", BASE.replace("[[0.03, 0.02], [6.03, 0.02], [6.03, 4.02], [0.03, 4.02]]",
                                "[[0, 0], [3, 0], [6, 0]]"), "domain.boundary"),
    ("crack outside", BASE.replace("[[3.03, 4.02], [3.03, 2.5]]", "[[10, 10], [11, 11]]"),
     "cracks[0].points"),
    ("support matches nothing", BASE.replace('side = "left"',
                                             "segment = [[9, 9], [10, 9]]"), "supports[1]"),
    ("probe outside", BASE.replace("point = [1.0, 4.02]", "point = [1.0, 40.0]"),
     "probes[0].point"),
]


@pytest.mark.parametrize("case,text,key", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exits_2_naming_the_key(tmp_path, case, text, key):
    """In this process; the first case also as a process of its own (no traceback on exit)."""
    scene = write(tmp_path, text)
    run = run_pmm if case == BAD[0][0] else run_cli
    r = run([str(scene), "--out", str(tmp_path / "out")], tmp_path)
    assert r.returncode == 2, r.stderr
    assert key in r.stderr and str(scene) in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert len(r.stderr.strip().splitlines()) == 1


def test_usage_errors_exit_2(tmp_path):
    assert run_pmm([], tmp_path).returncode == 2
    assert run_pmm(["--outt", "x", "a.toml"], tmp_path).returncode == 2
    r = run_cli([str(tmp_path / "missing.toml")], tmp_path)
    assert r.returncode == 2 and "missing.toml" in r.stderr


def test_no_support_is_a_scene_error(tmp_path):
    text = BASE.replace('[[supports]]\nside = "bottom"\n[[supports]]\nside = "left"\nfix = "x"\n', "")
    r = run_cli([str(write(tmp_path, text))], tmp_path)
    assert r.returncode == 2 and "supports" in r.stderr


def test_check_prints_counts_and_writes_nothing(tmp_path):
    r = run_cli([str(write(tmp_path, BASE)), "--check", "--out", str(tmp_path / "o")], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "covers" in r.stdout and "pieces" in r.stdout
    assert not (tmp_path / "o").exists()


def test_run_writes_series_summary_and_resolved_scene(tmp_path):
    out = tmp_path / "o"
    r = run_cli([str(write(tmp_path, BASE)), "--out", str(out)], tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["error"] is None
    assert summary["mesh"]["elements"] > 0 and summary["mesh"]["dofs"] == 2 * summary["mesh"]["covers"]
    assert summary["bodies"] == 1 and summary["ranks"] == 1
    assert set(summary["timings"]) >= {"total", "geometry", "assemble", "solve", "output"}
    assert "[mesh]" in (out / "scene.toml").read_text()

    steps = ET.parse(out / "block.pvd").getroot().findall(".//DataSet")
    assert [float(s.get("timestep")) for s in steps] == [0.0]
    mesh = meshio.read(out / steps[0].get("file"))
    assert {"displacement"} <= set(mesh.point_data)
    assert {"stress", "von_mises", "body", "material"} <= set(mesh.cell_data)
    assert mesh.point_data["displacement"].shape[1] == 3

    # the pressurized crack opens: the pieces on its two sides have their own vertices there,
    # at the same place but with displacements that differ by the opening
    pts, u = mesh.points[:, :2], mesh.point_data["displacement"][:, :2]
    at_crack = np.abs(pts[:, 0] - 3.03) < 1e-6
    at_crack &= (pts[:, 1] > 3.5) & (pts[:, 1] < 4.0)
    left = at_crack & (u[:, 0] < 0)
    right = at_crack & (u[:, 0] > 0)
    assert left.any() and right.any()
    assert (u[right, 0].min() - u[left, 0].max()) > 0


def test_failed_solve_exits_1_and_says_so(tmp_path):
    text = BASE + '\n[solver]\nksp_type = "cg"\npc_type = "none"\nksp_max_it = "2"\n'
    out = tmp_path / "o"
    r = run_pmm([str(write(tmp_path, text)), "--out", str(out)], tmp_path)
    assert r.returncode == 1
    assert "did not converge" in r.stderr and "Traceback" not in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "did not converge" in summary["error"]


def test_command_line_petsc_options_beat_the_scene(tmp_path):
    text = BASE + '\n[solver]\nksp_type = "cg"\npc_type = "none"\nksp_max_it = "2"\n'
    r = run_cli([str(write(tmp_path, text)), "--out", str(tmp_path / "o"),
                 "-ksp_type", "preonly", "-pc_type", "lu"], tmp_path)
    assert r.returncode == 0, r.stderr


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
def test_two_ranks_give_the_same_probes(tmp_path):
    scene = write(tmp_path, (ROOT / "examples" / "slope_60.toml").read_text()
                  .replace("size = 0.4", "size = 0.8"))
    r1 = run_cli([str(scene), "--out", str(tmp_path / "n1"), "--quiet"], tmp_path)
    r2 = run_pmm([str(scene), "--out", str(tmp_path / "n2"), "--quiet"], tmp_path, ranks=2)
    assert r1.returncode == 0, r1.stderr
    assert r2.returncode == 0, r2.stderr
    s1 = json.loads((tmp_path / "n1" / "summary.json").read_text())
    s2 = json.loads((tmp_path / "n2" / "summary.json").read_text())
    assert s2["ranks"] == 2 and s1["mesh"] == s2["mesh"]
    for name, rec in s1["probes"].items():
        a = np.array(rec[0]["displacement"] + rec[0]["stress"])
        b = np.array(s2["probes"][name][0]["displacement"] + s2["probes"][name][0]["stress"])
        scale = np.abs(a[:2]).max()
        assert np.abs(a[:2] - b[:2]).max() <= 1e-8 * scale
        assert np.abs(a[2:] - b[2:]).max() <= 1e-8 * np.abs(a[2:]).max()
    assert (tmp_path / "n2" / "slope_60" / "slope_60_000000.pvtu").exists()


def test_a_run_removes_the_series_an_earlier_run_of_the_scene_left(tmp_path):
    """Into the --out of an earlier, longer run of the same scene (with cracks and a dynamic
    stage): its step files, .pvd files and probes.csv go (the .pvd listed only the new steps,
    the old ones stayed beside them); files pmm did not write stay."""
    out = tmp_path / "o"
    (out / "block").mkdir(parents=True)
    stale = [out / "block" / "block_000007.vtu", out / "block" / "block_000003.pvtu",
             out / "block" / "block_000003_r0001.vtu", out / "block_cracks.pvd",
             out / "block_cracks" / "block_cracks_000002.vtu", out / "probes.csv"]
    kept = [out / "notes.txt", out / "block" / "mine.vtu", out / "images" / "final.png"]
    for f in stale + kept:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("earlier\n")
    text = BASE[:BASE.index("[[cracks]]")] + BASE[BASE.index("[[supports]]"):]    # no crack
    r = run_cli([str(write(tmp_path, text)), "--out", str(out), "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert not any(f.exists() for f in stale), [str(f) for f in stale if f.exists()]
    assert all(f.read_text() == "earlier\n" for f in kept)
    assert sorted(p.name for p in (out / "block").iterdir()) == ["block_000000.vtu", "mine.vtu"]
    assert not (out / "block_cracks").exists()


def test_krylov_breakdown_at_the_round_off_floor_is_accepted_with_a_warning(tmp_path):
    """-ksp_rtol 1e-30 cannot be met: GMRES stops with DIVERGED_BREAKDOWN at a true residual of
    about 4e-15 (it was exit 1 "did not converge"); the answer stands, and a warning says why."""
    (tmp_path / "box.toml").write_text(BOX_SCENE)
    r = run_cli(["box.toml", "--out", "o", "--quiet", "-ksp_type", "gmres", "-pc_type", "jacobi",
                 "-ksp_rtol", "1e-30"], tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "completed"
    (warning,) = [w for w in summary["warnings"] if "DIVERGED_BREAKDOWN" in w]
    assert "passes the tolerance" in warning
    residual = float(re.search(r"relative residual ([0-9.e+-]+)", warning).group(1))
    assert residual < 1e-12
