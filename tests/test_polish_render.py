"""The frames of evolution.png share one displacement scale and one view: in a run whose upper
part is pulled off a fixed lower part, the fixed bottom is drawn on the same pixel row in every
frame while the top rises; frames say their step or time and the scale."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from runner import ROOT, run_cli
from test_dynamics import strip_scene

pv = pytest.importorskip("pyvista")
Image = pytest.importorskip("PIL.Image")

from pmm.render import frame_label, view_bounds  # noqa: E402


def test_frame_labels_and_bounds_of_every_frame():
    assert frame_label(3.0, None) == "static step 3"
    assert frame_label(2.0, 3.0) == "static step 2"
    assert frame_label(3.24, 3.0) == "t = 0.24 s"
    a = pv.PolyData(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]))
    a.point_data["displacement"] = np.zeros((2, 3))
    b = a.copy()
    b.point_data["displacement"] = np.array([[0.0, 0.0, 0.0], [0.5, 2.0, 0.0]])
    # every frame, deformed by the one scale (x 2 here), and the undeformed one
    np.testing.assert_allclose(view_bounds([a, b], 2.0), [0.0, 2.0, 0.0, 5.0])


def test_evolution_frames_share_one_view(tmp_path):
    """The strip of test_dynamics cut across, its upper part pulled up by 0.16 m in 0.1 s."""
    (tmp_path / "strip.toml").write_text(strip_scene(0.1).replace("every = 25", "every = 5")
                                        .replace("size = 0.1", "size = 0.2"))
    res = run_cli(["strip.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    res = subprocess.run([sys.executable, "-m", "pmm.render", "out"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr[-2000:]
    img = np.asarray(Image.open(tmp_path / "out" / "images" / "evolution.png").convert("RGB"),
                     float)
    drawn = np.any(np.abs(img - 255.0) > 60, axis=2)
    width = 450
    frames = img.shape[1] // width
    assert frames == 4
    bottom, top = [], []
    for j in range(frames):
        # the middle of the frame: the strip, not the label (top left) or the colour bar
        cols = drawn[40:, j * width + int(0.2 * width):j * width + int(0.7 * width)]
        rows = np.flatnonzero(cols.any(axis=1))
        bottom.append(rows.max())
        top.append(rows.min())
    assert max(bottom) - min(bottom) <= 1, bottom         # the fixed base stays put
    assert top[-1] < top[0] - 5, top                       # the pulled part rises
