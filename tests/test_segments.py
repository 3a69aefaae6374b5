"""Loads and supports on a segment act on exactly that part of a boundary edge, wherever the
grid cuts it and however short the segment is."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.discretize import discretize
from pmm.fem.tractions import edge_load, pressure_load
from pmm.problem import problem_from_scene
from pmm.scene import parse_scene

SCENE = """
[scene]
name = "seg"
gravity = 0
[mesh]
size = 0.5
origin = [{ox}, {oy}]
[material]
young = 1.0e7
poisson = 0.3
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]
[[supports]]
side = "bottom"
[[loads]]
segment = [[{a}, 5], [{b}, 5]]
pressure = 1.0e5
[[loads]]
segment = [[10, {a2}], [10, {b2}]]
traction = [3.0e4, -2.0e4]
"""


def resultants(ox, oy, a, b, a2, b2):
    scene = parse_scene(__import__("tomllib").loads(
        SCENE.format(ox=ox, oy=oy, a=a, b=b, a2=a2, b2=b2)))
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    tri = disc.pieces.tri
    top, side = disc.loads
    f_top = pressure_load(disc.grid, tri, top, lambda x: np.full(len(x), 1.0e5))
    f_side = edge_load(disc.grid, tri, side, lambda x: np.broadcast_to([3.0e4, -2.0e4], x.shape))
    # the shape functions of a piece sum to one: the entries add up to the resultant
    return (np.array([f_top[:, 0::2].sum(), f_top[:, 1::2].sum()]),
            np.array([f_side[:, 0::2].sum(), f_side[:, 1::2].sum()]), top, side)


@pytest.mark.parametrize("ox,oy", [(0.0, 0.0), (0.137, 0.05), (0.31, -0.2), (-0.0777, 0.4)])
@pytest.mark.parametrize("a,b,a2,b2", [(4, 6, 1, 3), (4.1, 5.93, 0.77, 4.31),
                                       (3.26, 3.31, 2.0, 2.01), (0, 10, 0, 5)])
def test_resultant_exact_for_any_grid_and_ends(ox, oy, a, b, a2, b2):
    top, side, e_top, e_side = resultants(ox, oy, a, b, a2, b2)
    p_len, t_len = b - a, b2 - a2
    assert np.allclose(top, [0.0, -1.0e5 * p_len], rtol=1e-13, atol=1e-8)
    assert np.allclose(side, [3.0e4 * t_len, -2.0e4 * t_len], rtol=1e-13, atol=1e-8)
    # the Gauss points lie on the selected part only
    assert e_top.xy[..., 0].min() >= a - 1e-12 and e_top.xy[..., 0].max() <= b + 1e-12
    assert e_side.xy[..., 1].min() >= a2 - 1e-12 and e_side.xy[..., 1].max() <= b2 + 1e-12
    assert np.allclose(e_top.length.sum(), p_len, rtol=1e-14)


def test_segment_shorter_than_a_piece_edge_moves_the_body(solve):
    scene = parse_scene(__import__("tomllib").loads(
        SCENE.format(ox=0.1, oy=0.0, a=4.2, b=4.25, a2=1, b2=1.02)))
    problem = problem_from_scene(scene)
    s = solve(problem)
    assert np.isclose(s.disc.loads[0].length.sum(), 0.05, rtol=1e-14)   # piece edges: ~0.25
    u = s.u_at([[4.225, 5.0 - 1e-9]])
    assert u[0, 1] < -1e-5      # 5 kN/m on 5 cm, E = 10 MPa: the top moves down


def test_short_support_holds_the_body(solve):
    """A 0.3 m support with h = 0.5 is the only thing holding a block under its weight."""
    text = SCENE.format(ox=0.0, oy=0.0, a=4, b=6, a2=1, b2=3)
    text = text.replace('side = "bottom"', "segment = [[4.1, 0], [4.4, 0]]")
    problem = problem_from_scene(parse_scene(__import__("tomllib").loads(text)))
    s = solve(problem)
    sup = s.disc.supports[0]
    assert np.isclose(sup.length.sum(), 0.3, rtol=1e-14)
    assert sup.xy[..., 0].min() >= 4.1 - 1e-12 and sup.xy[..., 0].max() <= 4.4 + 1e-12
    on = s.u_at([[4.15, 1e-9], [4.25, 1e-9], [4.35, 1e-9]])
    far = s.u_at([[5.0, 5.0 - 1e-9], [9.9, 2.5]])
    assert np.all(np.isfinite(far)) and np.abs(far).max() > 1e-4
    assert np.abs(on).max() < 0.05 * np.abs(far).max()


CLI_SCENE = """
[scene]
name = "seg"
gravity = 0
[mesh]
size = 0.5
origin = [0.13, 0.07]
[material]
young = 1.0e7
poisson = 0.3
[domain]
boundary = BOUNDARY
[[supports]]
SUPPORT
[[loads]]
segment = [[A, 5], [B, 5]]
pressure = 1.0e5
[[probes]]
name = "mid"
point = [5.0, 5.0]
[[probes]]
name = "corner"
point = [10.0, 5.0]
"""


def _cli(tmp_path, name, boundary, a, b, support='side = "bottom"'):
    from runner import run_cli

    text = (CLI_SCENE.replace("BOUNDARY", boundary).replace("SUPPORT", support)
            .replace("A, 5", f"{a}, 5").replace("B, 5", f"{b}, 5"))
    (tmp_path / f"{name}.toml").write_text(text)
    r = run_cli([str(tmp_path / f"{name}.toml"), "--out", str(tmp_path / name), "--quiet"],
                tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    import json
    probes = json.loads((tmp_path / name / "summary.json").read_text())["probes"]
    return {k: np.array(v[-1]["displacement"]) for k, v in probes.items()}


def test_command_line_segment_equals_ring_vertices_at_its_ends(tmp_path):
    """The issue's case: a pressure on [[4, 5], [6, 5]] of a top edge from x = 0 to 10 gives the
    answer of a ring with vertices at 4 and 6 (before: 177 of 200 kN/m, 11% lost)."""
    plain = _cli(tmp_path, "plain", "[[0, 0], [10, 0], [10, 5], [0, 5]]", 4, 6)
    split = _cli(tmp_path, "split", "[[0, 0], [10, 0], [10, 5], [6, 5], [4, 5], [0, 5]]", 4, 6)
    for k in plain:
        assert np.allclose(plain[k], split[k], rtol=1e-9, atol=1e-12 * np.abs(split[k]).max())
    assert plain["mid"][1] < 0


def test_command_line_short_segments_act(tmp_path):
    """A load segment shorter than a piece edge moves the top; a 0.3 m support with h = 0.5 is
    enough to hold the block (before: displacement 0; and a support with no effect)."""
    u = _cli(tmp_path, "short", "[[0, 0], [10, 0], [10, 5], [0, 5]]", 4.2, 4.25,
             support="segment = [[4.1, 0], [4.4, 0]]")
    assert u["mid"][1] < -1e-6 and np.all(np.isfinite(u["corner"]))
    assert np.abs(u["corner"]).max() < 1.0
