"""Outside checks, fourth pass: what the dynamic stage gets wrong on a dropped block, and a
factor of safety, each a strict expected failure with its reproduction, in files this pass does
not own (the dynamic solver and the contact in motion, pmm/solvers/dynamic.py and
pmm/contact/motion.py; the dynamic stage's records, pmm/dynamic_stage.py; the VTK writer,
pmm/io/vtk.py; the factor of safety, pmm/stability.py).

The scene is test_outside4_dynamics' ``drop``: a 0.6 x 0.4 m block (E = 2e7, 18 kN/m^3) h0
above a fixed 3 x 0.5 m ground (E = 5e9), h = 0.2, friction 30, from rest at t = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_cli, run_scene as run
from test_outside4_static import halves
from test_outside4_dynamics import (DROP_H0, DROP_WEIGHT, DROP_LENGTH, G, drop, face_steps,
                                    history, series)

pytest.importorskip("petsc4py")

IMPACT = DROP_WEIGHT * DROP_H0           # J per m: the kinetic energy at the impact


def test_with_the_default_newmark_a_dropped_block_does_not_rebound_above_its_start(tmp_path):
    """beta = 1/4, gamma = 1/2 (the defaults), dt = 0.005. An elastic block may bounce, but
    never higher than it fell from. It gained +1584 J of the 2160 J impact and rebounded 0.263 m
    above its start when the contact force was taken at both ends of a step; with it at the
    step's end (pmm.dynamic_stage, gamma = 2 beta) measured: the total at most 1e-9 J, -882 J
    at 0.7 s, the centre never above its start (0.488 m below it at 0.7 s)."""
    s = run(tmp_path, drop(DROP_H0, 0.7, beta=0.25, gamma=0.5), "drop")
    h = history(s, "c")
    assert h[:, 2].max() <= 1e-6
    assert max(e["total"] for e in s["dynamic"]["energy"]) < 1e-3 * IMPACT


@pytest.mark.xfail(strict=True, reason="beta = 0.3025, gamma = 0.6 (docs/scene.md: 'keeps the "
                   "total energy', for bodies in contact) gains 24 J at the landing with dt = "
                   "0.005 and the block rebounds 5 mm above its start (dt = 0.001: no gain)")
def test_with_the_damped_newmark_a_landing_gains_no_energy(tmp_path):
    """beta = 0.3025, gamma = 0.6, dt = 0.005: measured total up to +355 J during the impact
    (written every 6 steps), +24.2 J after it; the centre 5.2 mm above its start at 0.64 s.
    At dt = 0.001 the total never rises (0 to -762 J) and the block rebounds to 0.18 m below
    its start."""
    s = run(tmp_path, drop(DROP_H0, 0.66, every=6), "drop")
    h = history(s, "c")
    assert max(e["total"] for e in s["dynamic"]["energy"]) < 1e-3 * IMPACT
    assert h[:, 2].max() <= 1e-6


@pytest.mark.xfail(strict=True, reason="after a landing the contact stresses in the crack-face "
                   "series no longer carry the block at rest: their resultant is 93 % of its "
                   "weight after a 0.1 m drop and 48 % after 0.5 m, 100.0 % when it is placed on "
                   "the ground (the penetration p/(2 k_n) instead of p/k_n after 0.5 m)")
def test_the_contact_of_a_landed_block_at_rest_carries_its_weight(tmp_path):
    """Beta 1/2, gamma 1 (damped), dropped from 0.1 m: at rest at 0.5 s (to 3e-8 m), yet the
    sum over the crack-face segments of sigma_n x length is 4030 N/m of its 4320 (placed on
    the ground, h0 = 0: 4320.2; the static solve: 4320.0). Dropped from 0.5 m and at rest at
    1 s: 2089 N/m, sigma_n 3270 and 4611 Pa on the ground's and the block's points against
    W / L = 7200 Pa, the penetration 3.5e-7 m against p / k_n = 7.2e-7 m. Not a pair counted
    twice (26 pairs, each sample point once, their weights summing to L): the contact force
    alternates step to step, 0.933 and 1.067 W at 0.5 s (0.48 and 1.52 W after the 0.5 m drop),
    its mean W to 1e-3, inertia carrying the rest: a vertical mode on the penalty springs
    (omega dt = 18.6) that this Newmark damps by about 2 % a step, kept going by corner points
    flipping between stick and slip."""
    meshio = pytest.importorskip("meshio")
    s = run(tmp_path, drop(0.1, 0.5, beta=0.5, gamma=1.0, every=100), "drop")
    h = history(s, "c")
    assert np.ptp(h[h[:, 0] > 0.4, 2]) < 1e-6                 # at rest
    out = tmp_path / "out_drop"
    t, f = series(out, "drop_cracks")[-1]
    assert t == pytest.approx(0.5)
    m = meshio.read(out / f)
    seg = np.concatenate([c.data for c in m.cells])
    length = np.linalg.norm(m.points[seg[:, 1]] - m.points[seg[:, 0]], axis=1)
    sigma_n = np.concatenate([np.ravel(a) for a in m.cell_data["sigma_n"]])
    assert length.sum() == pytest.approx(DROP_LENGTH)
    assert (sigma_n * length).sum() == pytest.approx(DROP_WEIGHT, rel=0.02)


def test_every_crack_face_step_reads(tmp_path):
    """The block in the air: the crack-face steps of its flight (here t = 0, 0.05, 0.1 s)
    hold no contact point. They are files of 0 points and 0 cells, which VTK reads and meshio
    (5.3) cannot read at all (no cell block: IndexError in vtk_cells_from_data), as
    docs/scene.md says; the steps with contact read with meshio."""
    meshio = pytest.importorskip("meshio")
    pv = pytest.importorskip("pyvista")
    run(tmp_path, drop(DROP_H0, 0.1, every=10), "drop")
    out = tmp_path / "out_drop"
    steps = series(out, "drop_cracks")
    assert len(steps) == 3
    for _, f in steps:
        grid = pv.read(out / f)
        assert grid.n_points == 0 and grid.n_cells == 0
    run(tmp_path, drop(0.0, 0.02, every=1), "drop")          # placed on the ground: contact
    steps = series(out, "drop_cracks")                          # (t = 0 shows none: not solved)
    assert len(steps) == 5
    for _, f in steps[1:]:
        assert len(meshio.read(out / f).cells[0].data) > 0


def test_a_failed_dynamic_stage_records_the_steps_it_took(tmp_path):
    """The block dropped from 0.1 m with contact.max_iterations = 1 and output.every = 100:
    at the landing the open-close iteration cannot settle, the step is cut below 1e-6
    time_step and the run fails (exit 1, status "failed", the error names step 58 at
    t = 0.1428 s; on 2 ranks the same). docs/scene.md: dynamic.steps is the steps taken,
    probes.csv one row per dynamic step."""
    text = drop(0.1, 0.4, beta=0.5, gamma=1.0, every=100).replace(
        "[joints]", "[contact]\nmax_iterations = 1\n[joints]")
    s = run(tmp_path, text, "drop", status=1)
    assert s["status"] == "failed" and "time step fell below" in s["error"]
    h = history(s, "c")
    assert len(h) > 50 and h[-1, 0] > 0.14
    rows = (tmp_path / "out_drop" / "probes.csv").read_text().strip().splitlines()
    assert len(rows) - 1 == len(h)
    assert s["dynamic"]["steps"] == len(h) - 1
    assert s["dynamic"]["time"] == pytest.approx(h[-1, 0])


def test_halves_standing_on_another_body_do_not_get_a_factor_of_zero(tmp_path):
    """test_outside4_static's halves at phi = 20: the static solve stands (each half pushed
    by 4905 N/m of water and held by friction on the base, W tan phi = 7279 N/m: by hand a
    factor 1.484 against sliding there). The summary said `factor_of_safety` 0.0 ("rigid
    block", `seat` [], the factor on the crack 0.000, a tension-crack wall holding water only);
    now null, the reason saying that the mass rests on body 'base' too."""
    s = run(tmp_path, halves(20.0), "hold")
    assert s["static"]["outcome"] == "stands"
    assert s["static"]["factor_of_safety"] is None
    assert "rests on body 'base' too" in s["static"]["reason"]
