"""The dynamic stage: the mass matrix, Newmark time stepping (BENCHMARKS 16-18), the switch from
the static stage, bodies in contact in motion (BENCHMARKS 10, 11), rigid rotation.

The runs go through the command line (as a user runs them) on coarse meshes; the numbers in
the comments are what this version measures.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pmm.discretize import discretize
from pmm.fem.mass import central_second_moments, piece_mass
from pmm.problem import MaterialData, Problem, body_polygon
from pmm.verify import builders as B
from runner import run_cli

G = B.G


def run(tmp_path: Path, text: str, name: str = "scene", ranks: int = 1) -> dict:
    (tmp_path / f"{name}.toml").write_text(text)
    res = run_cli([f"{name}.toml", "--out", f"out_{name}", "--quiet"], tmp_path, ranks)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())


def probes_csv(tmp_path: Path, name: str = "scene") -> np.ndarray:
    return np.loadtxt(tmp_path / f"out_{name}" / "probes.csv", delimiter=",", skiprows=1, ndmin=2)


# ------------------------------------------------------------------------------ mass matrix

def test_mass_of_cut_pieces_is_exact():
    """u^T M u over a body with a hole, for u = 1 and u = x: rho A and rho integral x^2 (the
    second moments of the cut pieces in closed form), consistent and lumped row sums."""
    ring = [[0.05, 0.03], [3.1, 0.07], [2.7, 2.2], [0.2, 1.9]]
    hole = [[1.0, 0.8], [1.6, 0.9], [1.3, 1.4]]
    body = body_polygon(ring, [hole])
    problem = Problem(h=0.37, bodies=[body], body_material=np.array([0]),
                      materials=[MaterialData(1e7, 0.3)])
    disc = discretize(problem)
    rho = 2500.0
    allp = np.arange(len(disc.pieces))
    M = piece_mass(disc.grid, disc.pieces, allp, np.full(len(allp), rho))
    ML = piece_mass(disc.grid, disc.pieces, allp, np.full(len(allp), rho), lumped=True)
    X = disc.grid.node_xy(disc.pieces.nodes)                       # (n, 3, 2) cover nodes
    one = np.tile([1.0, 0.0], 3)
    ux = np.zeros((len(allp), 6))
    ux[:, 0::2] = X[..., 0]                                         # u_x = x, exactly linear
    mass = np.einsum("i,mij,j->", one, M, one)
    assert mass == pytest.approx(rho * body.area, rel=1e-12)
    assert np.einsum("i,mij,j->", one, ML, one) == pytest.approx(rho * body.area, rel=1e-12)
    # integral of x^2 over the body: shapely-free, from the polygon formula over its rings
    def ixx(coords, sign=1.0):
        p = np.asarray(coords, float)
        q = np.roll(p, -1, axis=0)
        c = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        return sign * np.sum(c * (p[:, 0] ** 2 + p[:, 0] * q[:, 0] + q[:, 0] ** 2)) / 12.0
    exact = abs(ixx(ring)) - abs(ixx(hole))
    assert np.einsum("mi,mij,mj->", ux, M, ux) == pytest.approx(rho * exact, rel=1e-10)
    J = central_second_moments(disc.pieces)
    assert np.all(np.linalg.eigvalsh(J) > 0)


# ------------------------------------------------------------------- Newmark (16, 17, 18)

free_body = B.free_body_scene


def test_free_fall_is_exact(tmp_path):
    """An unsupported body falls from rest: y = -g t^2 / 2 to round-off (measured 1e-14 m);
    no supports are needed without a static stage."""
    s = run(tmp_path, free_body())
    assert s["status"] == "completed"
    assert s["dynamic"]["steps"] == 50
    assert s["dynamic"]["time"] == pytest.approx(0.5)
    h = probes_csv(tmp_path)
    t, ux, uy = h[:, 0], h[:, 1], h[:, 2]
    assert len(t) == 51
    np.testing.assert_allclose(uy, -0.5 * G * t**2, rtol=0, atol=1e-12)
    assert np.max(np.abs(ux)) < 1e-12
    assert np.max(np.abs(h[:, 3:])) < 1e-3          # stress: round-off of E * 1e-14 strains
    probes = s["probes"]["c"]
    assert [p["stage"] for p in probes] == ["dynamic"] * 51
    assert len(list((tmp_path / "out_scene" / "fall").glob("*.vtu"))) == 6   # every 10 steps


COLUMN_M, COLUMN_T, COLUMN_SETTLEMENT = B.column_constants()     # P-wave modulus, period, settlement
column = B.column_scene


def test_column_under_sudden_gravity(tmp_path):
    """Gravity applied at t = 0 to the confined column (BENCHMARKS 18): the top reaches twice
    the static settlement at T/2 = 2H/c (measured: time +4e-6, value +1e-4 relative), and is
    back near 0 at T."""
    run(tmp_path, column(COLUMN_T, COLUMN_T / 400, 1000))
    h = probes_csv(tmp_path)
    t, uy = h[:, 0], h[:, 2]
    k = np.argmin(uy)
    assert t[k] == pytest.approx(COLUMN_T / 2, rel=0.02)
    assert -uy[k] == pytest.approx(2 * COLUMN_SETTLEMENT, rel=0.02)
    assert abs(uy[-1]) < 0.02 * COLUMN_SETTLEMENT


@pytest.mark.parametrize("beta, gamma", [(0.25, 0.5), (0.5, 1.0)])
def test_column_energy(tmp_path, beta, gamma):
    """Kinetic + strain - work of gravity over 20 periods: constant to 1e-7 of the work of
    gravity with average acceleration, the first step included (measured 8e-9 at dt = T/40;
    before the first step took the start's force itself, its regularized a0 changed it by
    8e-5), decaying with DDA's beta = 1/2, gamma = 1 (measured: more than a tenth of it gone
    over 20 periods)."""
    s = run(tmp_path, column(20 * COLUMN_T, COLUMN_T / 40, 20, beta, gamma))
    e = s["dynamic"]["energy"]
    assert len(e) == 41
    total = np.array([x["total"] for x in e])
    scale = np.max(np.abs([x["gravity"] for x in e]))
    if beta == 0.25:
        assert max(x["kinetic"] for x in e) > 1e-4 * scale      # it moves
        assert np.max(np.abs(total - total[0])) < 1e-7 * scale
    else:
        assert np.all(np.diff(total) <= 1e-9 * scale)          # never gains energy
        assert total[-1] - total[0] < -0.1 * scale


# ------------------------------------------------------- contact in motion (BENCHMARKS 10, 11)

ALPHA, S_UP = B.INCLINE_ALPHA, B.INCLINE_S_UP
incline, slide, sliding = B.incline_scene, B.incline_slide, B.incline_sliding


@pytest.mark.parametrize("phi, exact", [(10.0, 1.704), (20.0, 0.906)])
def test_block_slides_down_incline(tmp_path, phi, exact):
    """From rest, phi < 30: d(1 s) = g (sin a - cos a tan phi) / 2 within 3% (measured:
    1.70314 of 1.70349 m and 0.90611 of 0.90641 m, -0.02% and -0.03%)."""
    s = run(tmp_path, incline(phi))
    assert sliding(phi) == pytest.approx(exact, abs=1e-3)
    h = probes_csv(tmp_path)
    assert h[-1, 0] == pytest.approx(1.0)
    assert slide(h)[-1] == pytest.approx(sliding(phi), rel=0.03)
    assert s["contact"]["slip"] > 0
    # records at steps 0, 25, 50 and, when a step was cut on the way (phi = 10: one
    # open-close cycle at t = 0.78 s), at the last step
    assert len(s["dynamic"]["energy"]) in (3, 4)
    assert s["dynamic"]["energy"][-1]["time"] == pytest.approx(1.0)


def test_block_stays_on_incline_above_friction_angle(tmp_path):
    """phi = 40 > 30: the block stays (measured 0.1 mm, the elastic shear offset of a load
    applied at once)."""
    run(tmp_path, incline(40.0))
    assert np.max(np.abs(slide(probes_csv(tmp_path)))) < 1e-3


def test_auto_takes_over_when_static_stage_finds_no_equilibrium(tmp_path):
    """static = true, dynamic = "auto": the static stage finds no equilibrium, the dynamic
    stage starts from rest after it and the block slides as from t = 0 (with dynamic = "off"
    the run fails: tests/test_contact.py, test_cli_incline_without_equilibrium)."""
    s = run(tmp_path, incline(20.0, 'static = true\ndynamic = "auto"'))
    assert s["status"] == "completed"
    assert any("no static equilibrium" in w for w in s["warnings"])
    offset = s["dynamic"]["offset"]
    assert offset == s["static"]["steps"]
    h = probes_csv(tmp_path)
    assert h[0, 0] == offset and h[-1, 0] == pytest.approx(offset + 1.0)
    assert slide(h)[-1] == pytest.approx(sliding(20.0), rel=0.03)


# -------------------------------------------------------------- rotation correction (item 4)

def rotated_square():
    body = body_polygon([[0.013, 0.021], [2.013, 0.021], [2.013, 2.021], [0.013, 2.021]])
    problem = Problem(h=0.45, bodies=[body], body_material=np.array([0]),
                      materials=[MaterialData(1.0e7, 0.3)])
    return problem, discretize(problem)


def rigid(disc, theta: float, center) -> np.ndarray:
    """Cover displacements (ncovers, 2) of a rigid rotation by theta about center."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.array([[c, -s], [s, c]])
    X = disc.grid.node_xy(disc.covers.node) - center
    return X @ R.T - X


def test_rigid_rotation_by_90_degrees_keeps_zero_stress():
    """The co-rotated stress and internal force of a body turned rigidly by 90 degrees are zero
    to round-off (measured 1e-8 Pa of E = 1e7 Pa), where the linear ones are of the order of E."""
    from pmm.fem.elasticity import piece_stiffness
    from pmm.fem.rotation import corotated_stress, internal_correction, node_positions
    from pmm.fields import piece_stress

    problem, disc = rotated_square()
    p = disc.pieces
    U = rigid(disc, np.pi / 2, np.array([1.0, 1.0]))
    pu = U[disc.covers.piece_covers].reshape(-1, 6)
    D = problem.D()
    assert np.abs(piece_stress(disc, D, np.arange(len(p)), pu)).max() > 0.5 * 1e7
    s = corotated_stress(disc.grid, p.tri, p.nodes, pu, D[disc.material])
    assert np.abs(s).max() < 1e-6
    Ke = piece_stiffness(disc.grid, p.tri, p.area, disc.material, D)
    f_corr, e_corr = internal_correction(disc.grid, p.tri, node_positions(disc.grid, p.nodes),
                                         pu, Ke)
    f_total = np.einsum("mij,mj->mi", Ke, pu) + f_corr            # R K u' per piece
    assert np.abs(f_total).max() < 1e-6 * 1e7
    energy = 0.5 * np.einsum("mi,mij,mj->", pu, Ke, pu) + e_corr.sum()
    assert abs(energy) < 1e-12 * 1e7
    # a small rotation is the linear theory
    U = rigid(disc, 1e-7, np.array([1.0, 1.0])) + 1e-7 * disc.grid.node_xy(disc.covers.node)
    pu = U[disc.covers.piece_covers].reshape(-1, 6)
    lin = piece_stress(disc, D, np.arange(len(p)), pu)
    np.testing.assert_allclose(corotated_stress(disc.grid, p.tri, p.nodes, pu, D[disc.material]),
                               lin, rtol=1e-5, atol=1e-5 * np.abs(lin).max())


def test_spinning_body_keeps_zero_stress(tmp_path):
    """A free body given a rigid spin (no gravity) turns by 90 degrees in 1 s: its corner goes
    where the rotation takes it (measured within 5e-4 m of 2 m), and its stress stays at the centrifugal level rho w^2 r^2, far
    below the E-sized stress of the linear theory."""
    from mpi4py import MPI
    from petsc4py import PETSc

    from pmm.analysis import Outputs
    from pmm.dynamic_stage import DynamicStage
    from pmm.io import Summary
    from pmm.problem import problem_from_scene
    from pmm.scene import load_scene

    (tmp_path / "spin.toml").write_text("""
[scene]
name = "spin"
gravity = 0.0
[mesh]
size = 0.45
[material]
young = 1.0e7
poisson = 0.3
density = 2000.0
[domain]
boundary = [[0.013, 0.021], [2.013, 0.021], [2.013, 2.021], [0.013, 2.021]]
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 1.0
time_step = 0.005
[output]
every = 100
[[probes]]
name = "corner"
point = [2.013, 2.021]
""")
    scene = load_scene(tmp_path / "spin.toml")
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    timings = {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0}
    stage = DynamicStage(scene, problem, disc, Outputs(tmp_path, "spin", MPI.COMM_SELF, False),
                         Summary(tmp_path / "summary.json", "spin", 1), MPI.COMM_SELF, timings,
                         0.0, world=PETSc.COMM_SELF)
    w = np.pi / 2
    c = np.array([1.013, 1.021])
    X = disc.grid.node_xy(disc.covers.node) - c
    stage.v = (w * np.stack([-X[:, 1], X[:, 0]], 1)).ravel()
    stage.run()
    h = np.loadtxt(tmp_path / "probes.csv", delimiter=",", skiprows=1)
    corner = np.array([1.0, 1.0])
    turned = np.array([-1.0, 1.0])
    np.testing.assert_allclose(h[-1, 1:3], turned - corner, atol=0.01)     # measured 5e-4
    assert np.abs(h[:, 3:6]).max() < 2000.0 * w**2 * 2.0                    # measured 1.4 kPa


def strip_scene(duration: float) -> str:
    """The strip of test_growth with a density, a [dynamic] table and two probes."""
    import sys
    sys.path.insert(0, str(Path(__file__).parent))
    from test_growth import STRIP

    return (STRIP.replace("FRACTURE", 'method = "interaction_integral"')
            .replace('[analysis]\ndynamic = "off"', "")
            .replace("tensile_strength = 1.0e3", "tensile_strength = 1.0e3\ndensity = 2000.0")
            + f"""[dynamic]
duration = {duration}
time_step = 0.004
[output]
every = 25
[[probes]]
name = "top"
point = [1.0, 4.0]
[[probes]]
name = "bottom"
point = [1.0, 0.5]
""")


def test_auto_takes_over_when_a_crack_cuts_the_body_apart(tmp_path):
    """The strip of test_growth: its crack runs across it, the static stage ends separated and
    the dynamic stage starts after the 3 static steps from the last stable static state (the
    first solve: event 2 is unstable, its crack did not arrest) carried onto the cut geometry
    (at rest): the first dynamic probe records are that solve's,
    and the first step does not kick the lower part (no load applied suddenly). The traction
    on the top pulls the upper part away (a = F / m: 0.51 m in 0.2 s, elastic waves on top);
    the lower part rings as the cut releases the ligament's stretch (of the order of its
    static displacement: that is the physics of the cut, not a start from rest)."""
    s = run(tmp_path, strip_scene(0.2))
    assert s["static"]["separated"] is True and s["static"]["steps"] == 3
    assert s["dynamic"]["offset"] == 3 and s["dynamic"]["time"] == pytest.approx(0.2)
    h = probes_csv(tmp_path)
    assert h[0, 0] == 3.0 and h[-1, 0] == pytest.approx(3.2)
    assert s["static"]["dynamic_start"]["static_step"] == 0
    for k, name in enumerate(("top", "bottom")):
        stable = [r for r in s["probes"][name] if r["stage"] == "static"][0]
        np.testing.assert_allclose(h[0, 1 + 5 * k:3 + 5 * k], stable["displacement"],
                                   rtol=1e-12, atol=1e-15)
    static_bottom = np.hypot(*h[0, 6:8])
    assert np.hypot(*(h[1, 6:8] - h[0, 6:8])) < 1e-3 * static_bottom   # measured 6e-5
    accel = 1.0e5 * 2.0 / (2000.0 * 2.0 * (4.0 - 2.03))      # traction force / upper mass
    assert h[-1, 2] - h[0, 2] == pytest.approx(accel * 0.2**2 / 2, rel=0.1)
    steps = [float(x) for x in
             __import__("re").findall(r'timestep="([^"]+)"',
                                      (tmp_path / "out_scene" / "strip.pvd").read_text())]
    assert steps[:4] == [0.0, 1.0, 2.0, 3.0] and steps[-1] == pytest.approx(3.2)


@pytest.mark.skipif(__import__("shutil").which("mpirun") is None, reason="needs mpirun")
def test_separated_start_on_two_ranks_equals_one_rank(tmp_path):
    """The strip's dynamic start from the carried static state: 2 ranks give 1 rank's probe
    histories (1e-6 relative)."""
    text = strip_scene(0.012)
    one = tmp_path / "one"
    two = tmp_path / "two"
    one.mkdir()
    two.mkdir()
    run(one, text)
    run(two, text, ranks=2)
    h1, h2 = probes_csv(one), probes_csv(two)
    assert h1.shape == h2.shape and len(h1) > 3
    scale = np.abs(h1[:, 1:]).max(axis=0)
    assert np.all(np.abs(h2[:, 1:] - h1[:, 1:]) <= 1e-6 * scale + 1e-12)


def test_on_starts_from_the_static_state(tmp_path):
    """static = true, dynamic = "on": the dynamic stage starts from the static equilibrium of
    the column (time offset 1, the static step) and stays there (measured: 1e-9 of it)."""
    text = column(COLUMN_T / 2, COLUMN_T / 40, 5).replace("static = false", "static = true")
    s = run(tmp_path, text)
    assert s["static"]["steps"] == 1 and s["dynamic"]["offset"] == 1.0
    static_top = s["probes"]["top"][0]["displacement"][1]
    assert static_top == pytest.approx(-COLUMN_SETTLEMENT, rel=0.02)
    h = probes_csv(tmp_path)
    assert h[0, 0] == 1.0
    np.testing.assert_allclose(h[:, 2], static_top, rtol=1e-6)


def test_without_static_stage_auto_runs_and_off_is_refused(tmp_path):
    s = run(tmp_path, free_body('dynamic = "auto"').replace("duration = 0.5", "duration = 0.1"))
    assert s["dynamic"]["steps"] == 10
    (tmp_path / "off.toml").write_text(free_body('dynamic = "off"'))
    res = run_cli(["off.toml", "--out", "out_off"], tmp_path)
    assert res.returncode == 2
    assert "analysis.dynamic" in res.stderr and "Traceback" not in res.stderr


def test_density_from_unit_weight_without_gravity_is_warned(tmp_path):
    """gravity = 0 with dynamic = "auto": the mass comes from unit_weight / 9.81, said in the
    summary's warnings; a material with no unit weight and no density fails the run."""
    text = (free_body('dynamic = "auto"').replace("[scene]\n", "[scene]\ngravity = 0.0\n")
            .replace("duration = 0.5", "duration = 0.05"))
    s = run(tmp_path, text)
    assert any("9.81" in w and "density" in w for w in s["warnings"])
    (tmp_path / "massless.toml").write_text(text.replace("unit_weight = 2.0e4\n", ""))
    res = run_cli(["massless.toml", "--out", "out_m"], tmp_path)
    assert res.returncode == 1 and "no mass" in res.stderr
