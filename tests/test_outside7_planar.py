"""Outside checks, seventh pass: BENCHMARKS 14, Hoek & Bray's planar failure, without cohesion
and with the tension crack dry, half full and full, on a geometry no earlier pass used.

A 20 m slope, face 70 degrees, failure plane 35 degrees, a 6 m tension crack, written as one
crack cut through from the start (the tension crack, then the plane to the toe), rock of
26 kN/m^3 (E = 2e9, nu = 0.25), phi = 40, c = 0, water gamma_w = 9810 N/m^3 standing z_w deep
in the tension crack (`[water] level` = its foot + z_w; the drained exit takes the uplift
U = gamma_w z_w A / 2 along the plane). The factor of safety in summary.json against the
formula of BENCHMARKS 14, written out here: dry it is tan(phi) / tan(psi_p) = 1.1983 whatever
the weight; 3 m of water 1.0689; full (6 m) 0.9050, where the deformable model must find no
static equilibrium (exit 1, the mass sliding along the plane, (cos 35, -sin 35)). With
`exit = "standing"` the water stands down to the toe: U = gamma_w A (z_w + (H - z) / 2),
FS 0.4648 at z_w = 3 m. h = 1 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")

H, FACE, PLANE, Z, GAMMA, GAMMA_W, PHI = 20.0, 70.0, 35.0, 6.0, 2.6e4, 9810.0, 40.0
XB = -(H - Z) / np.tan(np.radians(PLANE))          # the tension crack's x; the toe at (0, 0)


def scene(zw: float) -> str:
    crest = -H / np.tan(np.radians(FACE))
    ring = [(-2.5 * H, -H / 2), (H, -H / 2), (H, 0.0), (0.0, 0.0), (crest, H), (-2.5 * H, H)]
    water = f"[water]\nlevel = {H - Z + zw!r}\n" if zw > 0 else ""
    return f"""[scene]
name = "hb7"
[mesh]
size = 1.0
origin = [0.0313, 0.0177]
[material]
young = 2.0e9
poisson = 0.25
unit_weight = {GAMMA!r}
[domain]
boundary = {toml_points(ring)}
[[cracks]]
points = [[{XB!r}, {H!r}], [{XB!r}, {H - Z!r}], [0.0, 0.0]]
{water}[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[joints]
friction_angle = {PHI!r}
[analysis]
dynamic = "off"
"""


def hoek_bray(zw: float, c: float = 0.0) -> float:
    """BENCHMARKS 14's FS."""
    pf, pp, ph = (np.radians(v) for v in (FACE, PLANE, PHI))
    A = (H - Z) / np.sin(pp)
    W = GAMMA * H**2 * ((1 - (Z / H) ** 2) / np.tan(pp) - 1 / np.tan(pf)) / 2
    U, V = GAMMA_W * zw * A / 2, GAMMA_W * zw**2 / 2
    return (c * A + (W * np.cos(pp) - U - V * np.sin(pp)) * np.tan(ph)) / (
        W * np.sin(pp) + V * np.cos(pp))


@pytest.mark.parametrize("zw, fs", [(0.0, 1.1983), (3.0, 1.0689)])
def test_planar_mass_without_cohesion_stands(tmp_path, zw, fs):
    """Dry and 3 m of water: the factor of the formula to 1e-6, the mass stands."""
    assert hoek_bray(zw) == pytest.approx(fs, abs=1e-4)
    s = run_scene(tmp_path, scene(zw), "hb7")
    assert s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] == pytest.approx(hoek_bray(zw), rel=1e-6)


def test_planar_mass_with_a_full_tension_crack_slides(tmp_path):
    """The tension crack full (z_w = z = 6 m): FS 0.9050, no static equilibrium."""
    assert hoek_bray(Z) == pytest.approx(0.9050, abs=1e-4)
    s = run_scene(tmp_path, scene(Z), "full", status=1)
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]
    assert s["static"]["factor_of_safety"] == pytest.approx(hoek_bray(Z), rel=1e-6)
    a = np.radians(PLANE)
    assert f"slides along ({np.cos(a):.4f}, {-np.sin(a):.4f})" in s["error"]


def test_standing_water_down_to_the_toe(tmp_path):
    """`exit = "standing"`: the water keeps standing at its level on every face down to the
    toe, so the uplift on the plane is the hydrostatic pressure integrated along it,
    U = gamma_w A (z_w + (H - z) / 2), instead of the drained gamma_w z_w A / 2: at z_w = 3 m
    FS = 0.4648 (drained 1.0689), no static equilibrium. Measured 0.46475374 of
    0.46475374 (2e-9)."""
    pp, ph = np.radians(PLANE), np.radians(PHI)
    A = (H - Z) / np.sin(pp)
    W = GAMMA * H**2 * ((1 - (Z / H) ** 2) / np.tan(pp) - 1 / np.tan(np.radians(FACE))) / 2
    zw = 3.0
    U, V = GAMMA_W * A * (zw + (H - Z) / 2), GAMMA_W * zw**2 / 2
    fs = (W * np.cos(pp) - U - V * np.sin(pp)) * np.tan(ph) / (W * np.sin(pp) + V * np.cos(pp))
    assert fs == pytest.approx(0.4648, abs=1e-4)
    text = scene(zw).replace("[water]\n", '[water]\nexit = "standing"\n')
    s = run_scene(tmp_path, text, "standing", status=1)
    assert "no static equilibrium" in s["error"]
    assert s["static"]["factor_of_safety"] == pytest.approx(fs, rel=1e-6)
