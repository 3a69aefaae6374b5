"""Outside checks, third pass: reliability of the static answer, judged only from what
``python -m pmm`` writes (exit status, summary.json) against limit equilibrium.

A block on a 28 degree incline 0.3 degree either side of its friction angle; a block resting
on a shelf with its centroid 0.05 m either side of the shelf's edge (it stands or topples
about the edge); supports that leave a rotation free (rollers in y on the left side, in x on
the top: the rotation about the top-left corner), driven by the weight and undriven by a
balanced load; the static stage handing a sliding block to the dynamic stage, which follows
the closed form of BENCHMARKS 10 with an energy that does not grow; bad input not tried
before (one line, exit 2, no traceback, on 1 and 2 ranks).
"""

from __future__ import annotations


import numpy as np
import pytest

from runner import run_cli, run_scene as run, toml_points as xy

pytest.importorskip("petsc4py")

G = 9.81


# -- a block on an incline, just either side of its friction angle ----------------------------------

ALPHA = 28.0


def incline(phi: float, dynamic: str = "off", h: float = 0.2, thick: float = 0.6,
            duration: float = 0.2, cohesion: float = 0.0) -> str:
    """A 1 m long block (``thick`` high, 20 kN/m^3) on a 28 degree incline (both E = 5e8),
    friction angle ``phi``; a probe at the block's centre."""
    a = np.radians(ALPHA)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o, L = np.array([0.013, 0.021]), 4.0
    A, B = o + [0.0, 0.3], o + [L, 0.3 + L * np.tan(a)]
    P = A + 0.4 * (B - A)
    block = [P, P + S, P + S + thick * N, P + thick * N]
    c = P + 0.5 * S + 0.5 * thick * N
    return f"""[scene]
name = "inc"
[mesh]
size = {h!r}
origin = [0.0031, 0.0077]
[materials.base]
young = 5.0e8
poisson = 0.25
unit_weight = 2.5e4
[materials.blk]
young = 5.0e8
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "base"
boundary = {xy([o, o + [L, 0.0], B, A])}
[[bodies]]
name = "block"
material = "blk"
boundary = {xy(block)}
[[supports]]
side = "bottom"
[joints]
friction_angle = {phi!r}
cohesion = {cohesion!r}
[analysis]
dynamic = "{dynamic}"
[dynamic]
duration = {duration!r}
time_step = 0.01
beta = 0.3025
gamma = 0.6
[output]
every = 10
[[probes]]
name = "c"
point = [{c[0]!r}, {c[1]!r}]
"""


def test_block_just_above_its_friction_angle_stands_and_just_below_has_no_equilibrium(tmp_path):
    """phi = 28.3 on 28 degrees: a completed static answer (`stands`); phi = 27.7: exit 1,
    status failed, "no static equilibrium" naming the block and its motion down the incline
    (-cos 28, -sin 28) = (-0.8829, -0.4695)."""
    s = run(tmp_path, incline(ALPHA + 0.3), "holds")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    assert s["contact"]["slip"] > 0                  # at the limit: most of the base slips
    s = run(tmp_path, incline(ALPHA - 0.3), "slides", status=1)
    assert s["status"] == "failed"
    assert s["error"].startswith("no static equilibrium: body 'block' slides along "
                                 "(-0.8829, -0.4695)")


def test_static_stage_hands_a_sliding_block_to_the_dynamic_stage(tmp_path):
    """analysis.dynamic = "auto", phi = 22 on 28 degrees: the static stage finds no
    equilibrium (static.equilibrium false, a warning saying so) and the dynamic stage slides
    the block from rest by g (sin a - cos a tan phi) t^2 / 2 (measured 0.13822 of 0.13824 m at
    0.5 s); the friction work is tan(phi) W cos(a) d (measured 295.89 of 295.9 J) and the
    energy total does not grow (0 at the start, then -2.3 to -3.3 J)."""
    phi = 22.0
    s = run(tmp_path, incline(phi, "auto", h=0.1, thick=0.3, duration=0.5), "auto")
    assert s["status"] == "completed"
    assert s["static"]["equilibrium"] is False
    assert any("no static equilibrium: body 'block' slides along (-0.8829, -0.4695)" in w
               and "the dynamic stage takes over" in w for w in s["warnings"])
    a, mu = np.radians(ALPHA), np.tan(np.radians(phi))
    h = np.array([[r["time"], *r["displacement"]] for r in s["probes"]["c"]
                  if r["stage"] == "dynamic"])
    t = h[:, 0] - h[0, 0]
    assert t[-1] == pytest.approx(0.5)
    d = -(h[:, 1:3] @ [np.cos(a), np.sin(a)])
    exact = G * (np.sin(a) - np.cos(a) * mu) * t**2 / 2
    assert np.abs(d - exact).max() < 1e-3 * exact[-1]
    energy = s["dynamic"]["energy"]
    W = 2.0e4 * 0.3 * 1.0
    assert energy[-1]["friction"] == pytest.approx(mu * W * np.cos(a) * d[-1], rel=2e-3)
    total = np.array([e["total"] for e in energy])
    work = abs(energy[-1]["gravity"])                   # J: the weight's work, 396
    assert total.max() <= total[0] + 1e-9 * work
    assert np.diff(total).max() < 1e-3 * work           # measured: rises of 0.26 J at most


# -- a block on a shelf: stands or topples about the edge -------------------------------------------

def shelf(x0: float) -> str:
    """A 2.2 m x 0.4 m block on a fixed 2 m wide base, from x0: its centroid at x0 + 1.1,
    the base's edge at x = 2; friction 40 degrees (no sliding)."""
    return f"""[scene]
name = "shelf"
[mesh]
size = 0.1
origin = [0.013, 0.007]
[materials.rock]
young = 1.0e8
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
[[bodies]]
name = "shelf"
material = "rock"
boundary = [[{x0!r}, 1.0], [{x0 + 2.2!r}, 1.0], [{x0 + 2.2!r}, 1.4], [{x0!r}, 1.4]]
[[supports]]
body = "base"
[joints]
friction_angle = 40.0
[analysis]
dynamic = "off"
"""


def test_block_over_an_edge_stands_or_topples_with_its_centroid(tmp_path):
    """Centroid 0.05 m inside the edge: it stands; 0.05 m beyond: exit 1, "no static
    equilibrium", the block rotating clockwise about the edge (2, 1)."""
    s = run(tmp_path, shelf(0.85), "inside")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    s = run(tmp_path, shelf(0.95), "beyond", status=1)
    msg = s["error"]
    assert msg.startswith("no static equilibrium: body 'shelf' rotates clockwise about (")
    cx, cy = (float(v) for v in msg.split("about (")[1].split(")")[0].split(","))
    assert abs(cx - 2.0) < 0.05 and abs(cy - 1.0) < 0.05


# -- supports that leave a rotation free ------------------------------------------------------------

def free_rotation(gravity: bool) -> str:
    """A 4 x 2 m block on rollers: y held on its left side, x on its top; what is free is the
    rotation about the top-left corner (0, 2). Without gravity, loads whose moment about that
    corner is zero: -1 kPa down on the bottom (4 kN at x = 2), +1 kPa up on the right side
    (2 kN at x = 4)."""
    loads = "" if gravity else """[[loads]]
side = "bottom"
traction = [0.0, -1.0e3]
[[loads]]
side = "right"
traction = [0.0, 1.0e3]
"""
    return f"""[scene]
name = "rot"
gravity = {9.81 if gravity else 0.0!r}
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0, 0], [4, 0], [4, 2], [0, 2]]
[[supports]]
side = "left"
fix = "y"
[[supports]]
side = "top"
fix = "x"
{loads}[analysis]
dynamic = "off"
"""


def test_a_free_rotation_driven_by_the_weight_fails_and_an_undriven_one_warns(tmp_path):
    s = run(tmp_path, free_rotation(True), "driven", status=1)
    assert s["status"] == "failed"
    assert s["error"].startswith("no static equilibrium: body 'domain' rotates clockwise "
                                 "about (0, 2)")
    s = run(tmp_path, free_rotation(False), "undriven")
    assert s["status"] == "completed"
    assert s["warnings"] == ["body 'domain' rotates about (0, 2), and no load acts along it: "
                             "its mean motion is set to zero"]


# -- bad input not tried before ---------------------------------------------------------------------

BOX = """[scene]
name = "box"
[mesh]
size = 1.0
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]
"""
BAD = {
    "supports: a static analysis needs at least one [[supports]] entry": BOX,
    "water.start_level: ": BOX + '[[supports]]\nside = "bottom"\n[[cracks]]\n'
                           'points = [[5, 5], [5, 3]]\n[water]\nlevel = 4.0\n'
                           'start_level = 4.5\nincrements = 2\n',
    "interfaces: ": BOX + '[[supports]]\nside = "bottom"\n[[interfaces]]\n'
                          'bodies = ["domain", "domain"]\n',
    "cracks[0].points: ": BOX + '[[supports]]\nside = "bottom"\n[[cracks]]\n'
                                'points = [[12, 1], [14, 1]]\n',
    "fracture.r0: ": BOX + '[[supports]]\nside = "bottom"\n[[cracks]]\n'
                           'points = [[5, 5], [5, 3]]\n[fracture]\nr0 = -0.1\n',
    "dynamic.time_step: ": BOX + '[[supports]]\nside = "bottom"\n[analysis]\n'
                                 'dynamic = "on"\n[dynamic]\ntime_step = 0.0\n',
    "materials.rock.young: ": BOX.replace("[material]", "[materials.rock]").replace(
        "young = 1.0e7", 'young = "1e7"') + '[[supports]]\nside = "bottom"\n',
}


@pytest.mark.parametrize("message", list(BAD))
def test_more_bad_input_is_one_line_naming_file_and_key(tmp_path, message):
    (tmp_path / "bad.toml").write_text(BAD[message])
    done = run_cli(["bad.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pmm: error: bad.toml: " + message), lines
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out" / "summary.json").exists()


def test_a_run_failure_on_two_ranks_ends_both_with_status_1(tmp_path):
    """The toppling block on 2 ranks: exit 1 on every rank (mpirun reports it once), one
    summary.json, failed, with the same motion as on one rank."""
    s = run(tmp_path, shelf(0.95), "beyond2", status=1, ranks=2)
    assert s["status"] == "failed" and s["ranks"] == 2
    assert s["error"].startswith("no static equilibrium: body 'shelf' rotates clockwise about")


# -- a body with no support at all, among supported ones --------------------------------------------

FLOATING = """[scene]
name = "float"
[mesh]
size = 0.2
origin = [0.013, 0.007]
[material]
young = 1.0e8
poisson = 0.25
unit_weight = 2.0e4
[[bodies]]
name = "base"
boundary = [[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [0.0, 1.0]]
[[bodies]]
name = "floater"
boundary = [[1.0, 3.0], [2.0, 3.0], [2.0, 3.5], [1.0, 3.5]]
[[supports]]
body = "base"
[analysis]
dynamic = "DYNAMIC"
[dynamic]
duration = 0.3
time_step = 0.01
[[probes]]
name = "f"
point = [1.5, 3.25]
"""


def test_a_body_touching_nothing_has_no_static_answer_and_then_falls_freely(tmp_path):
    """A block 2 m above a supported base: with dynamic = "off", exit 1, "free to move in y
    (pushed towards -y)"; with "auto", the dynamic stage takes over and it falls by g t^2 / 2
    to round-off (measured 7e-14 m), stress free."""
    s = run(tmp_path, FLOATING.replace("DYNAMIC", "off"), "off", status=1)
    assert s["error"].startswith("no static equilibrium: body 'floater' is free to move in y "
                                 "(pushed towards -y)")
    s = run(tmp_path, FLOATING.replace("DYNAMIC", "auto"), "auto")
    assert s["static"]["equilibrium"] is False and s["dynamic"]["steps"] == 30
    h = np.array([[r["time"], *r["displacement"], *r["stress"]] for r in s["probes"]["f"]
                  if r["stage"] == "dynamic"])
    t = h[:, 0] - h[0, 0]
    assert np.abs(h[:, 2] + G * t**2 / 2).max() < 1e-9
    assert np.abs(h[:, 1]).max() < 1e-9 and np.abs(h[:, 3:]).max() < 1e-3


def test_a_block_resting_on_one_corner_has_no_static_answer(tmp_path):
    """A 0.8 m square turned by 30 degrees, one corner on a fixed base, friction 40: no edge
    touches the base, so nothing is sampled for contact and the static solve says the block
    is free to fall (exit 1, "free to move in y (pushed towards -y)"): no completed answer,
    though the motion named is a fall through the base, not the topple about the corner a
    real block makes."""
    t = np.radians(30.0)
    c0 = np.array([2.0, 1.0])
    e1, e2 = np.array([np.cos(t), np.sin(t)]), np.array([-np.sin(t), np.cos(t)])
    square = [c0, c0 + 0.8 * e1, c0 + 0.8 * (e1 + e2), c0 + 0.8 * e2]
    text = shelf(0.85).replace(
        "boundary = [[0.85, 1.0], [3.0500000000000003, 1.0], [3.0500000000000003, 1.4], "
        "[0.85, 1.4]]", f"boundary = {xy(square)}")
    assert xy(square) in text
    s = run(tmp_path, text, "corner", status=1)
    assert s["status"] == "failed"
    assert s["error"].startswith("no static equilibrium: body 'shelf' is free to move in y "
                                 "(pushed towards -y)")
