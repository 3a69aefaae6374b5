"""Outside checks, fifth pass: a block on a slope that starts to slide when the water rises.

One body: a fixed slab on a 20 degree incline and, on it, a 1 m x 0.3 m block (20 kN/m^3)
cut off by a crack along its base (phi = 30, c = 0), the water standing in the crack
(`exit = "standing"`) and rising from 0.45 m in steps of 0.05 m. By hand (the base from
y = 0.205 to 0.547 m, under water at every level here): U = gamma_w b (level - 0.3762),
FS = (W cos a - U) tan phi / (W sin a); FS = 1 at U = W (cos a - sin a / tan phi) = 2084 N/m,
level 0.5887 m. So the block stands at 0.55 m (FS 1.1066) and loses its equilibrium at
0.60 m (FS 0.9686), where the dynamic stage takes over and the block slides with
a = (W sin a - (W cos a - U) tan phi) / m = 0.1052 m/s^2.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from runner import run_cli, run_scene, toml_points

pytest.importorskip("petsc4py")

ALPHA, PHI, B, D, S0, GAMMA, GW = 20.0, 30.0, 1.0, 0.3, 0.6, 2.0e4, 9810.0
A = np.radians(ALPHA)
E_UP = np.array([np.cos(A), np.sin(A)])
N_OUT = np.array([-np.sin(A), np.cos(A)])
W = GAMMA * B * D
Y_MID = (S0 + B / 2) * np.sin(A)


def by_hand(level: float) -> tuple[float, float]:
    """(U, FS) with the whole base under water (level above y = 0.547)."""
    U = GW * B * (level - Y_MID)
    return U, (W * np.cos(A) - U) * np.tan(np.radians(PHI)) / (W * np.sin(A))


def wet(top: float, increments: int) -> str:
    ring = [-0.4 * N_OUT, 2.4 * E_UP - 0.4 * N_OUT, 2.4 * E_UP, (S0 + B) * E_UP,
            (S0 + B) * E_UP + D * N_OUT, S0 * E_UP + D * N_OUT, S0 * E_UP, (0.0, 0.0)]
    probe = (S0 + B / 2) * E_UP + D * N_OUT
    return f"""[scene]
name = "wet"
[mesh]
size = 0.1
origin = [0.0131, 0.0217]
[material]
young = 5.0e7
poisson = 0.25
unit_weight = {GAMMA!r}
[domain]
boundary = {toml_points(ring)}
[[cracks]]
points = {toml_points([S0 * E_UP, (S0 + B) * E_UP])}
[water]
level = {top!r}
start_level = 0.45
increments = {increments}
exit = "standing"
[joints]
friction_angle = {PHI!r}
[[supports]]
segment = {toml_points([-0.4 * N_OUT, 2.4 * E_UP - 0.4 * N_OUT])}
[analysis]
dynamic = "auto"
[dynamic]
duration = 0.3
time_step = 0.01
beta = 0.3025
gamma = 0.6
[[probes]]
name = "block"
point = [{float(probe[0])!r}, {float(probe[1])!r}]
"""


def slide(s: dict) -> tuple[np.ndarray, np.ndarray]:
    """(dynamic stage time, displacement down the slope) of the block's probe."""
    rec = [r for r in s["probes"]["block"] if r["stage"] == "dynamic"]
    t = np.array([r["time"] for r in rec]) - s["dynamic"]["offset"]
    return t, -np.array([r["displacement"] for r in rec]) @ E_UP


def test_by_hand_the_block_is_critical_between_the_levels():
    assert by_hand(0.5887)[1] == pytest.approx(1.0, abs=1e-3)
    assert by_hand(0.55)[1] == pytest.approx(1.1066, abs=1e-4)
    assert by_hand(0.60)[1] == pytest.approx(0.9686, abs=1e-4)


def test_the_block_stands_below_its_critical_water_level(tmp_path):
    """Up to 0.55 m: completed, stands, its factor Hoek & Bray's planar one (1.1066), no
    dynamic stage."""
    s = run_scene(tmp_path, wet(0.55, 2), "stands")
    st = s["static"]
    assert s["status"] == "completed" and st["outcome"] == "stands"
    assert st["water_level"] == pytest.approx(0.55)
    assert st["safety"]["water_force"] == pytest.approx(by_hand(0.55)[0], rel=1e-6)
    assert st["factor_of_safety"] == pytest.approx(by_hand(0.55)[1], rel=1e-4)
    assert "dynamic" not in s or not s["dynamic"].get("steps")
    from test_outside5_equilibrium import faces

    _, direction, length, data = faces(tmp_path / "out_stands", "wet")
    assert np.allclose(np.abs(direction @ E_UP), 1.0)
    U = by_hand(0.55)[0]
    assert (data["water_pressure"] * length).sum() == pytest.approx(U, rel=1e-3)
    assert (data["sigma_n"] * length).sum() == pytest.approx(W * np.cos(A) - U, rel=1e-3)
    assert abs((data["tau"] * length).sum()) == pytest.approx(W * np.sin(A), rel=1e-3)


@pytest.fixture(scope="module")
def slid(tmp_path_factory) -> dict:
    """The run with the water rising to 0.70 m (one run for the two tests below)."""
    return run_scene(tmp_path_factory.mktemp("wet"), wet(0.70, 5), "slides")


def test_the_rising_water_hands_the_block_to_the_dynamic_stage_at_0_6_m(slid):
    """Up to 0.70 m: the static stage stops at 0.60 m (no static equilibrium, the block
    sliding down along (-0.9397, -0.342)), factor 0.9686; the block then slides: measured
    d = -1.1e-5 + 7.48e-3 t + 0.10567 t^2 / 2 (fit over t > 0.1 s), the acceleration of the
    hand calculation to 0.4 %."""
    s = slid
    st = s["static"]
    assert s["status"] == "completed"
    assert st["equilibrium"] is False and st["water_level"] == pytest.approx(0.60)
    assert st["factor_of_safety"] == pytest.approx(by_hand(0.60)[1], rel=1e-4)
    assert any("no static equilibrium" in w and "slides along (-0.9397, -0.342)" in w
               for w in s["warnings"])
    assert s["dynamic"]["steps"] == 30 and s["dynamic"]["time"] == pytest.approx(0.3)
    t, d = slide(s)
    late = t > 0.1
    fit = np.linalg.lstsq(np.vstack([np.ones(late.sum()), t[late], t[late] ** 2 / 2]).T,
                          d[late], rcond=None)[0]
    U = by_hand(0.60)[0]
    a = (W * np.sin(A) - (W * np.cos(A) - U) * np.tan(np.radians(PHI))) / (W / 9.81)
    assert a == pytest.approx(0.10524, abs=1e-5)
    assert fit[2] == pytest.approx(a, rel=0.02)
    assert np.all(np.diff(d) > 0)                               # it slides down all along


def test_the_dynamic_stage_starts_from_the_equilibrium_of_the_level_before(slid):
    """No equilibrium at 0.60 m: the stage starts at rest from the 0.55 m solve (static step
    2), not from u = 0, where the weight applied anew kicked the block to 7.5 mm/s (fitted
    over t > 0.1 s; now 1.3 mm/s)."""
    start = slid["static"]["dynamic_start"]
    assert start["cause"] == "no_equilibrium" and start["static_step"] == 2
    assert start["water_level"] == pytest.approx(0.55)
    t, d = slide(slid)
    assert d[0] > 5e-5                          # the 0.55 m equilibrium's settlement, not 0
    late = t > 0.1
    fit = np.linalg.lstsq(np.vstack([np.ones(late.sum()), t[late], t[late] ** 2 / 2]).T,
                          d[late], rcond=None)[0]
    assert abs(fit[1]) < 2.5e-3


@pytest.mark.xfail(strict=True, reason="measured: from the equilibrium at 0.55 m the block "
                   "still starts at 1.3 mm/s (fit over t > 0.1 s; 7.5 from u = 0 before) and "
                   "d(0.3 s) is 5.22 mm against a t^2/2 = 4.74 mm + 0.09 mm settled")
def test_a_block_that_loses_its_equilibrium_starts_to_slide_from_rest(slid):
    """The block stood at 0.55 m; at 0.60 m it should start from rest and slide as
    a t^2 / 2 from where it stood: the fitted initial velocity below 1 mm/s, d(0.3 s) within
    10 % of 4.74 mm."""
    t, d = slide(slid)
    late = t > 0.1
    fit = np.linalg.lstsq(np.vstack([np.ones(late.sum()), t[late], t[late] ** 2 / 2]).T,
                          d[late], rcond=None)[0]
    assert abs(fit[1]) < 1e-3
    assert d[-1] == pytest.approx(0.10524 * 0.3 ** 2 / 2, rel=0.1)


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE5_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE5_SLOW=1")
def test_a_restart_of_the_sliding_block_keeps_the_water_it_failed_at(tmp_path):
    """Checkpoints every 10 steps; the finished 0.3 s run restarted to 0.4 s goes on from
    step 20 at the water level the static stage stopped at (0.60 m, not the scene's 0.70)
    and ends as an uninterrupted 0.4 s run, bit for bit."""
    text = wet(0.70, 5).replace("[[probes]]", "[output]\ncheckpoint_every = 10\n[[probes]]")
    (tmp_path / "a.toml").write_text(text)
    (tmp_path / "b.toml").write_text(text.replace("duration = 0.3", "duration = 0.4"))
    assert run_cli(["a.toml", "--out", "lost", "--quiet"], tmp_path).returncode == 0
    assert run_cli(["b.toml", "--restart", "lost", "--quiet"], tmp_path).returncode == 0
    assert run_cli(["b.toml", "--out", "whole", "--quiet"], tmp_path).returncode == 0
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("lost", "whole"))
    assert [r["step"] for r in s1["restarts"]] == [20]
    assert s1["static"]["water_level"] == pytest.approx(0.60)
    assert s1["probes"] == s2["probes"]
    assert s1["dynamic"]["energy"] == s2["dynamic"]["energy"]
