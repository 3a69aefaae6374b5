"""Water in a crack that runs through to a lower exit drains there (pmm.fem.tractions
crack_water), and the deformable model and the rigid block see the same water.

examples/slope_slanted.toml separated with standing water (gamma_w (level - y) on every face,
100 kPa at an exit open on the face): the rigid block then held by a 4 % margin of moment about
the exit corner (weight 2.745 MN m/m against the water's 2.631), carried at the tip of a 20
degree sliver of ground, while the deformable model toppled over that lip even at rest. With
the exit drained as Hoek & Bray take it, the margin is 1.61 and both hold the block.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import shapely

from pmm.fem.tractions import crack_water
from pmm.problem import CrackData, MaterialData, Problem
from pmm.stability import factor_of_safety, split_at_level
from pmm.verify import builders as B

PETSc = pytest.importorskip("petsc4py.PETSc")

H, PSI_F, PSI_P, Z, ZW, C, PHI, GAMMA, GW = 30.0, 60.0, 30.0, 15.0, 3.75, 20e3, 30.0, 25e3, 9810.0


def priest_problem(h: float = 2.0, tip: bool = False, level: float = H - Z + ZW) -> Problem:
    """Priest's slope (BENCHMARKS 14) facing +x, toe at the origin, its crack path (mouth,
    tension crack bottom, toe) cut through (or, with ``tip``, stopping short of the toe)."""
    crest = (-H / np.tan(np.radians(PSI_F)), H)
    xb = -(H - Z) / np.tan(np.radians(PSI_P))
    body = shapely.orient_polygons(shapely.Polygon(
        [(-80, -10), (20, -10), (20, 0), (0, 0), crest, (-80, H)]))
    end = np.array([0.0, 0.0]) if not tip else np.array([0.5 * xb, 0.5 * (H - Z)])
    crack = CrackData(np.array([[xb, H], [xb, H - Z], end]), water=True, grow=False)
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e9, 0.25, GAMMA)], cracks=[crack],
                   water_level=level, water_unit_weight=GW)


def test_a_crack_shut_at_a_tip_holds_standing_water():
    water = crack_water(priest_problem(tip=True), 0)
    assert water.drained is None
    y = np.array([14.0, 10.0, 5.0])
    x = np.column_stack([np.full(3, -25.98), y])
    assert water.pressure(x) == pytest.approx(GW * (H - Z + ZW - y))


def test_a_through_crack_whose_exit_is_above_the_level_holds_its_water():
    problem = priest_problem()
    assert crack_water(problem, 0).drained is not None
    # with the water below the exit (the toe) the crack cannot drain: it stands (here dry)
    dry = crack_water(priest_problem(level=-1.0), 0)
    assert dry.drained is None and not dry.pressure(np.array([[-10.0, 5.0]])).any()


def test_the_drained_exit_is_hoek_and_bray_s_water_and_their_factor():
    problem = priest_problem()
    water = crack_water(problem, 0)
    xb = -(H - Z) / np.tan(np.radians(PSI_P))
    # hydrostatic in the tension crack, gamma_w z_w at its bottom, linear to zero at the toe
    crack_pts = np.array([[xb, H - Z + ZW / 2], [xb, H - Z], [xb / 2, (H - Z) / 2], [0.0, 0.0]])
    assert water.pressure(crack_pts) == pytest.approx([GW * ZW / 2, GW * ZW, GW * ZW / 2, 0.0],
                                                      abs=1e-6)
    mass = np.array([[0.0, 0.0], [-H / np.tan(np.radians(PSI_F)), H], [xb, H], [xb, H - Z]])
    surface, = split_at_level(problem.cracks[0].points, problem.water_level)
    r = factor_of_safety(mass, surface, C, np.tan(np.radians(PHI)), water.pressure(surface),
                         GAMMA)
    assert r.method == "planar (Hoek & Bray)"
    assert r.factor == pytest.approx(1.049, abs=5e-4)          # Priest: FS = 1.049


def mass_loads(problem: Problem):
    """The model's water on the detached mass: resultant and moment about the exit, from the
    assembled face loads (the covers' nodes reproduce x, so sum (x_k - x0) x f_k is exact)."""
    from pmm.discretize import discretize
    from pmm.geometry.covers import part_labels
    from pmm.static_assembly import assemble_static
    disc = discretize(problem)

    def load(face_loads: bool) -> np.ndarray:
        a = assemble_static(problem, disc, PETSc.COMM_SELF, face_loads=face_loads)
        b = a.b.getArray().copy().reshape(-1, 2)
        a.destroy()
        return b

    f = load(True) - load(False)
    parts = part_labels(disc.covers)
    mass = np.argmin(np.bincount(parts, weights=disc.pieces.area))
    on = np.zeros(disc.covers.n, bool)
    on[disc.covers.piece_covers[parts == mass].ravel()] = True
    r = disc.grid.node_xy(disc.covers.node)[on] - problem.cracks[0].points[-1]
    return f[on].sum(0), float(np.sum(r[:, 0] * f[on, 1] - r[:, 1] * f[on, 0]))


def rigid_block_water(problem: Problem):
    """The water the factor of safety puts on the mass: resultant and moment about the exit."""
    from pmm.stability import _segment_water
    path = problem.cracks[0].points
    surface, = split_at_level(path, problem.water_level)
    normal, force, at, _ = _segment_water(surface, crack_water(problem, 0).pressure(surface))
    w = normal * force[:, None]          # the mass lies left of the path (mouth to toe)
    r = at - path[-1]
    return w.sum(0), float(np.sum(r[:, 0] * w[:, 1] - r[:, 1] * w[:, 0]))


def test_the_model_and_the_rigid_block_take_the_same_drained_water():
    problem = priest_problem(h=1.5)
    F, M = mass_loads(problem)
    F_lp, M_lp = rigid_block_water(problem)
    # Hoek & Bray's V and U, resolved: V = gamma_w z_w^2 / 2 horizontal, U normal to the plane
    A = (H - Z) / np.sin(np.radians(PSI_P))
    V, U = GW * ZW**2 / 2, GW * ZW * A / 2
    n = np.array([np.sin(np.radians(PSI_P)), np.cos(np.radians(PSI_P))])
    assert F_lp == pytest.approx(np.array([V, 0.0]) + U * n, rel=1e-9)
    assert F == pytest.approx(F_lp, rel=2e-3)
    assert M == pytest.approx(M_lp, rel=2e-3)


#: the supports, the probe and the dynamic stage of the seat scenes here
SEAT_REST = """[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
fix = "xy"
[[probes]]
name = "mass"
point = [5.0, 3.0]
[analysis]
dynamic = "on"
[dynamic]
duration = 0.2
time_step = 0.01
beta = 0.3025
gamma = 0.6
"""


def seat_text(path: str, phi: float) -> str:
    """B.seat_scene with water to the crest, on a roller on the left, moving for 0.2 s."""
    return B.seat_scene(path, phi, water_level=5.0, gravity=9.81, rest=SEAT_REST)


#: a column in a seat: down 3.8 m, dipping to 0.6 below the toe (1.0), up to the face at 1.45
IN_SEAT = B.SEAT_IN_SEAT
#: a column on a plane dipping 34 degrees out of the face
ON_PLANE = B.SEAT_ON_PLANE


def seat_scene(path: str, phi: float = 28.0):
    from pmm.scene import parse_scene
    return parse_scene(tomllib.loads(seat_text(path, phi)))


def safety(scene):
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.static_stage import separated_safety
    problem = problem_from_scene(scene)
    return separated_safety(scene, problem, discretize(problem), 0)[0]


def mass_motion(tmp_path, path: str, phi: float = 28.0) -> tuple[float, float]:
    """(how far the probe on the mass moves in the dynamic stage, factor of safety)."""
    import json
    from runner import run_cli
    (tmp_path / "seat.toml").write_text(seat_text(path, phi))
    res = run_cli(["seat.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    m = [r["displacement"] for r in s["probes"]["mass"] if r["stage"] == "dynamic"]
    return float(np.hypot(*np.subtract(m[-1], m[0]))), s


def test_a_drained_column_in_its_seat_is_held_by_both(tmp_path):
    fs = safety(seat_scene(IN_SEAT))
    assert fs.method == "rigid block" and fs.factor == 100.0        # the cap: held in its seat
    move, s = mass_motion(tmp_path, IN_SEAT)
    assert s["static"]["outcome"] == "stands"          # the contact iteration settles at rest
    assert move < 2e-3                                 # and the dynamic stage keeps it there


def test_a_column_on_a_plane_with_a_factor_below_one_slides_out(tmp_path):
    fs = safety(seat_scene(ON_PLANE, phi=20.0))
    assert 0.0 < fs.factor < 1.0
    move, s = mass_motion(tmp_path, ON_PLANE, phi=20.0)
    assert s["static"].get("equilibrium") is False     # no static equilibrium: it moves
    assert move > 5e-3


#: examples/slope_slanted.toml's path when it separates (h = 0.4, 16 m of water, 13 events)
SLANTED = np.array([[27.0, 20.0], [27.7, 16.1], [26.657, 15.506], [26.869, 14.325],
                    [26.827, 13.126], [26.82, 11.926], [26.884, 10.728], [27.097, 9.547],
                    [27.388, 8.383], [27.751, 7.239], [28.235, 6.141], [28.861, 5.117],
                    [29.736, 4.296], [30.912, 4.538], [31.243, 5.768]])


def test_the_slanted_column_is_held_by_a_wider_margin_once_its_exit_drains():
    """Its rigid block is held in the seat at any strength either way (FS 100), but with
    standing water only by 4 % of moment about the exit corner, the tip of a 20 degree sliver
    of ground; drained, by 61 %."""
    from pmm.stability import FS_CAP, _segment_water, polygon_area_centroid
    body = shapely.Polygon([[0, 0], [60, 0], [60, 5], [31.31, 5], [30, 20], [0, 20]])
    problem = Problem(h=0.4, bodies=[shapely.orient_polygons(body)], body_material=np.array([0]),
                      materials=[MaterialData(71.82e6, 0.3, 23.6e3)],
                      cracks=[CrackData(SLANTED, water=True, grow=False)], water_level=16.0)
    cut = shapely.LineString(np.vstack([SLANTED[:1] + [0, 0.05], SLANTED[1:-1],
                                        SLANTED[-1:] + [0.01, 0.04]]))
    from shapely.ops import split
    mass = min(shapely.get_parts(split(body, cut)), key=lambda g: g.area)
    ring = shapely.get_coordinates(mass.exterior)[:-1]
    area, centroid = polygon_area_centroid(ring)
    exit_ = SLANTED[-1]
    restoring = (exit_[0] - centroid[0]) * 23.6e3 * area
    surface, c, t = split_at_level(SLANTED, 16.0, 3.59e3, np.tan(np.radians(28.0)))
    ratio = {}
    for name, p in [("standing", GW * np.maximum(16.0 - surface[:, 1], 0.0)),
                    ("drained", crack_water(problem, 0).pressure(surface))]:
        assert factor_of_safety(ring, surface, c, t, p, 23.6e3).factor == FS_CAP
        normal, force, at, _ = _segment_water(surface, p)
        w = normal * force[:, None]                    # the mass lies left of the path
        r = at - exit_
        ratio[name] = restoring / -np.sum(r[:, 0] * w[:, 1] - r[:, 1] * w[:, 0])
    assert ratio["standing"] == pytest.approx(1.043, abs=0.01)
    assert ratio["drained"] == pytest.approx(1.61, abs=0.02)
    assert crack_water(problem, 0).pressure(exit_[None])[0] == 0.0


def test_exit_standing_keeps_the_water_at_the_level_down_to_the_exit():
    import dataclasses
    from pmm.scene import SceneError
    problem = dataclasses.replace(priest_problem(), water_exit="standing")
    water = crack_water(problem, 0)
    assert water.drained is None
    assert water.pressure(np.array([[0.0, 0.0]]))[0] == pytest.approx(GW * (H - Z + ZW))
    scene = seat_scene(IN_SEAT)
    assert scene.water.exit == "drained"
    from pmm.scene import parse_scene
    text = seat_text(IN_SEAT, 28.0).replace("level = 5.0", "level = 5.0\nexit = \"open\"")
    with pytest.raises(SceneError, match="water.exit"):
        parse_scene(tomllib.loads(text))
