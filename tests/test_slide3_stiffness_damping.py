"""[dynamic] stiffness_damping (pmm.solvers.dissipation, docs/scene.md Stiffness damping): its
default and range, and the wet incline of tests/test_wet_incline_newmark.py (average
acceleration), whose slide diverges as dt shrinks without it and converges with it."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from pmm.scene import STIFFNESS_DAMPING, SceneError, parse_scene, scene_document
from runner import DYNAMIC_BOX_SCENE as BOX, run_cli, run_scene



def test_the_default_is_undamped_and_the_resolved_scene_keeps_the_key():
    scene = parse_scene(tomllib.loads(BOX))
    assert STIFFNESS_DAMPING == 0.0 and scene.dynamic.stiffness_damping == 0.0
    damped = parse_scene(tomllib.loads(BOX + "stiffness_damping = 0.001\n"))
    assert damped.dynamic.stiffness_damping == 0.001
    assert scene_document(damped)["dynamic"]["stiffness_damping"] == 0.001


def test_a_negative_damping_is_refused_in_one_line_naming_the_key(tmp_path):
    with pytest.raises(SceneError) as err:
        parse_scene(tomllib.loads(BOX + "stiffness_damping = -1e-3\n"), "k.toml")
    assert "dynamic.stiffness_damping" in str(err.value) and ">= 0" in str(err.value)
    (tmp_path / "k.toml").write_text(BOX + "stiffness_damping = -1e-3\n")
    done = run_cli(["k.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    lines = [x for x in done.stderr.strip().splitlines() if "stiffness_damping" in x]
    assert len(lines) == 1 and "k.toml" in lines[0]


def _wet(tmp_path, dt: float, damping: float | None) -> dict:
    from test_outside5_wet_block import wet

    extra = "" if damping is None else f"\nstiffness_damping = {damping!r}"
    text = (wet(0.70, 5).replace("time_step = 0.01", f"time_step = {dt!r}{extra}")
            .replace("beta = 0.3025", "beta = 0.25").replace("gamma = 0.6", "gamma = 0.5"))
    assert f"time_step = {dt!r}" in text and "beta = 0.25" in text
    return run_scene(tmp_path, text, "wet")


@pytest.fixture(scope="module")
def damped(tmp_path_factory) -> dict[float, dict]:
    return {dt: _wet(tmp_path_factory.mktemp(f"damped{dt}"), dt, 1e-3) for dt in (0.005, 0.0025)}


def test_with_stiffness_damping_the_sliding_block_converges_to_the_hand_calculation(damped):
    """Measured with b = 1e-3 s: 4.985 / 4.960 mm at dt 0.005 / 0.0025 (4.74 by hand; 7.72 /
    12.1 mm undamped), the kinetic energy at 0.3 s 0.32 J (the rigid slide's 0.31 J; 1.36 /
    4.65 J undamped)."""
    from test_outside5_wet_block import W, slide
    from test_wet_incline_newmark import A_HAND

    hand = A_HAND * 0.3 ** 2 / 2
    rigid = 0.5 * W / 9.81 * (A_HAND * 0.3) ** 2
    d = {}
    for dt, s in damped.items():
        assert s["dynamic"]["steps"] == round(0.3 / dt)         # no step cut
        t, x = slide(s)
        d[dt] = x[-1] - x[0]
        assert d[dt] == pytest.approx(hand, rel=0.1)
        assert s["dynamic"]["energy"][-1]["kinetic"] == pytest.approx(rigid, rel=0.1)
        assert np.all(np.diff(x) > -1e-6)                        # down all along
    assert d[0.0025] == pytest.approx(d[0.005], rel=0.02)        # converged in dt


def test_the_damping_work_is_recorded_and_the_total_is_kept(damped):
    """Each energy row has the work the damping took out (growing, positive), part of the
    total, which then rises by at most 1e-3 of the weight's work (measured 3.6e-4 J of
    10.2 J at dt 0.0025)."""
    e = damped[0.0025]["dynamic"]["energy"]
    work = np.array([r["damping"] for r in e])
    assert work[0] == 0.0 and work[-1] > 1e-3 and np.all(np.diff(work) >= 0)
    for r in e:
        parts = r["kinetic"] + r["strain"] + r["gravity"] + r["penalty"] + r["friction"]
        assert r["total"] == pytest.approx(parts + r["damping"], abs=1e-9)
    gravity_work = e[0]["gravity"] - e[-1]["gravity"]
    assert max(r["total"] for r in e) <= e[0]["total"] + 1e-3 * gravity_work


def test_without_damping_the_energy_rows_have_no_damping_entry(tmp_path):
    s = run_scene(tmp_path, BOX, "box")
    assert all("damping" not in r for r in s["dynamic"]["energy"])


def test_a_mode_of_the_column_decays_by_its_damping_ratio():
    """BENCHMARKS 17's column (T1 = 0.516 s) under gravity applied at once, dt = T1 / 40,
    b = 2e-3 s: the swing about the static settlement shrinks from one period to the next by
    exp(-zeta w T) = exp(-b w^2 T / 2) = 0.926 (measured 0.937, 0.934, 0.930 in the 2nd to
    4th periods: the higher modes, damped b w / 2 each, die out first)."""
    from pmm.verify import builders as B
    from pmm.verify.cases import run_dynamic

    b = 2e-3
    _, T, settle = B.column_constants()
    text = B.column_scene(4 * T, T / 40, 10**6).replace("gamma = 0.5",
                                                        f"gamma = 0.5\nstiffness_damping = {b!r}")
    assert "stiffness_damping" in text
    h = run_dynamic(text).history
    t, u = h[:, 0], h[:, 2]
    swing = np.array([u[(t >= k * T) & (t < (k + 1) * T)].min() for k in range(4)]) + settle
    w = 2 * np.pi / T
    assert swing[3] / swing[2] == pytest.approx(np.exp(-b * w * w * T / 2), rel=0.01)


def test_the_block_from_rest_on_the_incline_under_average_acceleration(tmp_path):
    """BENCHMARKS 10 at phi = 25 deg (from u = 0) under average acceleration at dt = 0.01 s:
    undamped the elastic block over-slides, d(1 s) +9.7 % (0.5174 m against 0.4717 m); with
    b = 1e-3 s +1.6 % (at phi = 20 deg: -0.005 % against -0.36 %)."""
    from pmm.verify import builders as B
    from pmm.verify.cases import run_dynamic

    text = (B.incline_scene(25.0, dt=0.01, every=10**6).replace("beta = 0.5", "beta = 0.25")
            .replace("gamma = 1.0", "gamma = 0.5\nstiffness_damping = 0.001"))
    assert "beta = 0.25" in text and "stiffness_damping" in text
    d = float(B.incline_slide(run_dynamic(text).history)[-1])
    assert d == pytest.approx(B.incline_sliding(25.0), rel=0.03)


def test_a_restart_of_a_damped_run_repeats_it_bit_for_bit(tmp_path):
    """The column with b = 2e-3 s and checkpoints every 10 steps: the 0.15 s job (checkpoint at step 10) restarted to
    0.2 s ends as the uninterrupted 0.2 s run (its energies, the damping work among them, and
    its factorizations: the checkpoint keeps the damped operator's scale)."""
    import json

    from pmm.verify import builders as B

    def column(duration: float) -> str:
        return B.column_scene(duration, 0.01, 10).replace(
            "every = 10", "every = 10\ncheckpoint_every = 10").replace(
            "gamma = 0.5", "gamma = 0.5\nstiffness_damping = 0.002")

    (tmp_path / "a.toml").write_text(column(0.15))
    (tmp_path / "b.toml").write_text(column(0.2))
    assert run_cli(["a.toml", "--out", "lost", "--quiet"], tmp_path).returncode == 0
    assert run_cli(["b.toml", "--restart", "lost", "--quiet"], tmp_path).returncode == 0
    assert run_cli(["b.toml", "--out", "whole", "--quiet"], tmp_path).returncode == 0
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("lost", "whole"))
    assert [r["step"] for r in s1["restarts"]] == [10]
    assert s1["dynamic"]["energy"] == s2["dynamic"]["energy"]
    assert s1["dynamic"]["energy"][-1]["damping"] > 0
    assert s1["probes"] == s2["probes"]
    assert s1["dynamic"]["factorizations"] == s2["dynamic"]["factorizations"]
