"""Outside checks, fifth pass: a static answer is a proven equilibrium.

The contact forces of the crack-face series (sigma_n and tau times each point's segment) must
balance the weight of what they hold, forces and moment, and a joint strength that cannot
carry the weight must not come back as "completed":

- a block on a 25 degree incline (phi 35): N = W cos a, T = W sin a, the centre of pressure
  (d / 2) tan a downhill of the base's middle;
- a block glued to the side of a fixed wall by cohesion (phi 0) and tensile strength: the
  shear carries W, the normal forces sum to 0 and their couple is W b / 2; at c = 1.05 W / L
  it stands (the slipping points keep c), at 0.94 W / L no equilibrium exists;
- a block hanging under a fixed slab by the interface's tensile strength alone: the tension
  carries W; at 0.9 W / L it falls (the brittle interface unzips from its corners: measured
  to fail at 1.2 W / L too, to hold at 2 W / L).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from runner import run_cli, run_pmm, run_scene, toml_points

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

GAMMA = 2.0e4


def faces(out: Path, name: str):
    """The last step of the crack-face series of ``name``: midpoints, unit directions and
    lengths of the contact segments, and their cell data (every rank's piece)."""
    series = out / f"{name}_cracks.pvd"
    step = out / re.findall(r'file="([^"]+)"', series.read_text())[-1]
    files = ([step.parent / n for n in re.findall(r'Source="([^"]+)"', step.read_text())]
             if step.suffix == ".pvtu" else [step])
    mids, dirs, lengths, data = [], [], [], {}
    for f in files:
        m = meshio.read(f)
        seg = np.concatenate([c.data for c in m.cells])
        d = m.points[seg[:, 1], :2] - m.points[seg[:, 0], :2]
        length = np.linalg.norm(d, axis=1)
        mids.append(m.points[seg, :2].mean(axis=1))
        dirs.append(d / length[:, None])
        lengths.append(length)
        for k, v in m.cell_data.items():
            data.setdefault(k, []).append(np.concatenate([np.ravel(a) for a in v]))
    return (np.concatenate(mids), np.concatenate(dirs), np.concatenate(lengths),
            {k: np.concatenate(v) for k, v in data.items()})


def two_bodies(name: str, origin: str, fixed: str, fixed_ring: str, block_ring: str) -> str:
    """The scene's head: one elastic material (E 5e7, nu 0.25, GAMMA), the body ``fixed`` and a
    body "block" (their boundaries as TOML), h = 0.1."""
    return f"""[scene]
name = "{name}"
[mesh]
size = 0.1
origin = {origin}
[material]
young = 5.0e7
poisson = 0.25
unit_weight = {GAMMA!r}
[[bodies]]
name = "{fixed}"
boundary = {fixed_ring}
[[bodies]]
name = "block"
boundary = {block_ring}
"""


def incline(alpha: float = 25.0, phi: float = 35.0, b: float = 0.8, d: float = 0.4,
            s0: float = 0.6) -> str:
    """A fixed slab 2.4 m along the incline, 0.4 m thick; on it the block b x d from s0."""
    a = np.radians(alpha)
    e, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    slab = [(0, 0), 2.4 * e, 2.4 * e - 0.4 * n, -0.4 * n]
    block = [s0 * e, (s0 + b) * e, (s0 + b) * e + d * n, s0 * e + d * n]
    head = two_bodies("inc", "[0.0131, 0.0217]", "slab", toml_points(slab), toml_points(block))
    return head + f"""[joints]
friction_angle = {phi!r}
[[supports]]
body = "slab"
[analysis]
dynamic = "off"
"""


def test_a_block_on_an_incline_is_held_by_forces_that_balance_its_weight(tmp_path):
    """Measured: N, T and the centre of pressure to 1e-9 of W."""
    alpha, b, d, s0 = 25.0, 0.8, 0.4, 0.6
    s = run_scene(tmp_path, incline(alpha, 35.0, b, d, s0), "inc")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    mid, direction, length, data = faces(tmp_path / "out_inc", "inc")
    a = np.radians(alpha)
    e = np.array([np.cos(a), np.sin(a)])
    assert np.allclose(np.abs(direction @ e), 1.0)            # every segment along the slope
    W = GAMMA * b * d
    N = float((data["sigma_n"] * length).sum())
    T = float((data["tau"] * length).sum())
    assert N == pytest.approx(W * np.cos(a), rel=1e-6)
    assert abs(T) == pytest.approx(W * np.sin(a), rel=1e-6)
    s_mid = s0 + b / 2                                         # the base's middle along e
    centre = float(((mid @ e - s_mid) * data["sigma_n"] * length).sum()) / N
    assert centre == pytest.approx(-0.5 * d * np.tan(a), rel=1e-4)


def wall(cohesion: float, tensile: float = 1.0e5) -> str:
    """A 0.4 m x 1 m block against the right side of a fixed wall, phi = 0."""
    head = two_bodies("wall", "[0.013, 0.021]", "wall",
                      "[[-0.3, -0.5], [0, -0.5], [0, 1.5], [-0.3, 1.5]]",
                      "[[0, 0], [0.4, 0], [0.4, 1], [0, 1]]")
    return head + f"""[joints]
tensile_strength = {tensile!r}
cohesion = {cohesion!r}
[[supports]]
body = "wall"
[analysis]
dynamic = "off"
"""


WALL_W = GAMMA * 0.4 * 1.0          # 8000 N/m over L = 1 m


@pytest.mark.parametrize("cohesion", [1.25 * WALL_W, 1.05 * WALL_W])
def test_a_block_glued_to_a_wall_carries_its_weight_in_shear(tmp_path, cohesion):
    """sum tau L = W, sum sigma_n L = 0, sum y sigma_n L = -W b / 2 (the couple of the
    weight's lever arm, tension at the top); at 1.05 most points slip at c."""
    s = run_scene(tmp_path, wall(cohesion), "wall")
    assert s["status"] == "completed"
    mid, direction, length, data = faces(tmp_path / "out_wall", "wall")
    assert np.allclose(mid[:, 0], 0.0) and np.allclose(np.abs(direction[:, 1]), 1.0)
    assert abs((data["tau"] * length).sum()) == pytest.approx(WALL_W, rel=1e-8)
    assert abs((data["sigma_n"] * length).sum()) < 1e-8 * WALL_W
    assert (mid[:, 1] * data["sigma_n"] * length).sum() == pytest.approx(-WALL_W * 0.2,
                                                                         rel=1e-6)
    assert np.all(np.abs(data["tau"]) <= cohesion * (1 + 1e-9))


def test_a_block_glued_by_too_little_cohesion_has_no_static_answer(tmp_path):
    """c L = 0.94 W: exit 1, failed, "no static equilibrium", the block free in y."""
    s = run_scene(tmp_path, wall(0.94 * WALL_W), "weak", status=1)
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]
    assert "'block'" in s["error"] and "-y" in s["error"]


def hanging(tensile: float) -> str:
    """A 1 m x 0.5 m block under a fixed slab 2 m wide, held by tension only (c = phi = 0)."""
    head = two_bodies("hang", "[0.013, 0.021]", "ceiling",
                      "[[-0.5, 0.5], [1.5, 0.5], [1.5, 0.8], [-0.5, 0.8]]",
                      "[[0, 0], [1, 0], [1, 0.5], [0, 0.5]]")
    return head + f"""[joints]
tensile_strength = {tensile!r}
[[supports]]
body = "ceiling"
[analysis]
dynamic = "off"
"""


HANG_W = GAMMA * 0.5 * 1.0


def test_a_hanging_block_is_held_by_the_interface_s_tension(tmp_path):
    """Strength 3 W / L: completed, sum sigma_n L = -W, no shear (phi = c = 0), the
    undriven sliding in x named in a warning; strength 0.9 W / L: exit 1."""
    s = run_scene(tmp_path, hanging(3 * HANG_W), "held")
    assert s["status"] == "completed"
    assert any("free to move in x" in w for w in s["warnings"])
    _, _, length, data = faces(tmp_path / "out_held", "hang")
    assert (data["sigma_n"] * length).sum() == pytest.approx(-HANG_W, rel=1e-8)
    assert np.all(data["sigma_n"] >= -3 * HANG_W * (1 + 1e-9))
    assert np.all(data["tau"] == 0.0)
    s = run_scene(tmp_path, hanging(0.9 * HANG_W), "falls", status=1)
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]


def test_the_glued_block_on_two_ranks_is_the_same_equilibrium(tmp_path):
    """mpirun -n 2: the same contact states and forces, each point once over the pieces."""
    (tmp_path / "w.toml").write_text(wall(1.05 * WALL_W))
    one = run_cli(["w.toml", "--out", "one", "--quiet"], tmp_path)
    two = run_pmm(["w.toml", "--out", "two", "--quiet"], tmp_path, ranks=2)
    assert one.returncode == 0 and two.returncode == 0, two.stderr[-2000:]
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s2["ranks"] == 2 and s2["contact"] == s1["contact"]
    m1, _, l1, d1 = faces(tmp_path / "one", "wall")
    m2, _, l2, d2 = faces(tmp_path / "two", "wall")
    o1, o2 = np.lexsort((l1, m1[:, 1])), np.lexsort((l2, m2[:, 1]))
    assert np.allclose(m1[o1], m2[o2]) and np.allclose(l1[o1], l2[o2])
    for k in ("sigma_n", "tau"):
        assert np.allclose(d1[k][o1], d2[k][o2], rtol=1e-7, atol=1e-6 * WALL_W)


def pushed(q: float) -> str:
    """A 2 m x 0.5 m block (W = 20 kN/m) on a fixed base, phi = 30, its left side pushed by
    the pressure q (F = 0.5 q), low enough on the wide block not to topple it."""
    head = two_bodies("push", "[0.013, 0.021]", "base", "[[-1, -0.4], [3, -0.4], [3, 0], [-1, 0]]",
                      "[[0, 0], [2, 0], [2, 0.5], [0, 0.5]]")
    return head + f"""[joints]
friction_angle = 30.0
[[supports]]
body = "base"
[[loads]]
segment = [[0, 0], [0, 0.5]]
pressure = {q!r}
[analysis]
dynamic = "off"
"""


PUSH_W = GAMMA * 2.0 * 0.5


def test_a_block_pushed_below_its_friction_stands_and_above_has_no_static_answer(tmp_path):
    """F = 0.95 W tan 30: completed, the base carries N = W and T = F, the normal
    resultant's line of action where the moment of F (at 0.25 m) and W balance; F = 1.05 W
    tan 30: exit 1, no static equilibrium, the block pushed towards +x."""
    F = 0.95 * PUSH_W * np.tan(np.radians(30.0))
    s = run_scene(tmp_path, pushed(F / 0.5), "holds")
    assert s["status"] == "completed"
    mid, _, length, data = faces(tmp_path / "out_holds", "push")
    assert (data["sigma_n"] * length).sum() == pytest.approx(PUSH_W, rel=1e-6)
    assert abs((data["tau"] * length).sum()) == pytest.approx(F, rel=1e-6)
    # about the base's middle (1, 0): W has no arm, F at height 0.25 pushing +x turns it
    # clockwise, so the normal force sits downstream by F 0.25 / W
    centre = float(((mid[:, 0] - 1.0) * data["sigma_n"] * length).sum()) / PUSH_W
    assert centre == pytest.approx(F * 0.25 / PUSH_W, rel=1e-4)
    F = 1.05 * PUSH_W * np.tan(np.radians(30.0))
    s = run_scene(tmp_path, pushed(F / 0.5), "slides", status=1)
    assert "no static equilibrium" in s["error"] and "'block'" in s["error"]
