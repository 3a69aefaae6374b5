"""A static answer is a proven equilibrium, also after a crack path cuts a free mass off.

With ``analysis.dynamic = "off"`` no dynamic stage takes over a mass that a grown path cuts
off, so the static stage solves the cut geometry (pmm.static_stage StaticStage._solve_cut):
the path's new faces in contact with the crack's joints, the water as loaded. Held: the run
completes with that solved state as its last step (outcome ``separated``, the reason says the
mass is held in equilibrium on the path). Free: exit 1, ``status`` "failed", outcome
``failed``, the error says "no static equilibrium" and names the motion, the summary keeps the
events, the critical water level and the factor of safety, the cut geometry is written.
Before, both ended "completed", outcome "separated", the cut geometry unsolved.

The scene: a 12 m slope (face 82 degrees, a 3 m tension crack 2.5 m behind the crest edge,
E = 5e7, nu = 0.28, 22 kN/m^3, strength 10 kPa, joints phi 30 and c = 3 kPa, h = 0.8), rain
from 13 m. Measured (one rank): with the interaction integral (water to 15 m in 0.5 m steps)
growth starts at 14.5 m and 6 events cut a mass off out at the toe, factor of safety 11.701
(rigid block); the cut's static solve holds it (5 of 112 contact points of the path closed),
the probe on the mass at (0.76196, 0.15921) m in the cut's step 9 (the linear answer; beyond
small strain, as the warning says). With sampled stress (water to 17 m) growth starts at
15.5 m and 4 events cut a mass off, factor 0.3066: the solve finds it sliding along
(0.8594, -0.5112). (12.048, (0.76067, 0.15877) and 0.3071 before the interaction integral's
body-force term took its tip-centred quadrature: the paths' kinks moved.)
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli, toml_points

pytest.importorskip("petsc4py")

XC = 25.0 - 12.0 / np.tan(np.radians(82.0))          # the crest edge

#: the measured one-rank answers (see the module's docstring)
HELD_FACTOR = 11.700533059254852
HELD_MASS = (0.761964451672037, 0.1592057570641646)
SLIDES_FACTOR = 0.3066463638497712
#: how close a run comes to the stored answers: they were measured on one machine, and another
#: machine's floating-point kernels (BLAS, MUMPS) move them by round-off (3e-10 seen on the
#: sliding factor); 1 and 2 ranks of one run agree to 1e-11 (tests/mpi/test_cutoff_mpi.py)
STORED_REL = 1e-8


def slope(method: str = "interaction_integral", top: float = 15.0, increments: int = 4,
          dynamic: str = "off") -> str:
    """The rain slope of the docstring, water 13 m to ``top`` in ``increments`` rises."""
    return f"""[scene]
name = "cut"
[mesh]
size = 0.8
origin = [0.0173, 0.0291]
[material]
young = 5.0e7
poisson = 0.28
unit_weight = 2.2e4
tensile_strength = 1.0e4
[domain]
boundary = {toml_points([(0, 0), (45, 0), (45, 4), (25, 4), (XC, 16), (0, 16)])}
[[cracks]]
points = {toml_points([(XC - 2.5, 16.0), (XC - 2.5, 13.0)])}
[water]
level = {top!r}
start_level = 13.0
increments = {increments}
[fracture]
method = "{method}"
growth_length = 2.4
[joints]
friction_angle = 30.0
cohesion = 3.0e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
[[probes]]
name = "mass"
point = [23.0, 10.0]
[analysis]
dynamic = "{dynamic}"
"""


HELD = slope()
SLIDES = slope("sampled_stress", 17.0, 8)


def run(tmp_path, text: str, name: str):
    """(exit status, summary, what was printed) of the command line on one rank."""
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", name, "--quiet"], tmp_path)
    summary = json.loads((tmp_path / name / "summary.json").read_text())
    return done.returncode, summary, done.stdout + done.stderr


def steps_written(tmp_path, name: str) -> list[str]:
    """The files of the pieces' series, in order."""
    pvd = (tmp_path / name / f"{name}.pvd").read_text()
    return [line.split('file="')[1].split('"')[0] for line in pvd.splitlines() if 'file="' in line]


def test_a_mass_held_on_its_path_completes_with_the_solved_cut(tmp_path):
    status, s, printed = run(tmp_path, HELD, "cut")
    st = s["static"]
    assert status == 0 and s["status"] == "completed", printed[-2000:]
    assert st["outcome"] == "separated" and st["separated"]
    assert st["critical_water_level"] == 14.5 and len(s["events"]) == 6
    assert st["factor_of_safety"] == pytest.approx(HELD_FACTOR, rel=STORED_REL)
    assert st["reason"].startswith("separated: a crack path cut the body into 2 parts after "
                                   "6 event(s) at water level 14.5 m; factor of safety 11.701")
    assert ("; the cut-off mass is held in equilibrium on the path (analysis.dynamic = \"off\""
            in st["reason"])
    assert ": 5 of 112 contact points of crack 0 closed)" in st["reason"]
    assert st["dynamic_start"] is None and s["dynamic"]["steps"] == 0
    # the cut is a solved step: the probe's record there is the equilibrium's
    last = s["probes"]["mass"][-1]
    assert (last["stage"], last["step"]) == ("static", st["steps"] - 1) == ("static", 9)
    assert last["displacement"] == pytest.approx(HELD_MASS, rel=STORED_REL)
    assert len(steps_written(tmp_path, "cut")) == st["steps"] == 10
    assert s["contact"]["open"] + s["contact"]["stick"] + s["contact"]["slip"] > 0


def test_a_sliding_mass_fails_with_no_static_equilibrium(tmp_path):
    status, s, printed = run(tmp_path, SLIDES, "cut")
    st = s["static"]
    assert status == 1 and s["status"] == "failed"
    assert "Traceback" not in printed
    error = s["error"]
    assert error.startswith("no static equilibrium: part 2 of body 'domain' near (22.69, 10.73) "
                            "slides along (0.8594, -0.5112)")
    assert ("; on the cut geometry: a crack path cut the body into 2 parts after 4 event(s) at "
            "water level 15.5 m; factor of safety 0.307 (rigid block); with analysis.dynamic = "
            "\"off\" no dynamic stage takes over") in error
    assert error in printed
    assert st["outcome"] == "failed" and st["reason"] == error
    # the summary still says what happened before
    assert st["separated"] and st["critical_water_level"] == 15.5 and len(s["events"]) == 4
    assert st["events"] == 4 and all(e["unstable"] for e in s["events"][-1:])
    assert st["factor_of_safety"] == pytest.approx(SLIDES_FACTOR, rel=STORED_REL)
    assert st["safety"]["method"] == "rigid block"
    assert st["dynamic_start"] is None
    # the cut geometry is written unsolved, the last equilibrium (the first solve at 15.5 m,
    # step 5) carried onto it: one probe record per written step, the cut's the state its
    # frame shows (there was none before)
    assert len(steps_written(tmp_path, "cut")) == st["steps"] == 10
    rec = s["probes"]["mass"]
    assert [(r["stage"], r["step"]) for r in rec] == [("static", k) for k in range(10)]
    assert rec[9]["displacement"] == pytest.approx(rec[5]["displacement"], rel=1e-9)
    assert rec[9]["stress"] == pytest.approx(rec[5]["stress"], rel=1e-6)
    assert rec[9]["displacement"] != pytest.approx(rec[8]["displacement"], rel=1e-3)


def test_with_dynamic_auto_the_same_cut_goes_to_the_dynamic_stage(tmp_path):
    """Nothing changes with "auto": the cut is not solved statically; the dynamic stage starts
    from the last equilibrium carried onto it (0.02 s of it here)."""
    text = slope("sampled_stress", 17.0, 8, dynamic="auto") + """[dynamic]
duration = 0.02
time_step = 0.01
"""
    status, s, printed = run(tmp_path, text, "cut")
    st = s["static"]
    assert status == 0 and s["status"] == "completed", printed[-2000:]
    assert st["outcome"] == "separated" and "held in equilibrium" not in st["reason"]
    assert st["factor_of_safety"] == pytest.approx(SLIDES_FACTOR, rel=STORED_REL)
    assert st["dynamic_start"]["cause"] == "separated" and s["dynamic"]["steps"] == 2


def test_on_two_bodies_the_reason_counts_the_cut_body_s_parts(tmp_path):
    """tests/test_outside5_layers.py's slope of soil on rock with dynamic "off": the path cuts
    body 'top' into 2 parts (3 parts of the material, ``bodies``; the reason said "cut the
    body into 3 parts"), and the column cut off stands on the rock: the cut's static solve
    holds it there (none of the path's 38 contact points closed, 244 of the 248 between the
    bodies), so the run completes."""
    from test_outside5_layers import SCENE

    status, s, printed = run(tmp_path, SCENE.replace('dynamic = "auto"', 'dynamic = "off"'),
                             "lay")
    st = s["static"]
    assert status == 0 and s["status"] == "completed", printed[-2000:]
    assert s["bodies"] == 3 and st["separated"] and st["factor_of_safety"] is None
    assert st["reason"].startswith("separated: a crack path cut body 'top' into 2 parts after "
                                   "1 event(s) at water level 15 m; the mass crack 0 cuts off "
                                   "rests on body 'base' too")
    assert "the cut-off mass is held in equilibrium on another body (" in st["reason"]
    assert ": 0 of 38 contact points of crack 0, 244 of 248 between bodies closed)" in st["reason"]
