"""Outside checks, eighth pass: a frictionless wedge held in an asymmetric notch, and pushed out
of it, from SCENE.md and docs/scene.md alone (two bodies, `[joints]`, a `segment` load, the
crack-face series' `sigma_n`, `tau` and `state`).

A fixed rock base (4 m x 2 m, E = 5e9) with a V notch 0.5 m deep in its top, its left face at
a1 = 30 degrees and its right face at a2 = 60 degrees from the horizontal (apex at (2, 1.5)); in
it a block (E = 5e7, 22 kN/m^3) that fills the notch and stands 0.6 m above the base's top,
its weight W = 21 592.9 N/m. No friction (`friction_angle = 0`), no cohesion: only the normal
forces of the two faces hold it. By statics (the face normals (sin a1, cos a1) and
(-sin a2, cos a2)), under a horizontal push P on the block's left side:

    N1 = (W sin a2 - P cos a2) / sin(a1 + a2),   N2 = (W sin a1 + P cos a1) / sin(a1 + a2)

so with P = 0: N1 = 0.8660 W, N2 = 0.5 W; with P = 0.5 W: 0.6160 W and 0.9330 W. N1 reaches 0 at
P = W tan a2 = 1.732 W: beyond it the block slides up the right face, along (cos a2, sin a2),
and no static equilibrium exists.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

A1, A2, DEPTH, TOP = 30.0, 60.0, 0.5, 0.6
XL = 2.0 - DEPTH / math.tan(math.radians(A1))
XR = 2.0 + DEPTH / math.tan(math.radians(A2))
YA = 2.0 - DEPTH
#: the block's weight per m: the notch's triangle and the rectangle above it
W = 2.2e4 * ((XR - XL) * DEPTH / 2 + (XR - XL) * TOP)


def notch(push: float) -> str:
    """The scene with a push of ``push`` x W on the block's left side."""
    load = "" if push == 0.0 else f"""[[loads]]
segment = [[{XL!r}, 2.0], [{XL!r}, {2.0 + TOP!r}]]
traction = [{push * W / TOP!r}, 0.0]
"""
    return f"""[scene]
name = "notch8"
[mesh]
size = 0.05
origin = [0.0137, 0.0213]
[materials.rock]
young = 5.0e9
poisson = 0.25
unit_weight = 2.6e4
[materials.block]
young = 5.0e7
poisson = 0.3
unit_weight = 2.2e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[0, 0], [4, 0], [4, 2], [{XR!r}, 2], [2, {YA!r}], [{XL!r}, 2], [0, 2]]
[[bodies]]
name = "block"
material = "block"
boundary = [[2, {YA!r}], [{XR!r}, 2], [{XR!r}, {2.0 + TOP!r}], [{XL!r}, {2.0 + TOP!r}], [{XL!r}, 2]]
[[supports]]
body = "base"
{load}[joints]
friction_angle = 0.0
[analysis]
dynamic = "off"
"""


def by_hand(push: float) -> tuple[float, float]:
    a1, a2 = math.radians(A1), math.radians(A2)
    P = push * W
    return ((W * math.sin(a2) - P * math.cos(a2)) / math.sin(a1 + a2),
            (W * math.sin(a1) + P * math.cos(a1)) / math.sin(a1 + a2))


def faces(out: Path) -> dict[str, dict[str, float]]:
    """Per face of the notch (left, right): the normal and shear force and the point states."""
    f = sorted((out / "notch8_cracks").glob("*.vtu"))[-1]
    m = meshio.read(f)
    cd = {k: np.concatenate(v) for k, v in m.cell_data.items()}
    cd = {k: v[:, 0] if v.ndim == 2 else v for k, v in cd.items()}
    segs = np.array([m.points[c][:, :2] for block in m.cells for c in block.data])
    mid, length = segs.mean(axis=1), np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1)
    got = {}
    for name, sel in (("left", mid[:, 0] < 2.0), ("right", mid[:, 0] >= 2.0)):
        got[name] = {"N": float((cd["sigma_n"][sel] * length[sel]).sum()),
                     "T": float(np.abs(cd["tau"][sel] * length[sel]).sum()),
                     "length": float(length[sel].sum()),
                     "stick": int((cd["state"][sel] == 1).sum())}
    return got


@pytest.mark.parametrize("push", [0.0, 0.5])
def test_a_frictionless_wedge_is_held_by_the_normal_forces_of_statics(tmp_path, push):
    """Measured: N1 = 18 700.000 and N2 = 10 796.450 N/m (by hand 18 700.000, 10 796.450) with
    no push, 0.61603 W and 0.93301 W with P = 0.5 W, each to 1e-12 of W; no shear, no point
    sticking (the slipping points carry tau = 0); 2 and 6 of the 184 and 96 points open."""
    s = run_scene(tmp_path, notch(push), "notch8")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    got = faces(tmp_path / "out_notch8")
    n1, n2 = by_hand(push)
    assert got["left"]["length"] == pytest.approx(DEPTH / math.sin(math.radians(A1)), rel=1e-9)
    assert got["right"]["length"] == pytest.approx(DEPTH / math.sin(math.radians(A2)), rel=1e-9)
    assert got["left"]["N"] == pytest.approx(n1, rel=1e-6)
    assert got["right"]["N"] == pytest.approx(n2, rel=1e-6)
    for face in got.values():
        assert face["T"] < 1e-9 * W and face["stick"] == 0


def test_a_wedge_pushed_beyond_w_tan_a2_slides_up_the_steeper_face(tmp_path):
    """P = 1.9 W > W tan 60 = 1.732 W: exit 1, no static equilibrium, the block sliding along
    (cos 60, sin 60) (measured: "body 'block' slides along (0.5, 0.866)")."""
    s = run_scene(tmp_path, notch(1.9), "notch8", status=1)
    assert s["status"] == "failed"
    assert "no static equilibrium" in s["error"]
    assert "body 'block' slides along (0.5, 0.866)" in s["error"]
