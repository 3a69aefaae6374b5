"""The default Newmark (beta 1/4, gamma 1/2) takes each step's contact force at the step's end
(pmm.dynamic_stage, docs/scene.md [dynamic]): a landing, a slide and a restart in an impact.

With the contact force at both ends of a step (the trapezoidal rule) a pair compressed at the
start of a step and open at its end was paid its start force over the whole move: the dropped
block of test_outside4_dynamics gained +7254 J of its 2160 J impact at dt 0.01 and rebounded
1.23 m above its start, and the block on the 30 degree incline (BENCHMARKS 10) gained 179 J.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import run_pmm, run_scene
from test_outside4_dynamics import DROP_H0, DROP_WEIGHT, drop, history

pytest.importorskip("petsc4py")

IMPACT = DROP_WEIGHT * DROP_H0           # J per m: the kinetic energy at the impact


def test_a_landing_at_a_long_step_gains_no_energy(tmp_path):
    """dt 0.01 (the contact lasts a fraction of a step): measured the total at most 2e-9 J
    (-501 J at 0.7 s), the centre never above its start (0.42 m below it at 0.7 s, bouncing)."""
    s = run_scene(tmp_path, drop(DROP_H0, 0.7, dt=0.01, beta=0.25, gamma=0.5), "drop")
    h = history(s, "c")
    assert h[:, 2].max() <= 1e-6
    assert h[:, 2].min() < -0.4                                 # it fell and landed
    total = [e["total"] for e in s["dynamic"]["energy"]]
    assert max(total) < 1e-3 * IMPACT
    assert total[-1] < -0.1 * IMPACT                            # the springs' k dg^2 / 2


def test_the_block_on_the_incline_gains_no_energy_and_slides_as_the_closed_form(tmp_path):
    """BENCHMARKS 10 at phi = 20 under the default Newmark, dt 0.01: measured d(1 s) 0.905569
    of 0.906407 m (-0.09 %; -0.36 % with the contact force at both ends), the total never
    above its start (it was +179 J at 0.04 s) and -64 J at 1 s."""
    text = (B.incline_scene(20.0, dt=0.01, every=1).replace("beta = 0.5", "beta = 0.25")
            .replace("gamma = 1.0", "gamma = 0.5"))
    assert "beta = 0.25" in text and "gamma = 0.5" in text
    s = run_scene(tmp_path, text, "incline")
    rows = np.loadtxt(tmp_path / "out_incline" / "probes.csv", delimiter=",", skiprows=1)
    assert B.incline_slide(rows)[-1] == pytest.approx(B.incline_sliding(20.0), rel=3e-3)
    e = s["dynamic"]["energy"]
    assert max(r["total"] for r in e) <= 1e-6 * abs(e[-1]["gravity"])


def test_a_run_stopped_in_the_impact_restarts_to_the_same_landing(tmp_path):
    """The state handed from step to step is (u, v) (no acceleration; the checkpoint holds
    none): the 0.1 m drop (it lands at 0.143 s) with checkpoints every 7 steps, stopped at
    0.16 s (its last checkpoint, step 28 at 0.14 s, in the impact) and restarted to 0.3 s,
    ends bit for bit as the uninterrupted run."""
    full = drop(0.1, 0.3, beta=0.25, gamma=0.5, every=1, extra="checkpoint_every = 7",
                name="ck")
    ref = run_scene(tmp_path, full, "ref")
    (tmp_path / "ck.toml").write_text(full)
    run_scene(tmp_path, full.replace("duration = 0.3", "duration = 0.16"), "short")
    out = tmp_path / "out_short"
    assert "step_000028" in [p.name for p in (out / "checkpoints").iterdir()]
    done = run_pmm(["ck.toml", "--restart", str(out), "--quiet"], tmp_path)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    r = json.loads((out / "summary.json").read_text())
    assert r["restarts"][0]["step"] == 28
    for probe in ("c", "bottom"):
        a, b = history(ref, probe), history(r, probe)
        assert a.shape == b.shape == (61, 6)
        assert np.array_equal(a, b)
    assert [e["total"] for e in r["dynamic"]["energy"]] == \
        [e["total"] for e in ref["dynamic"]["energy"]]
    assert max(e["total"] for e in ref["dynamic"]["energy"]) < 1e-3 * DROP_WEIGHT * 0.1
