"""Warnings that say what to change: the short-ring warning names the limit that binds (a crack
short for the mesh asks for a finer mesh, a short last segment for a longer growth step), and
[water] that no crack takes is said to load nothing."""

import json

from runner import BOX_SCENE, run_cli

SHORT = BOX_SCENE.replace("unit_weight = 2.0e4", "unit_weight = 2.0e4\ntensile_strength = 1.0e9") + """
[[cracks]]
points = [[5.0, 5.0], [5.0, 3.0]]
pressure = 1.0e3
[fracture]
[analysis]
dynamic = "off"
"""


def test_a_short_crack_asks_for_a_finer_mesh(tmp_path):
    (tmp_path / "s.toml").write_text(SHORT)
    run_cli(["s.toml", "--out", "out"], tmp_path)
    warnings = json.loads((tmp_path / "out" / "summary.json").read_text())["warnings"]
    ring = [w for w in warnings if "K from a ring" in w]
    assert ring, warnings
    assert "the crack is short for the mesh: a mesh.size of at most 0.64 m" in ring[0]
    assert "growth_length" not in ring[0]


def test_water_without_a_wet_crack_is_said_to_load_nothing(tmp_path):
    (tmp_path / "w.toml").write_text(BOX_SCENE + "[water]\nlevel = 4.0\n")
    done = run_cli(["w.toml", "--out", "out"], tmp_path)
    assert done.returncode == 0
    warnings = json.loads((tmp_path / "out" / "summary.json").read_text())["warnings"]
    assert any("[water]: no crack takes the water" in w for w in warnings), warnings
