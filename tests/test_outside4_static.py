"""Outside checks, fourth pass: the static stage on scenes unlike the slope, and at the scales
of a laboratory specimen (mm, MPa) and of a mountain (km).

Blocks stacked under gravity with a mesh size that divides none of their sizes (stresses and
settlement by hand, the penalty's jumps included); the same at 0.05 m and 20 MPa and at 2 km;
a crack along a grid line from one boundary vertex to another (the block above holds at
phi > 60 degrees, not below); a pressurised crack lying on a grid row with its tip on a node;
a water-filled crack through a block that ends on the body below it (the halves hold by the
friction on that body); water in a crack that does not reach the surface (K at both tips
from the linear pressure); two cracks crossing, and one ending on another; supports on a slanted side and a body thinner
than a hundredth of the mesh size (patch tests).
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene as run, toml_points as xy
from test_outside import griffith_half_scene

pytest.importorskip("petsc4py")

R3 = np.sqrt(3.0)
GW = 9810.0


# -- stacked blocks ------------------------------------------------------------------------------

def stacked(layers, width, h, origin=(0.013, 0.007), top_pressure=0.0, name="stack") -> str:
    """Blocks stacked on each other, layers = [(thickness, E, nu, unit weight)] from the
    bottom, on rollers at both sides and the bottom block on rollers at its base, their
    interfaces frictionless; a probe at a third of the width and mid-height of each."""
    mats, bodies, probes = [], [], []
    y = 0.0
    for k, (t, E, nu, g) in enumerate(layers):
        mats.append(f"[materials.m{k}]\nyoung = {E!r}\npoisson = {nu!r}\nunit_weight = {g!r}\n")
        bodies.append(f'[[bodies]]\nname = "b{k}"\nmaterial = "m{k}"\nboundary = '
                      f'{xy([(0, y), (width, y), (width, y + t), (0, y + t)])}\n')
        probes.append(f'[[probes]]\nname = "p{k}"\npoint = [{width / 3!r}, {y + t / 2!r}]\n')
        y += t
    load = f'[[loads]]\nside = "top"\npressure = {top_pressure!r}\n' if top_pressure else ""
    return f"""[scene]
name = "{name}"
[mesh]
size = {h!r}
origin = [{origin[0]!r}, {origin[1]!r}]
{''.join(mats)}
{''.join(bodies)}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
{load}
[analysis]
dynamic = "off"
{''.join(probes)}
"""


def stacked_exact(layers, h, top_pressure=0.0):
    """Per layer (sigma_yy, sigma_xx, u_y) at its mid-height: sigma_yy the weight above and
    the pressure, sigma_xx = nu / (1 - nu) sigma_yy (confined), u_y the integral of
    sigma_yy / M from the base plus each interface's penetration sigma / k_n (k_n = 100 x the
    softer E / h)."""
    out, u, above = [], 0.0, top_pressure + sum(t * g for t, _, _, g in layers)
    for k, (t, E, nu, g) in enumerate(layers):
        M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
        if k:
            u -= above / (100 * min(E, layers[k - 1][1]) / h)
        mid = above - g * t / 2                       # compression at mid-height
        u -= (above + mid) / 2 * (t / 2) / M          # from the layer's base to its middle
        out.append((-mid, -nu / (1 - nu) * mid, u))
        u -= (mid + above - g * t) / 2 * (t / 2) / M
        above -= g * t
    return out


CASES = {
    # name: layers, width, h, origin, top pressure; the tolerances of u_y and the stresses
    "metres": ([(1.1, 1.0e8, 0.25, 2.2e4), (0.9, 3.0e7, 0.3, 1.8e4), (0.7, 6.0e7, 0.2, 2.6e4)],
               1.3, 0.37, (0.013, 0.007), 0.0, 1e-2),
    "millimetres": ([(0.04, 30e9, 0.2, 2.4e4), (0.03, 40e9, 0.25, 2.6e4),
                     (0.05, 30e9, 0.2, 2.4e4)], 0.05, 0.0073, (0.0013, 0.0007), 20e6, 1e-4),
    "kilometres": ([(700.0, 30e9, 0.25, 2.6e4), (500.0, 10e9, 0.3, 2.2e4),
                    (800.0, 20e9, 0.2, 2.4e4)], 400.0, 90.0, (13.0, 7.0), 0.0, 3e-3),
}


@pytest.mark.parametrize("case", list(CASES))
def test_stacked_blocks_by_hand(tmp_path, case):
    """Three blocks of three materials stacked on rollers, h dividing none of their sizes.
    metres (h = 0.37 on 1.1, 0.9, 0.7 and 1.3 wide): u_y at mid-height -0.74, -0.37, -0.35 %;
    millimetres (0.05 m wide, 20 MPa on top, E = 30-40 GPa, h = 7.3 mm): sigma_yy within
    1.2e-4 %, u_y within 1e-7 relative; kilometres (2 km of rock, 400 m wide, h = 90 m):
    u_y -0.1, -0.02, -0.04 %. The probe's stress is its piece's, constant over a triangle: it
    is within gamma x h of the exact value at the probe."""
    layers, width, h, origin, p, tol = CASES[case]
    s = run(tmp_path, stacked(layers, width, h, origin, p), case)
    assert s["status"] == "completed" and s["bodies"] == 3
    assert s["contact"]["open"] == 0                     # every interface point carries
    for k, (syy, sxx, uy) in enumerate(stacked_exact(layers, h, p)):
        rec = s["probes"][f"p{k}"][-1]
        assert rec["displacement"][1] == pytest.approx(uy, rel=tol)
        assert abs(rec["displacement"][0]) < 1e-3 * abs(uy)      # rollers held weakly
        gamma = layers[k][3]
        slack = gamma * h + 1e-6 * abs(syy)
        assert abs(rec["stress"][1] - syy) < slack
        assert abs(rec["stress"][0] - sxx) < slack
        assert abs(rec["stress"][2]) < 0.05 * slack


# -- a crack on a grid line, from boundary vertex to boundary vertex ------------------------------

def diagonal(phi: float, origin=(0.0, 0.0)) -> str:
    """A 1 x sqrt(3) block cut corner to corner by a crack at 60 degrees: with the grid's
    origin at (0, 0) the crack runs along the grid's slanted lines, node to node, from one
    vertex of the boundary to the opposite one; the base fixed, the upper part on the crack."""
    return f"""[scene]
name = "diag"
[mesh]
size = 0.1
origin = [{origin[0]!r}, {origin[1]!r}]
[material]
young = 1.0e8
poisson = 0.25
unit_weight = 2.0e4
[domain]
boundary = [[0.0, 0.0], [1.0, 0.0], [1.0, {R3!r}], [0.0, {R3!r}]]
[[cracks]]
points = [[0.0, 0.0], [1.0, {R3!r}]]
[[supports]]
side = "bottom"
[joints]
friction_angle = {phi!r}
[analysis]
dynamic = "off"
[[probes]]
name = "upper"
point = [0.2, 1.5]
"""


def test_a_crack_along_a_grid_line_between_boundary_vertices_holds_at_phi_above_60(tmp_path):
    """phi = 61: the upper part stands (no tip: both ends on the boundary), its probe settling
    as on a grid that the crack cuts across (2.7154e-4 against 2.7153e-4 m: 40 contact points
    on the grid line, 82 off it); phi = 59: exit 1, no static equilibrium, the part slides
    along (-0.5, -0.866)."""
    s = run(tmp_path, diagonal(61.0), "on")
    off = run(tmp_path, diagonal(61.0, (0.0071, 0.0133)), "off")
    assert s["tips"] == [] and s["bodies"] == 2
    u, v = s["probes"]["upper"][-1]["displacement"], off["probes"]["upper"][-1]["displacement"]
    assert u[1] < 0 and u[1] == pytest.approx(v[1], rel=1e-3)
    failed = run(tmp_path, diagonal(59.0), "slides", status=1)
    assert failed["status"] == "failed"
    assert "no static equilibrium" in failed["error"]
    assert "slides along (-0.5, -0.866)" in failed["error"]


def test_a_pressurised_crack_on_a_grid_row_with_its_tip_on_a_node(tmp_path):
    """test_outside's half Griffith crack (a = 0.4, h = a/8) with the grid's origin at the
    crack's centre: the crack lies on a row of the grid and its tip on a node. K_I +0.45 %
    (+0.85 % off the grid), K_II 0, T = -1.013 p, sigma_theta at r0 = 0.1 a 1.423 p (exact
    1.40 p)."""
    a, p = 0.4, 2.0e5
    text = griffith_half_scene(a, p, 3.0e8, 0.35, a / 8, 0.1 * a).replace(
        "origin = [0.0071, 0.0133]", "origin = [0.0, 0.0]")
    s = run(tmp_path, text, "row")
    tip, = s["tips"]
    K0 = p * np.sqrt(np.pi * a)
    assert tip["K_I"] == pytest.approx(K0, rel=0.015)
    assert abs(tip["K_II"]) < 1e-3 * K0
    assert tip["T"] == pytest.approx(-p, rel=0.03)
    x = 1.1 * a
    assert tip["sigma_theta_max"] == pytest.approx(p * (x / np.sqrt(x * x - a * a) - 1),
                                                   rel=0.03)


# -- a crack ending on another body --------------------------------------------------------------

def halves(phi: float) -> str:
    """A 2 x 1 m block (20 kN/m^3) on a fixed base, cut through by a vertical crack at x = 1
    from its top down to the base (the crack ends on the other body), water standing in it to
    the top: each half is pushed off by gamma_w H^2 / 2 = 4905 N/m and held by the friction
    on the base, W tan(phi), W = 20 kN/m: they hold for tan(phi) > 0.245 (phi > 13.8)."""
    return f"""[scene]
name = "halves"
[mesh]
size = 0.125
origin = [0.0071, 0.0133]
[materials.rock]
young = 1.0e8
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[-1.0, -0.5], [3.0, -0.5], [3.0, 0.0], [-1.0, 0.0]]
[[bodies]]
name = "block"
material = "rock"
boundary = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
[[cracks]]
points = [[1.0, 1.0], [1.0, 0.0]]
[water]
level = 1.0
[[supports]]
body = "base"
[joints]
friction_angle = {phi!r}
[analysis]
dynamic = "off"
[[probes]]
name = "left"
point = [0.5, 0.5]
[[probes]]
name = "right"
point = [1.5, 0.5]
"""


def test_water_in_a_crack_ending_on_the_body_below_pushes_the_halves_apart(tmp_path):
    """phi = 20 (W tan phi = 7279 > 4905 N/m): they stand, pushed apart symmetrically (ux
    -5.34e-5 and +5.33e-5 m); phi = 10 (3527 < 4905): exit 1, both halves free to move in
    x, pushed outwards. The crack has no tip (its ends on the block's top and on the base)."""
    s = run(tmp_path, halves(20.0), "hold")
    assert s["tips"] == [] and s["bodies"] == 3
    assert s["static"]["factor_of_safety"] is None       # they rest on the base (no factor)
    left, right = (s["probes"][k][-1]["displacement"] for k in ("left", "right"))
    assert left[0] < 0 < right[0]
    assert left[0] == pytest.approx(-right[0], rel=0.02)
    assert left[1] == pytest.approx(right[1], rel=0.02)
    failed = run(tmp_path, halves(10.0), "slide", status=1)
    assert "no static equilibrium" in failed["error"]
    assert "pushed towards -x" in failed["error"] and "pushed towards +x" in failed["error"]


# -- water in a crack that does not reach the surface --------------------------------------------

def test_water_in_a_buried_vertical_crack_loads_its_tips_linearly(tmp_path):
    """A vertical crack of half length a = 1 inside a 12 a square plate (gravity off, so only
    the water loads it), the water's surface at the upper tip: the face pressure falls
    linearly from 2 gamma_w a at the lower tip to 0 at the upper; a Griffith crack under
    p0 + p1 x gives K = (p0 -+ p1 a / 2) sqrt(pi a) at x = +-a: K_I = 1.5 and 0.5 gamma_w a
    sqrt(pi a) at the lower and upper tips (measured +2.2 and +3.3 %, the plate's finite
    size; their ratio 2.968 of 3)."""
    a, w = 1.0, 6.0
    text = f"""[scene]
name = "buried"
gravity = 0.0
[mesh]
size = 0.125
origin = [0.0071, 0.0133]
[material]
young = 1.0e8
poisson = 0.25
tensile_strength = 1.0e12
[domain]
boundary = [[{-w!r}, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [{-w!r}, {w!r}]]
[[cracks]]
points = [[0.0, {-a!r}], [0.0, {a!r}]]
[water]
level = {a!r}
[[supports]]
side = "bottom"
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""
    s = run(tmp_path, text, "buried")
    tips = {round(t["point"][1]): t for t in s["tips"]}
    K = GW * a * np.sqrt(np.pi * a)
    assert tips[-1]["K_I"] == pytest.approx(1.5 * K, rel=0.04)
    assert tips[1]["K_I"] == pytest.approx(0.5 * K, rel=0.05)
    assert tips[-1]["K_I"] / tips[1]["K_I"] == pytest.approx(3.0, rel=0.03)
    for t in tips.values():
        assert t["closed"] is False and abs(t["K_II"]) < 0.01 * K


# -- two cracks crossing -------------------------------------------------------------------------

def cross_scene(stem_from: float, a: float = 1.0, w: float = 6.0, p: float = 1.0e5) -> str:
    """Two pressurised cracks in a 12 a square plate (gravity off, the base held): one along
    x from -a to a, the other along y from ``stem_from`` to a."""
    return f"""[scene]
name = "cross"
gravity = 0.0
[mesh]
size = 0.125
origin = [0.0071, 0.0133]
[material]
young = 1.0e8
poisson = 0.25
tensile_strength = 1.0e12
[domain]
boundary = [[{-w!r}, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [{-w!r}, {w!r}]]
[[cracks]]
points = [[{-a!r}, 0.0], [{a!r}, 0.0]]
pressure = {p!r}
[[cracks]]
points = [[0.0, {stem_from!r}], [0.0, {a!r}]]
pressure = {p!r}
[[supports]]
side = "bottom"
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def test_two_pressurised_cracks_crossing_load_their_four_tips_alike(tmp_path):
    """A cross of two cracks of half length a = 1 (p = 100 kPa on all faces): the four tips
    have the same K_I (measured 0.876, 0.878, 0.886, 0.885 p sqrt(pi a); the two cracks'
    boundaries differ, the base is held), K_II within 0.2 % of it; the crossing is no tip."""
    p = 1.0e5
    s = run(tmp_path, cross_scene(-1.0), "cross")
    assert len(s["tips"]) == 4
    K0 = p * np.sqrt(np.pi)
    k = np.array([t["K_I"] for t in s["tips"]]) / K0
    assert np.ptp(k) < 0.02 * k.mean()
    assert 0.8 < k.mean() < 1.0
    assert max(abs(t["K_II"]) for t in s["tips"]) < 2e-3 * K0


def test_a_crack_ending_on_another_is_a_tee_with_three_tips(tmp_path):
    """The stem from the middle of the first crack up to (0, a): its foot on the first crack
    is no tip; the first crack's tips are each other's mirror image (K_I 0.963 and 0.965,
    K_II -0.148 and +0.147 p sqrt(pi a)), the stem's K_I 0.740, its K_II 0."""
    p = 1.0e5
    s = run(tmp_path, cross_scene(0.0), "tee")
    K0 = p * np.sqrt(np.pi)
    tips = {(t["crack"], round(t["point"][0]), round(t["point"][1])): t for t in s["tips"]}
    assert sorted(tips) == [(0, -1, 0), (0, 1, 0), (1, 0, 1)]
    left, right, stem = tips[(0, -1, 0)], tips[(0, 1, 0)], tips[(1, 0, 1)]
    assert left["K_I"] == pytest.approx(right["K_I"], rel=0.01)
    assert left["K_II"] == pytest.approx(-right["K_II"], rel=0.03)
    assert abs(left["K_II"]) > 0.1 * K0                     # the stem's faces shear them
    assert stem["K_I"] == pytest.approx(0.74 * K0, rel=0.05)
    assert abs(stem["K_II"]) < 5e-3 * K0

# -- patch tests: a slanted support, a body thinner than the mesh --------------------------------

def test_uniform_stress_with_rollers_on_a_slanted_side(tmp_path):
    """A parallelogram with sides along (1, 2), its left side held in x only (a `segment`
    along it), the right side loaded by the traction of sigma_xx = s = 100 kPa, gravity off,
    plane strain; y is free and undriven (a warning, the mean removed). Exact: the stress
    uniform, u_x = e_xx (x - y / 2), u_y = e_yy y + e_xx x / 2 + c (the rotation that keeps
    the slanted side at u_x = 0), e_xx = (1 - nu^2) s / E, e_yy = -nu (1 + nu) s / E."""
    s_, E, nu = 1.0e5, 2.0e7, 0.3
    text = f"""[scene]
name = "slant"
gravity = 0.0
[mesh]
size = 0.3
origin = [0.0071, 0.0133]
[material]
young = {E!r}
poisson = {nu!r}
[domain]
boundary = [[0.0, 0.0], [2.0, 0.0], [3.0, 2.0], [1.0, 2.0]]
[[supports]]
segment = [[0.0, 0.0], [1.0, 2.0]]
fix = "x"
[[loads]]
segment = [[2.0, 0.0], [3.0, 2.0]]
traction = [{s_ * 2 / np.sqrt(5)!r}, 0.0]
[analysis]
dynamic = "off"
[[probes]]
name = "a"
point = [1.5, 1.0]
[[probes]]
name = "b"
point = [2.6, 1.6]
"""
    s = run(tmp_path, text, "slant")
    assert any("free to move in y" in w for w in s["warnings"])
    exx, eyy = (1 - nu**2) * s_ / E, -nu * (1 + nu) * s_ / E
    recs = {k: v[-1] for k, v in s["probes"].items()}
    for k, (x, y) in {"a": (1.5, 1.0), "b": (2.6, 1.6)}.items():
        assert recs[k]["stress"] == pytest.approx([s_, 0.0, 0.0], abs=1e-6 * s_)
        assert recs[k]["displacement"][0] == pytest.approx(exx * (x - y / 2), rel=1e-8)
    duy = recs["b"]["displacement"][1] - recs["a"]["displacement"][1]
    assert duy == pytest.approx(eyy * 0.6 + exx / 2 * 1.1, rel=1e-8)


@pytest.mark.parametrize("t", [0.03, 0.001])
def test_a_strip_thinner_than_the_mesh_in_tension_is_exact(tmp_path, t):
    """A 4 m strip 0.03 m (0.12 h) and 1 mm (0.004 h) thick, h = 0.25, plane stress, on
    rollers at its left end and along its base, pulled by 100 kPa at its right end: sigma_xx
    = s, u_x = s x / E, u_y = -nu s y / E to round-off."""
    s_, E, nu = 1.0e5, 2.0e7, 0.3
    text = f"""[scene]
name = "thin"
plane = "stress"
gravity = 0.0
[mesh]
size = 0.25
origin = [0.0071, 0.0133]
[material]
young = {E!r}
poisson = {nu!r}
[domain]
boundary = [[0.0, 0.0], [4.0, 0.0], [4.0, {t!r}], [0.0, {t!r}]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "right"
traction = [{s_!r}, 0.0]
[analysis]
dynamic = "off"
[[probes]]
name = "end"
point = [4.0, {t!r}]
[[probes]]
name = "mid"
point = [2.0, {t / 2!r}]
"""
    s = run(tmp_path, text, "thin")
    for k, (x, y) in {"end": (4.0, t), "mid": (2.0, t / 2)}.items():
        rec = s["probes"][k][-1]
        assert rec["stress"] == pytest.approx([s_, 0.0, 0.0], abs=1e-7 * s_)
        assert rec["displacement"] == pytest.approx([s_ * x / E, -nu * s_ * y / E], rel=1e-9)
