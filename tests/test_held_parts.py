"""A crack that cuts a body into parts each standing on a fixed support leaves no free mass:
no factor of safety (it was 0, from a path without a sliding segment)."""

import json

from runner import BOX_SCENE, run_cli

CUT = BOX_SCENE.replace("unit_weight = 2.0e4", "unit_weight = 2.0e4\ntensile_strength = 1.0") + """
[[cracks]]
points = [[5.0, 5.0], [5.0, 3.0]]
[fracture]
growth_length = 3.0
[joints]
friction_angle = 30.0
cohesion = 0.0
[analysis]
dynamic = "off"
"""


def test_parts_on_the_fixed_base_have_no_factor_of_safety(tmp_path):
    (tmp_path / "cut.toml").write_text(CUT)
    done = run_cli(["cut.toml", "--out", "out"], tmp_path)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["static"].get("separated"), done.stdout + done.stderr
    assert summary["static"]["factor_of_safety"] is None
    assert "held by supports" in done.stdout + done.stderr
