"""python -m pmm.render OUTDIR: a tiny run's output gives three PNGs that show something."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from runner import ROOT, run_cli

pytest.importorskip("pyvista")
Image = pytest.importorskip("PIL.Image")

SCENE = """
[scene]
name = "tiny"
gravity = 9.81
[mesh]
size = 0.5
[material]
young = 71.82e6
poisson = 0.3
unit_weight = 23.6e3
tensile_strength = 11.97e3
[domain]
boundary = [[0, 0], [8, 0], [8, 3], [5, 3], [4.8, 6], [0, 6]]
[[cracks]]
points = [[3.8, 6.0], [3.8, 4.5]]
[water]
level = 6.0
start_level = 5.0
increments = 2
[fracture]
method = "interaction_integral"
growth_length = 0.6
max_events = 2
[joints]
friction_angle = 28.0
cohesion = 3.59e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "xy"
"""


def test_render_writes_pictures_that_are_not_blank(tmp_path):
    (tmp_path / "tiny.toml").write_text(SCENE)
    out = tmp_path / "out"
    res = run_cli(["tiny.toml", "--out", str(out)], cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    res = subprocess.run([sys.executable, "-m", "pmm.render", str(out)], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr[-2000:]
    for name in ("final", "evolution", "crack_path"):
        path = out / "images" / f"{name}.png"
        assert path.exists(), name
        img = np.asarray(Image.open(path).convert("RGB"), float)
        drawn = np.any(np.abs(img - 255.0) > 30, axis=2).mean()     # not background white
        assert drawn > 0.02, f"{name}.png is nearly blank ({drawn:.3f} drawn)"
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20, f"{name}.png has no colour map"


def test_render_usage():
    res = subprocess.run([sys.executable, "-m", "pmm.render"], capture_output=True, text=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 2 and "usage" in res.stderr
