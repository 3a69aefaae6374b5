"""Outside checks, third pass: defects found, kept as strict expected failures so that the
fix shows (the marker must then go). Each test's docstring has its reproduction and what was
measured; the first is described here.

A block held by cohesion on an incline (28 degrees, a 1 m x 0.3 m block of 20 kN/m^3, so
W sin(alpha) = 2817 N/m against c x 1 m) at h = 0.05: c = 3000 stands, but c = 3300, 3600,
5000 and 8000 (1.2 to 2.8 times what holds it) fail the run with "the open-close iteration
cycles ... no state of the cycle is an equilibrium", the points at the block's downhill corner
flipping; so does phi = 20 with c = 3000. At h = 0.1 and 0.2, c = 5000 stands. More strength
must never lose the answer.
"""

from __future__ import annotations

import json
import os

import pytest

from runner import run_cli
from test_outside3 import incline

pytest.importorskip("petsc4py")


@pytest.mark.parametrize("phi, cohesion", [(0.0, 5.0e3), (20.0, 3.0e3)])
def test_a_block_held_by_cohesion_stands_at_a_fine_mesh(tmp_path, phi, cohesion):
    text = incline(phi, h=0.05, thick=0.3, cohesion=cohesion)
    (tmp_path / "coh.toml").write_text(text)
    done = run_cli(["coh.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-600:]        # today: exit 1, the states cycle
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"


TWO_CRACKS = """[scene]
name = "sl"
[mesh]
size = 0.6
origin = [0.0173, 0.0291]
[material]
young = 5.0e7
poisson = 0.3
unit_weight = 2.5e4
tensile_strength = 8.0e3
[domain]
boundary = [[0, 0], [37, 0], [37, 4], [22, 4], [20.2367, 14], [0, 14]]
[[cracks]]
points = [[18.2367, 14.0], [18.2367, 11.0]]
[[cracks]]
points = [[15.7367, 14.0], [15.7367, 12.0]]
[water]
level = 14.0
[fracture]
method = "interaction_integral"
growth_length = 2.4
max_events = 20
[joints]
friction_angle = 30.0
cohesion = 3.0e3
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
dynamic = "off"
"""


def test_a_slope_with_two_water_filled_tension_cracks_gets_an_answer(tmp_path):
    """The 10 m, 80 degree slope of test_outside3_slope with a second tension crack (2 m
    deep, 4.5 m behind the crest) and water to the crest: every h tried (0.8, 0.6, 0.4) ends
    with exit 1, "the open-close iteration cycles ... 1 point(s) flip (crack 2, x 15.74 to
    15.74, y 13.8 to 13.8) ... the least break of the joint law is 0.048 of the mean contact
    compression" (at h = 0.6 in the first solve; at 0.8 and 0.4 after 2 events). (The message
    then numbered that crack 2, where summary.json's tips and the reasons number it 1; every
    message now numbers cracks from 0, as summary.json does.)"""
    (tmp_path / "two.toml").write_text(TWO_CRACKS)
    done = run_cli(["two.toml", "--out", "out", "--quiet"], tmp_path)
    # the states no longer cycle; the column the second crack's path cuts off topples about
    # the toe, and with dynamic "off" its static solve says so (exit 1)
    assert done.returncode == 1, done.stderr[-600:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "failed" and s["static"]["separated"]
    assert s["error"].startswith("no static equilibrium: part 2 of body 'domain'")


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE3_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE3_SLOW=1")
def test_a_slipping_crack_under_overburden_stays_closed_at_a_finer_mesh(tmp_path):
    """test_outside3_cracks' slipping crack (a = 1, 45 degrees, phi = 20, c = 2 kPa) 6 m deep
    in a 12 m body at h = a/12: 3 of 106 face points open, the lower tip's nearest one among
    them, so it is reported open with K_I = 179 (1.1 % of |K_II| = 16310) and kinks by the
    open tip's local-symmetry step with T = -90 kPa, 12.9 degrees, instead of the closed
    tip's 70.5 (at h = a/8 both tips are closed and kink 70.5; so they are on the 8 m body at
    a/12, 0 to 2 points open). Found as a defect; with a node on each tip both tips are
    closed at h = a/12 too."""
    from test_outside3_cracks import slipping

    (tmp_path / "slip.toml").write_text(slipping(1.0, 45.0, 6.0, 20.0, 2.0e3, 1 / 12, 12.0))
    done = run_cli(["slip.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-600:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    for tip in s["tips"]:
        assert tip["closed"] is True and tip["K_I"] == 0.0
        assert tip["kink_deg"] == pytest.approx(70.53, abs=0.1)


def test_a_mass_without_static_equilibrium_says_why_its_factor_is_above_one(tmp_path):
    """test_outside3_slope's planar slope with water.exit = "standing" (2.5 m in the tension
    crack, standing on the plane to the toe), phi = 25, c = 63.8 kPa: Hoek & Bray's planar
    form (and the rigid block, on a path kinked by 5 cm: 1.498) give 1.5, and summary.json
    reports it, while the run fails with "no static equilibrium: part 2 ... slides along
    (0.8829, -0.4695)" (the uplift, 103 kPa at the toe, opens the plane there and the open
    points lose their cohesion; at c for 3.0 the open-close iteration cycles and no factor is
    reported). Found as a defect: the two answers contradicted each other without a word.
    Both stand (the limit equilibrium holds the whole plane to c and phi, the deformable model
    loses the opened toe), so the factor is kept and a warning says why they differ."""
    from scipy.optimize import brentq
    from test_outside3_slope import planar, standing_fs

    c = brentq(lambda c: standing_fs(2.5, c, 25.0) - 1.5, 0.0, 1e7)
    text = planar(2.5, c, 25.0).replace("[water]\n", '[water]\nexit = "standing"\n')
    (tmp_path / "st.toml").write_text(text)
    done = run_cli(["st.toml", "--out", "out", "--quiet"], tmp_path)
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    fs = s["static"]["factor_of_safety"]
    assert done.returncode == 1 and "no static equilibrium" in s["error"], s.get("error")
    assert fs == pytest.approx(1.5, abs=0.01)
    said = [w for w in s["warnings"] if "limit-equilibrium factor of safety of 1.5" in w]
    assert len(said) == 1 and "fails before its limit-equilibrium load" in said[0], s["warnings"]


def test_a_block_at_rest_on_an_incline_starts_the_dynamic_stage_settled(tmp_path):
    """test_outside3's block (E = 5e8 like the incline: no stiffness contrast) standing on
    28 degrees with phi = 35, dynamic = "on": the settling must end settled. Found as a
    defect (fixed by the settling's round-off stop): summary.json dynamic.start had settled false,
    pseudo_steps 40, out_of_balance_static 0.293, and the warning "... out of balance by 0.293
    of the loads ... (the out-of-balance force is still 1.3e-09 of the loads after 40
    pseudo-steps): the stage starts from the static state" (9.81e-10 in a 0.3 s run): the
    settling reached the round-off floor and was judged against 1e-10 (docs/scene.md,
    Settling the start). The block does stay (3 to 6 um in 0.3 s), so here it costs only the
    start's balance."""
    from test_outside3 import incline

    (tmp_path / "rest.toml").write_text(incline(35.0, "on", h=0.1, thick=0.3, duration=0.02))
    done = run_cli(["rest.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-600:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["dynamic"]["start"]["settled"] is True
