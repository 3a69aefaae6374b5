"""Outside checks, second pass: supports and loads combined (rollers, an imposed displacement,
a pressure and a traction on two segments of one edge), and bad input: every mistake one line
naming the file, the key path and what is wrong, exit 2, no traceback, on 1 and 2 ranks."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from runner import BOX_SCENE, run_cli, run_pmm

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

E, NU, P, V = 1.0e8, 0.3, 5.0e4, -2.0e-3


def test_rollers_imposed_displacement_pressure_and_traction_on_segments(tmp_path):
    """A 3 m x 2 m plate in plane strain on rollers (left in x, bottom in y), its top pressed
    down by 2 mm (an imposed displacement), its right edge loaded by a pressure on its lower
    segment and the same stress as a traction on its upper one: uniform sigma_xx = -p,
    eps_yy = -2e-3 / 2; every piece's stress and the probes' displacement are the affine
    field's to round-off."""
    (tmp_path / "plate.toml").write_text(f"""[scene]
name = "plate"
plane = "strain"
gravity = 0
[mesh]
size = 0.3
origin = [0.0173, 0.0419]
[material]
young = {E!r}
poisson = {NU!r}
[domain]
boundary = [[0.2, 0.1], [3.2, 0.1], [3.2, 2.1], [0.2, 2.1]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "top"
fix = "y"
displacement = [0.0, {V!r}]
[[loads]]
segment = [[3.2, 0.1], [3.2, 1.37]]
pressure = {P!r}
[[loads]]
segment = [[3.2, 1.37], [3.2, 2.1]]
traction = [{-P!r}, 0.0]
[analysis]
dynamic = "off"
[[probes]]
name = "in"
point = [1.7, 1.1]
[[probes]]
name = "corner"
point = [3.2, 2.1]
""")
    done = run_cli(["plate.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    eyy = V / 2.0
    sxx = -P
    syy = (E * eyy + NU * (1 + NU) * sxx) / (1 - NU**2)
    exx = ((1 - NU**2) * sxx - NU * (1 + NU) * syy) / E
    for name, (x, y) in (("in", (1.7, 1.1)), ("corner", (3.2, 2.1))):
        rec = s["probes"][name][-1]
        assert rec["displacement"] == pytest.approx([exx * (x - 0.2), eyy * (y - 0.1)],
                                                    rel=1e-7)
        assert rec["stress"] == pytest.approx([sxx, syy, 0.0], rel=1e-7, abs=1e-6 * P)
    pvd = (tmp_path / "out" / "plate.pvd").read_text()
    m = meshio.read(tmp_path / "out" / re.findall(r'file="([^"]+)"', pvd)[-1])
    stress = np.concatenate(m.cell_data["stress"])
    assert np.abs(stress - [sxx, syy, 0.0]).max() < 1e-6 * P
    u = m.point_data["displacement"]
    assert u.shape[1] == 3 and np.abs(u[:, 2]).max() == 0.0
    exact = np.column_stack([exx * (m.points[:, 0] - 0.2), eyy * (m.points[:, 1] - 0.1)])
    assert np.abs(u[:, :2] - exact).max() < 1e-7 * abs(V)


BAD = {
    "supports[0].displacement: the x component is 0.1 m but fix = \"y\" leaves x free":
        BOX_SCENE.replace('side = "bottom"', 'side = "bottom"\nfix = "y"\n'
                          'displacement = [0.1, 0.0]'),
    "loads[0]: needs traction = [tx, ty] or pressure = p, got both":
        BOX_SCENE + '[[loads]]\nside = "top"\ntraction = [0, 1]\npressure = 3.0\n',
    "loads[0].segment: matches no boundary segment":
        BOX_SCENE + "[[loads]]\nsegment = [[0, 5.5], [10, 5.5]]\npressure = 3.0\n",
    "loads[0]: needs exactly one of side, segment, body; got side and body":
        BOX_SCENE + '[[loads]]\nside = "top"\nbody = "domain"\npressure = 3.0\n',
    "probes[0].point: the point [11.0, 2.0] lies outside every body":
        BOX_SCENE + '[[probes]]\nname = "p"\npoint = [11, 2]\n',
    "probes[1].name: duplicate probe name \"p\"":
        BOX_SCENE + '[[probes]]\nname = "p"\npoint = [1, 2]\n[[probes]]\nname = "p"\n'
                    'point = [2, 2]\n',
    "output.checkpoint_every: checkpoints are written in the dynamic stage only":
        BOX_SCENE + '[output]\ncheckpoint_every = 2\n[analysis]\ndynamic = "off"\n',
    "output.checkpoint_every: must be an integer >= 0, got 1.5":
        BOX_SCENE + "[output]\ncheckpoint_every = 1.5\n",
    "dynamic.gamma: 0.4 is below 1/2":
        BOX_SCENE + '[analysis]\ndynamic = "on"\n[dynamic]\ngamma = 0.4\n',
    "analysis.dynamic: must be one of \"off\", \"auto\", \"on\", got true (a boolean)":
        BOX_SCENE + "[analysis]\ndynamic = true\n",
    "material.density: required when gravity = 0 and analysis.dynamic = \"on\"":
        BOX_SCENE.replace("[mesh]", "gravity = 0\n[mesh]") + '[analysis]\ndynamic = "on"\n',
    "water.increments: needs start_level":
        BOX_SCENE + "[water]\nlevel = 3.0\nincrements = 2\n",
    "cracks[0].water: water = true needs a [water] section":
        BOX_SCENE + "[[cracks]]\npoints = [[5, 5], [5, 3]]\nwater = true\n",
    "joints.friction_angle: must be a number >= 0 and < 90, got 90.0":
        BOX_SCENE + "[[cracks]]\npoints = [[5, 5], [5, 3]]\n[joints]\nfriction_angle = 90.0\n",
}


@pytest.mark.parametrize("message", list(BAD))
def test_bad_input_is_one_line_naming_file_and_key(tmp_path, message):
    (tmp_path / "bad.toml").write_text(BAD[message])
    done = run_cli(["bad.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines == [lines[0]] and lines[0].startswith("pmm: error: bad.toml: " + message)
    assert not (tmp_path / "out" / "summary.json").exists()


def test_bad_input_on_two_ranks_ends_both_with_status_2(tmp_path):
    """Under mpirun -n 2 the refusal is printed once, and the job ends with status 2 (a rank
    that ended otherwise would make mpirun report its status, or hang)."""
    message = "loads[0].segment: matches no boundary segment"
    (tmp_path / "bad.toml").write_text(BAD[message])
    done = run_pmm(["bad.toml", "--out", "out", "--quiet"], tmp_path, ranks=2, timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("pmm: error: bad.toml: " + message) == 1
    assert "Traceback" not in done.stderr + done.stdout


def test_pressure_on_a_whole_body_with_a_hole_is_hydrostatic(tmp_path):
    """`body` selects every edge of the boundary and of its hole: a pressure there gives the
    uniform stress -p in every piece (plane strain, the hole a slanted triangle), on a y
    roller whose free x motion, undriven, is removed with a warning naming it."""
    E_, nu, p = 2.0e8, 0.35, 7.0e4
    (tmp_path / "hyd.toml").write_text(f"""[scene]
name = "hyd"
gravity = 0
[mesh]
size = 0.25
origin = [0.013, 0.029]
[material]
young = {E_!r}
poisson = {nu!r}
[domain]
boundary = [[0.0, 0.0], [3.0, 0.0], [2.6, 2.5], [0.3, 2.0]]
holes = [[[1.0, 0.8], [1.8, 0.9], [1.4, 1.5]]]
[[loads]]
body = "domain"
pressure = {p!r}
[[supports]]
side = "bottom"
fix = "y"
[analysis]
dynamic = "off"
[[probes]]
name = "p"
point = [2.0, 1.8]
""")
    done = run_cli(["hyd.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["warnings"] == ["body 'domain' is free to move in x, and no load acts along it: "
                             "its mean motion is set to zero"]
    eps = -(1 + nu) * (1 - 2 * nu) * p / E_
    assert s["probes"]["p"][-1]["displacement"][1] == pytest.approx(eps * 1.8, rel=1e-7)
    pvd = (tmp_path / "out" / "hyd.pvd").read_text()
    m = meshio.read(tmp_path / "out" / re.findall(r'file="([^"]+)"', pvd)[-1])
    assert np.abs(np.concatenate(m.cell_data["stress"]) - [-p, -p, 0.0]).max() < 1e-4 * p
