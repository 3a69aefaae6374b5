"""Outside checks: BENCHMARKS problems with other values than the rest of the suite, written
as scene files and run through the command line (``runner.run_cli``), judged only from what a
run writes (summary.json, the VTU series, the probes) against the closed forms.

Coarse meshes; each tolerance is the error measured at that mesh plus a margin, well inside
what would be a defect (a sign, a factor, a lost load, a wrong place of sampling).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import run_cli

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

G = 9.81


def run_scene(tmp_path: Path, text: str, name: str = "s") -> dict:
    """Run the scene ``text`` through the command line; its summary.json (the run must end 0)."""
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", f"out_{name}", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())


def last_step(tmp_path: Path, name: str, series: str):
    """The last step of the series ``series`` (a .pvd name) of run ``name``, read by meshio."""
    pvd = tmp_path / f"out_{name}" / series
    files = re.findall(r'file="([^"]+)"', pvd.read_text())
    return meshio.read(pvd.parent / files[-1])


def xy(points) -> str:
    return "[" + ", ".join(f"[{float(x)!r}, {float(y)!r}]" for x, y in points) + "]"


# -- elasticity ------------------------------------------------------------------------------------

def test_patch_biaxial_stress_on_a_slanted_pentagon_is_exact(tmp_path):
    """BENCHMARKS 1: uniform biaxial stress (rollers on the left and bottom, the exact
    tractions on the three slanted or free edges); every piece's stress is the applied one
    to round-off and the displacement the affine field."""
    sxx, syy, E, nu = 3.0e5, -2.0e5, 2.0e8, 0.27
    ring = np.array([[0.31, 0.17], [4.1, 0.17], [4.6, 1.9], [3.4, 3.9], [0.31, 2.8]])
    loads = ""
    for p, q in zip(ring[1:-1], ring[2:]):
        t = q - p
        n = np.array([t[1], -t[0]]) / np.hypot(*t)
        loads += (f"[[loads]]\nsegment = {xy([p, q])}\n"
                  f"traction = [{sxx * n[0]!r}, {syy * n[1]!r}]\n")
    s = run_scene(tmp_path, f"""[scene]
name = "patch"
gravity = 0
[mesh]
size = 0.37
origin = [0.05, 0.11]
[material]
young = {E!r}
poisson = {nu!r}
[domain]
boundary = {xy(ring)}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
{loads}[analysis]
dynamic = "off"
""", "patch")
    assert s["status"] == "completed"
    m = last_step(tmp_path, "patch", "patch.pvd")
    stress = np.concatenate(m.cell_data["stress"])
    assert np.abs(stress - [sxx, syy, 0.0]).max() < 1e-6 * sxx
    exx = (1 + nu) / E * ((1 - nu) * sxx - nu * syy)
    eyy = (1 + nu) / E * ((1 - nu) * syy - nu * sxx)
    u = m.point_data["displacement"][:, :2]
    exact = np.column_stack([exx * (m.points[:, 0] - 0.31), eyy * (m.points[:, 1] - 0.17)])
    assert np.abs(u - exact).max() < 1e-8 * np.abs(exact).max()


def test_confined_column_in_plane_stress_off_the_grid(tmp_path):
    """BENCHMARKS 2 in plane stress (the constrained modulus E / (1 - nu^2)), the column away
    from the origin and the grid shifted: top settlement and the displacement at 6 m depth."""
    E, nu, gamma, H = 4.0e7, 0.2, 2.4e4, 12.0
    s = run_scene(tmp_path, f"""[scene]
name = "col"
plane = "stress"
[mesh]
size = 0.4
origin = [0.137, -0.271]
[material]
young = {E!r}
poisson = {nu!r}
unit_weight = {gamma!r}
[domain]
boundary = [[1.3, -2.1], [4.3, -2.1], [4.3, 9.9], [1.3, 9.9]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
dynamic = "off"
[[probes]]
name = "top"
point = [2.8, 9.9]
[[probes]]
name = "mid"
point = [2.8, 3.9]
""", "col")
    M = E / (1 - nu**2)
    top = s["probes"]["top"][-1]["displacement"][1]
    mid = s["probes"]["mid"][-1]["displacement"][1]
    assert top == pytest.approx(-gamma * H**2 / (2 * M), rel=1e-3)
    assert mid == pytest.approx(-gamma / M * (H * 6.0 - 6.0**2 / 2), rel=1e-3)
    sxx, syy, _ = s["probes"]["mid"][-1]["stress"]
    assert sxx == pytest.approx(nu * syy, rel=1e-3)      # plane stress: sigma_zz = 0


def test_lame_quarter_ring_inner_and_outer_pressure(tmp_path):
    """BENCHMARKS 5: a quarter ring on rollers, p_i = 3e5 and p_o = 1e5 on its arcs (a pressure
    per arc edge): the radial displacement at both radii."""
    a, b, pi_, po, E, nu = 0.8, 2.0, 3.0e5, 1.0e5, 3.0e9, 0.3
    t = np.linspace(0.0, np.pi / 2, 65)
    inner = np.column_stack([a * np.cos(t), a * np.sin(t)])
    outer = np.column_stack([b * np.cos(t), b * np.sin(t)])[::-1]
    loads = "".join(f"[[loads]]\nsegment = {xy([p, q])}\npressure = {pr!r}\n"
                    for ring, pr in ((inner, pi_), (outer, po))
                    for p, q in zip(ring[:-1], ring[1:]))
    c45 = np.cos(np.pi / 4)
    s = run_scene(tmp_path, f"""[scene]
name = "lame"
gravity = 0
[mesh]
size = 0.08
origin = [0.0113, 0.0271]
[material]
young = {E!r}
poisson = {nu!r}
[domain]
boundary = {xy(np.vstack([inner, outer]))}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "y"
{loads}[analysis]
dynamic = "off"
[[probes]]
name = "in"
point = [{a * c45!r}, {a * c45!r}]
[[probes]]
name = "out"
point = [{b * c45!r}, {b * c45!r}]
""", "lame")
    A = (pi_ * a * a - po * b * b) / (b * b - a * a)
    B = (pi_ - po) * a * a * b * b / (b * b - a * a)

    def ur(r):
        return (1 + nu) / E * ((1 - 2 * nu) * A * r + B / r)
    for probe, r in (("in", a), ("out", b)):
        u = np.array(s["probes"][probe][-1]["displacement"])
        assert np.linalg.norm(u) == pytest.approx(ur(r), rel=0.015)
        assert u @ [c45, c45] > 0                          # outwards, along the radius


def test_a_probe_on_an_arc_vertex_given_to_round_off_is_on_the_boundary(tmp_path):
    """A probe at a vertex of an arc written with cos/sin in another order (1 ulp outside the
    ring) is on the boundary, as the selectors take "on"; a point 1e-6 of the extent outside
    is still refused, naming the key."""
    t = np.linspace(0.0, np.pi / 2, 33)
    arc = np.column_stack([2.0 * np.cos(t), 2.0 * np.sin(t)])
    ring = np.vstack([[[0.0, 0.0]], arc])
    c = 2.0 * np.cos(np.pi / 4)
    assert (c, c) != tuple(arc[16])                        # the vertex, to round-off
    scene = f"""[scene]
name = "arc"
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = {xy(ring)}
[[supports]]
side = "bottom"
[[probes]]
name = "rim"
point = [{c!r}, {c!r}]
"""
    (tmp_path / "arc.toml").write_text(scene)
    assert run_cli(["arc.toml", "--check", "--quiet"], tmp_path).returncode == 0
    out = 2.0 * (1 + 1e-6) * np.cos(np.pi / 4)
    (tmp_path / "far.toml").write_text(scene.replace(f"[{c!r}, {c!r}]", f"[{out!r}, {out!r}]"))
    done = run_cli(["far.toml", "--check", "--quiet"], tmp_path)
    assert done.returncode == 2
    assert "far.toml: probes[0].point: the point" in done.stderr
    assert "lies outside every body" in done.stderr


# -- cracks ----------------------------------------------------------------------------------------

def griffith_half_scene(a: float, p: float, E: float, nu: float, h: float, r0: float) -> str:
    """A pressurised crack of half length a in a plate 20 a square, by its symmetry about the
    crack's perpendicular bisector: the half plate on rollers at x = 0, the crack from there
    to its tip at (a, 0); K at the tip, sigma_theta sampled at r0."""
    w = 10 * a
    return f"""[scene]
name = "griffith"
gravity = 0
[mesh]
size = {h!r}
origin = [0.0071, 0.0133]
[material]
young = {E!r}
poisson = {nu!r}
tensile_strength = 1.0e12
[domain]
boundary = [[0.0, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [0.0, {w!r}]]
[[cracks]]
points = [[0.0, 0.0], [{a!r}, 0.0]]
pressure = {p!r}
[[supports]]
side = "left"
fix = "x"
[fracture]
r0 = {r0!r}
max_events = 0
[analysis]
dynamic = "off"
"""


def test_griffith_K_stress_ahead_and_opening(tmp_path):
    """BENCHMARKS 6 and 20 with a = 0.4, p = 2e5, nu = 0.35 at h = a/8: K_I = p sqrt(pi a), no
    K_II, T = -p (the face pressure along the crack), sigma_theta at r0 = 0.1 a the full field's
    1.40 p (not the K field's 2.24 p), no kink; the faces open, every point open, by
    4 (1 - nu^2) p sqrt(a^2 - x^2) / E (first order in h: within 7 % at the middle)."""
    a, p, E, nu = 0.4, 2.0e5, 3.0e8, 0.35
    s = run_scene(tmp_path, griffith_half_scene(a, p, E, nu, a / 8, 0.1 * a), "griffith")
    tip, = s["tips"]
    assert tip["point"] == pytest.approx([a, 0.0])
    K0 = p * np.sqrt(np.pi * a)
    assert tip["K_I"] == pytest.approx(K0, rel=0.03)
    assert abs(tip["K_II"]) < 0.02 * K0
    assert tip["T"] == pytest.approx(-p, rel=0.05)
    x = 1.1 * a
    assert tip["sigma_theta_max"] == pytest.approx(p * (x / np.sqrt(x * x - a * a) - 1), rel=0.04)
    assert abs(tip["kink_deg"]) <= 2.0
    assert tip["closed"] is False and tip["grows"] is False
    faces = last_step(tmp_path, "griffith", "griffith_cracks.pvd")
    state = np.concatenate(faces.cell_data["state"])
    assert (state == 0).all()
    gap = np.concatenate(faces.cell_data["gap_normal"])
    mid = faces.points[np.concatenate([c.data for c in faces.cells])].mean(1)[:, 0] < 0.1 * a
    exact = 4 * (1 - nu**2) * p * a / E
    assert gap[mid].mean() == pytest.approx(exact, rel=0.07)
    assert gap[mid].mean() < exact                       # the effective crack is shorter


def inclined_scene(beta_deg: float, a: float, s: float, h: float, method: str) -> str:
    """A centre crack at beta_deg from x in a plate 20 a square under s along y (the base on
    rollers in y): K, T and the kink at both tips."""
    b = np.radians(beta_deg)
    end = np.array([a * np.cos(b), a * np.sin(b)])
    w = 10 * a
    return f"""[scene]
name = "inclined"
gravity = 0
[mesh]
size = {h!r}
origin = [0.0123, 0.0071]
[material]
young = 2.0e8
poisson = 0.25
tensile_strength = 1.0e12
[domain]
boundary = [[{-w!r}, {-w!r}], [{w!r}, {-w!r}], [{w!r}, {w!r}], [{-w!r}, {w!r}]]
[[cracks]]
points = {xy([-end, end])}
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "top"
traction = [0.0, {s!r}]
[fracture]
method = "{method}"
r0 = {0.1 * a!r}
growth_length = {3 * h!r}
max_events = 0
[analysis]
dynamic = "off"
"""


def local_symmetry_kink(KI: float, KII: float, T: float, step: float) -> float:
    """The first zero from 0 of docs/scene.md's k_II(theta) with the T term (degrees)."""
    from scipy.optimize import brentq

    def kII(th):
        return (np.cos(th / 2) / 2 * (KI * np.sin(th) + KII * (3 * np.cos(th) - 1))
                - T * np.sqrt(8 * step / np.pi) * np.sin(th) * np.cos(th))
    th = -np.radians(np.linspace(0.01, 179.0, 4000)) * np.sign(KII)
    v = kII(th)
    i = np.flatnonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]
    return float(np.degrees(brentq(kII, th[i], th[i + 1])))


@pytest.mark.parametrize("beta", [60.0])
def test_inclined_crack_K_T_and_kink(tmp_path, beta):
    """BENCHMARKS 8 at 60 degrees (K_II / K_I = 1.73, a tensile T = s/2), a = 0.5, h = a/5:
    K_I = s sqrt(pi a) cos^2 beta, K_II = s sqrt(pi a) sin beta cos beta, T = -s cos 2 beta at
    both tips, and the kink of the local symmetry step with T (docs/scene.md, [fracture])."""
    a, s_ = 0.5, 1.0e5
    s = run_scene(tmp_path, inclined_scene(beta, a, s_, a / 5, "interaction_integral"), "inclined")
    b = np.radians(beta)
    K0 = s_ * np.sqrt(np.pi * a)
    KI, KII, T = K0 * np.cos(b)**2, K0 * np.sin(b) * np.cos(b), -s_ * np.cos(2 * b)
    kink = local_symmetry_kink(KI, KII, T, 3 * a / 5)
    assert len(s["tips"]) == 2
    for tip in s["tips"]:
        assert tip["K_I"] == pytest.approx(KI, rel=0.06)
        assert tip["K_II"] == pytest.approx(KII, rel=0.06)
        assert tip["T"] == pytest.approx(T, rel=0.06)
        assert tip["kink_deg"] == pytest.approx(kink, abs=2.0)


def friction_scene(h: float) -> str:
    """A closed centre crack (a = 0.5) in a plate 10 a square under sigma_yy = -2e5 and
    tau_xy = 1e5 (the exact tractions on every side, one short fixed segment), joints with
    phi = 15 degrees and c = 1e4."""
    sg, ta = 2.0e5, 1.0e5
    return f"""[scene]
name = "friction"
gravity = 0
[mesh]
size = {h!r}
origin = [0.0123, 0.0345]
[material]
young = 1.0e9
poisson = 0.3
tensile_strength = 1.0e12
[domain]
boundary = [[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]
[[cracks]]
points = [[-0.5, 0.0], [0.5, 0.0]]
[[supports]]
segment = [[-0.05, -2.5], [0.05, -2.5]]
[[loads]]
side = "top"
traction = [{ta!r}, {-sg!r}]
[[loads]]
side = "bottom"
traction = [{-ta!r}, {sg!r}]
[[loads]]
side = "right"
traction = [0.0, {ta!r}]
[[loads]]
side = "left"
traction = [0.0, {-ta!r}]
[joints]
friction_angle = 15.0
cohesion = 1.0e4
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def test_closed_crack_slips_with_cohesion_and_friction(tmp_path):
    """BENCHMARKS 12 with cohesion: K_II = (tau - c - sigma_n tan phi) sqrt(pi a), K_I = 0;
    the faces in contact slip, carrying c + sigma_n tan phi."""
    s = run_scene(tmp_path, friction_scene(0.1), "friction")
    KII = (1.0e5 - 1.0e4 - 2.0e5 * np.tan(np.radians(15.0))) * np.sqrt(np.pi * 0.5)
    assert len(s["tips"]) == 2
    for tip in s["tips"]:
        assert tip["K_II"] == pytest.approx(KII, rel=0.06)
        assert abs(tip["K_I"]) < 0.06 * KII
    faces = last_step(tmp_path, "friction", "friction_cracks.pvd")
    state = np.concatenate(faces.cell_data["state"])
    mid = np.abs(faces.points[np.concatenate([c.data for c in faces.cells])].mean(1)[:, 0]) < 0.3
    assert (state[mid] == 2).all()
    sigma_n = np.concatenate(faces.cell_data["sigma_n"])[mid]
    tau = np.abs(np.concatenate(faces.cell_data["tau"])[mid])
    assert sigma_n.mean() == pytest.approx(2.0e5, rel=0.03)
    assert tau == pytest.approx(1.0e4 + sigma_n * np.tan(np.radians(15.0)), rel=1e-6)


def hydro_scene(nu: float, gamma: float, h: float) -> str:
    """A vertical edge crack 0.5 m deep from the middle of the surface of an 8 x 6 m body on
    rollers (sides) and a fixed base, under gravity, water standing to the surface."""
    return f"""[scene]
name = "hydro"
[mesh]
size = {h!r}
origin = [0.0123, 0.0345]
[material]
young = 5.0e8
poisson = {nu!r}
unit_weight = {gamma!r}
tensile_strength = 1.0e12
[domain]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]
[[cracks]]
points = [[4.0, 6.0], [4.0, 5.5]]
[water]
level = 6.0
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[fracture]
method = "interaction_integral"
max_events = 0
[analysis]
dynamic = "off"
"""


def test_water_filled_edge_crack_opens_or_closes_with_K0(tmp_path):
    """BENCHMARKS 19: nu = 0.2, gamma = 2e4 (K0 gamma = 5 kPa/m below gamma_w): open,
    K_I = 0.683 (gamma_w - K0 gamma) a sqrt(pi a) less the body's shielding and the mesh's
    first-order error (0.968 at h = a/8, 0.940 at a/5, 8 a from the rollers); nu = 0.35,
    gamma = 2.2e4 (K0 gamma = 11.8 kPa/m): shut, K_I = 0, the tip closed; h = a/5."""
    a, gw = 0.5, 9810.0
    s = run_scene(tmp_path, hydro_scene(0.2, 2.0e4, a / 5), "open")
    tip, = s["tips"]
    K = 0.683 * (gw - 0.25 * 2.0e4) * a * np.sqrt(np.pi * a)
    assert 0.92 * K < tip["K_I"] < 1.0 * K
    assert tip["closed"] is False
    assert s["contact"]["stick"] + s["contact"]["slip"] == 0
    s = run_scene(tmp_path, hydro_scene(0.35, 2.2e4, a / 5), "closed")
    tip, = s["tips"]
    assert abs(tip["K_I"]) < 0.05 * K
    assert tip["closed"] is True
    assert s["contact"]["open"] < s["contact"]["slip"] + s["contact"]["stick"]


# -- contact, dynamics -----------------------------------------------------------------------------

def test_penalty_patch_two_blocks_on_rollers(tmp_path):
    """BENCHMARKS 13: a block pressed onto another by p = 1e5 with k_n = 5e9 (rollers, so the
    stress is uniform): every contact point sticks with the penetration p / k_n, and the
    stress passes the interface unchanged."""
    s = run_scene(tmp_path, """[scene]
name = "stack"
gravity = 0
[mesh]
size = 0.2
origin = [0.0123, 0.0345]
[material]
young = 1.0e8
poisson = 0.3
[[bodies]]
name = "low"
boundary = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
[[bodies]]
name = "up"
boundary = [[0.0, 1.0], [2.0, 1.0], [2.0, 2.0], [0.0, 2.0]]
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "left"
fix = "x"
[[loads]]
side = "top"
pressure = 1.0e5
[joints]
friction_angle = 30.0
[contact]
penalty = 5.0e9
[analysis]
dynamic = "off"
""", "stack")
    faces = last_step(tmp_path, "stack", "stack_cracks.pvd")
    assert (np.concatenate(faces.cell_data["state"]) == 1).all()
    assert np.concatenate(faces.cell_data["gap_normal"]) == pytest.approx(-1e5 / 5e9, rel=1e-5)
    assert np.concatenate(faces.cell_data["sigma_n"]) == pytest.approx(1e5, rel=1e-5)
    m = last_step(tmp_path, "stack", "stack.pvd")
    assert np.abs(np.concatenate(m.cell_data["stress"]) - [0, -1e5, 0]).max() < 1e-6 * 1e5


def test_column_under_sudden_gravity_with_its_own_density(tmp_path):
    """BENCHMARKS 17-18 with H = 6, E = 5e7, nu = 0.2, unit weight 2.2e4 and a density 2500
    that is not unit_weight / g: the top reaches twice the static settlement at T1 / 2 and is
    back at rest height at T1, T1 = 4 H / sqrt(M / rho); the energy total stays put."""
    E, nu, gamma, rho, H = 5.0e7, 0.2, 2.2e4, 2500.0, 6.0
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    T1 = 4 * H / np.sqrt(M / rho)
    dt = T1 / 100
    s = run_scene(tmp_path, B.sudden_column_scene(E, nu, gamma, rho, H, 1.1 * T1, dt, 50),
                  "column")
    rec = [r for r in s["probes"]["top"] if r["stage"] == "dynamic"]
    t = np.array([r["time"] for r in rec])
    uy = np.array([r["displacement"][1] for r in rec])
    i = np.argmin(uy)
    assert uy[i] == pytest.approx(-2 * gamma * H**2 / (2 * M), rel=0.01)
    assert t[i] == pytest.approx(T1 / 2, abs=1.5 * dt)
    late = t > 0.75 * T1
    j = np.argmax(uy[late])
    assert t[late][j] == pytest.approx(T1, abs=1.5 * dt)
    assert abs(uy[late][j]) < 0.01 * abs(uy[i])
    total = np.array([e["total"] for e in s["dynamic"]["energy"]])
    peak = max(e["kinetic"] for e in s["dynamic"]["energy"])
    assert np.abs(total).max() < 1e-3 * peak


def test_free_fall_of_an_unsupported_block(tmp_path):
    """BENCHMARKS 17: y = -g t^2 / 2 at every step, stress free."""
    s = run_scene(tmp_path, """[scene]
name = "fall"
[mesh]
size = 0.4
[material]
young = 2.0e7
poisson = 0.3
unit_weight = 2.6e4
[domain]
boundary = [[0.3, 0.2], [1.9, 0.2], [1.9, 1.4], [0.3, 1.4]]
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.4
time_step = 0.02
[output]
every = 10
[[probes]]
name = "c"
point = [1.1, 0.8]
""", "fall")
    rec = [r for r in s["probes"]["c"] if r["stage"] == "dynamic"]
    assert len(rec) == 21
    t = np.array([r["time"] for r in rec])
    uy = np.array([r["displacement"][1] for r in rec])
    assert uy == pytest.approx(-G * t**2 / 2, rel=1e-9, abs=1e-12)
    assert np.abs([r["stress"] for r in rec]).max() < 1e-3


# -- slopes ----------------------------------------------------------------------------------------

def planar_slope_scene(c: float) -> str:
    """Hoek & Bray's planar failure (BENCHMARKS 14) with H = 20, face 70, plane 35 degrees,
    tension crack z = 8 with z_w = 4 of water, phi = 32, gamma = 26 kN/m^3: the tension crack
    and the plane to the toe cut through from the start (no growth), cohesion ``c``."""
    return B.planar_slope_scene(20.0, 70.0, 35.0, 8.0, 4.0, c, 32.0, 26.0e3, left=-60)


def hoek_bray_fs(c: float) -> float:
    from pmm.verify import exact
    return exact.hoek_bray_planar(20.0, 70.0, 35.0, 8.0, 4.0, c, 32.0, 26e3, 9810.0)


def test_planar_slope_stands_above_and_slides_below_hoek_and_bray_s_factor_one(tmp_path):
    """The deformable model with contact on the cut-through path holds the wedge at c = 33 kPa
    (Hoek & Bray's FS 1.029) and finds no static equilibrium at c = 27 kPa (FS 0.980), naming
    the part and its motion down the 35 degree plane (exit 1, status failed)."""
    assert hoek_bray_fs(33e3) == pytest.approx(1.029, abs=1e-3)
    assert hoek_bray_fs(27e3) == pytest.approx(0.980, abs=1e-3)
    s = run_scene(tmp_path, planar_slope_scene(33e3), "holds")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    (tmp_path / "slides.toml").write_text(planar_slope_scene(27e3))
    done = run_cli(["slides.toml", "--out", "out_slides", "--quiet"], tmp_path)
    assert done.returncode == 1
    s = json.loads((tmp_path / "out_slides" / "summary.json").read_text())
    assert s["status"] == "failed" and "no static equilibrium" in s["error"]
    assert "slides along (0.8192, -0.5736)" in s["error"]      # down the plane, away from the face


# -- ranks -----------------------------------------------------------------------------------------

def pieces_of(step_file: Path) -> list:
    """The VTU pieces of a step: itself (.vtu) or those its .pvtu lists."""
    if step_file.suffix != ".pvtu":
        return [meshio.read(step_file)]
    names = re.findall(r'Source="([^"]+)"', step_file.read_text())
    return [meshio.read(step_file.parent / n) for n in names]


def test_two_ranks_read_the_same_closed_crack(tmp_path):
    """The closed friction crack (BENCHMARKS 12) on 2 ranks (mpirun): the same tips as on one,
    a .pvtu series of 2 pieces whose crack faces hold the same contact states."""
    from runner import run_pmm

    (tmp_path / "f.toml").write_text(friction_scene(0.1))
    one = run_cli(["f.toml", "--out", "one", "--quiet"], tmp_path)
    two = run_pmm(["f.toml", "--out", "two", "--quiet"], tmp_path, ranks=2)
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s2["ranks"] == 2 and s2["status"] == "completed"
    for t1, t2 in zip(s1["tips"], s2["tips"], strict=True):
        assert t2["point"] == t1["point"]
        for k in ("K_I", "K_II", "T", "sigma_theta_max"):
            assert t2[k] == pytest.approx(t1[k], rel=1e-8, abs=1e-6 * abs(t1["K_II"]))
    assert s2["contact"] == s1["contact"]
    series = tmp_path / "two" / "friction_cracks.pvd"
    step = series.parent / re.findall(r'file="([^"]+)"', series.read_text())[-1]
    assert step.suffix == ".pvtu"
    faces = pieces_of(step)
    states = np.concatenate([np.concatenate(m.cell_data["state"]) for m in faces])
    counts = dict(zip(*np.unique(states, return_counts=True)))
    assert counts.get(2, 0) == s1["contact"]["slip"] and counts.get(0, 0) == s1["contact"]["open"]


def test_newmark_period_elongation_at_a_tenth_of_the_period(tmp_path):
    """BENCHMARKS 16 on the column of BENCHMARKS 17 (H = 6, rho = 2500) with dt = T1 / 10:
    the top's period is Newmark's elongated one, (w dt / 2) / atan(w dt / 2) = 1.032 T1, and the
    energy total does not move after the first step (the start's acceleration, solved with
    the effective operator, shifts it once: docs/scene.md, [dynamic])."""
    E, nu, rho, H = 5.0e7, 0.2, 2500.0, 6.0
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    T1 = 4 * H / np.sqrt(M / rho)
    dt = T1 / 10
    s = run_scene(tmp_path, B.sudden_column_scene(E, nu, 2.2e4, rho, H, 3.05 * T1, dt, None,
                                                  name="newmark"), "newmark")
    rec = [r for r in s["probes"]["top"] if r["stage"] == "dynamic"]
    t = np.array([r["time"] for r in rec])
    u = np.array([r["displacement"][1] for r in rec])
    lows = []                                  # the minima, by a parabola through 3 samples
    for i in range(1, len(u) - 1):
        if u[i] < u[i - 1] and u[i] <= u[i + 1]:
            y0, y1, y2 = u[i - 1:i + 2]
            lows.append(t[i] + dt * (y0 - y2) / (2 * (y0 - 2 * y1 + y2)))
    assert len(lows) == 3
    w = 2 * np.pi / T1
    assert np.diff(lows).mean() / T1 == pytest.approx((w * dt / 2) / np.arctan(w * dt / 2),
                                                      abs=0.005)
    total = np.array([e["total"] for e in s["dynamic"]["energy"]])
    peak = max(e["strain"] for e in s["dynamic"]["energy"])
    assert len(total) == len(rec)
    assert np.ptp(total[1:]) < 1e-7 * peak
