"""Outside checks, eighth pass: a wave in a bar with a free end, undamped and with stiffness
damping, in plane strain and in plane stress, from SCENE.md and docs/scene.md alone.

A bar 4 m long and 0.4 m deep (E = 1e7, nu = 0.25, density 1000, gravity off), held in x at its
left end and on rollers (y fixed) along its top and bottom, so that it is one-dimensional with
the constrained modulus M: E (1 - nu) / ((1 + nu)(1 - 2 nu)) = 1.2e7 Pa in plane strain,
E / (1 - nu^2) = 1.0667e7 in plane stress (sigma_zz = 0, eps_yy = 0). A traction
sigma = 10 kPa along +x pulls its right end from t = 0, from rest (no static stage).

Undamped, by the method of characteristics: the free end moves at v = sigma / (rho c) until the
wave is back from the fixed end at 2 L / c, so its displacement is a triangle wave from 0 to
2 sigma L / M and back at 4 L / c; the middle stays at rest until L / (2 c), moves at v until
3 L / (2 c), stands at sigma L / M until 5 L / (2 c), and is back at rest at 7 L / (2 c).

With `[dynamic] stiffness_damping` b (C = b K, each mode its damping ratio b w_n / 2), by the
modes of a fixed-free bar (w_n = (2n - 1) pi c / (2 L), phi_n = sin((2n - 1) pi x / (2 L))):
u(x, t) = sum_n a_n phi_n(x) [1 - g_n(t)], a_n phi_n(L) = (sigma L / M) 8 / ((2n - 1)^2 pi^2),
g_n the free decay from rest of a unit step's oscillator (under-, critically or over-damped).
b = 4.65e-3 s gives the first mode zeta = 0.1, the 11th and higher are overdamped.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from runner import run_cli, run_scene

pytest.importorskip("petsc4py")

E, NU, RHO, L, SIGMA = 1.0e7, 0.25, 1000.0, 4.0, 1.0e4


def modulus(plane: str) -> float:
    """The bar's constrained modulus M."""
    if plane == "strain":
        return E * (1 - NU) / ((1 + NU) * (1 - 2 * NU))
    return E / (1 - NU ** 2)


def bar(plane: str, damping: float = 0.0) -> str:
    damp = f"stiffness_damping = {damping!r}\n" if damping else ""
    return f"""[scene]
name = "bar8"
gravity = 0.0
plane = "{plane}"
[mesh]
size = 0.1
origin = [0.013, 0.021]
[material]
young = {E!r}
poisson = {NU!r}
unit_weight = 0.0
density = {RHO!r}
[domain]
boundary = [[0, 0], [{L!r}, 0], [{L!r}, 0.4], [0, 0.4]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "top"
fix = "y"
[[supports]]
side = "bottom"
fix = "y"
[[loads]]
side = "right"
traction = [{SIGMA!r}, 0.0]
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.16
time_step = 0.001
{damp}[[probes]]
name = "end"
point = [{L!r}, 0.2]
[[probes]]
name = "mid"
point = [{L / 2!r}, 0.2]
"""


def records(summary: dict, probe: str) -> tuple[np.ndarray, np.ndarray]:
    rec = [r for r in summary["probes"][probe] if r["stage"] == "dynamic"]
    return np.array([r["time"] for r in rec]), np.array([r["displacement"] for r in rec])


def triangle_end(p: np.ndarray) -> np.ndarray:
    """The free end's u / (sigma L / M) at p = t c / L (undamped)."""
    p = np.mod(p, 4.0)
    return np.where(p < 2.0, p, 4.0 - p)


def triangle_mid(p: np.ndarray) -> np.ndarray:
    """The middle's u / (sigma L / M) at p = t c / L (undamped)."""
    p = np.mod(p, 4.0)
    return np.clip(np.minimum(p - 0.5, 3.5 - p), 0.0, 1.0)


def modal(t: np.ndarray, x: float, M: float, b: float, modes: int = 4000) -> np.ndarray:
    """u(x, t) of the damped bar by its modes (module docstring)."""
    c = math.sqrt(M / RHO)
    n = np.arange(1, modes + 1)
    k = (2 * n - 1) * math.pi / (2 * L)
    w = k * c
    z = b * w / 2
    amp = (2 / L) * (SIGMA / M) * np.sin(k * L) / k ** 2 * np.sin(k * x)
    t = np.asarray(t, dtype=float)[:, None]
    g = np.empty((t.shape[0], n.size))
    under = z < 1.0
    wd = w[under] * np.sqrt(1 - z[under] ** 2)
    g[:, under] = np.exp(-z[under] * w[under] * t) * (
        np.cos(wd * t) + z[under] * w[under] / wd * np.sin(wd * t))
    over = ~under
    s = np.sqrt(z[over] ** 2 - 1)
    r1, r2 = -w[over] * (z[over] - s), -w[over] * (z[over] + s)
    g[:, over] = (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)
    return (amp * (1 - g)).sum(axis=1)


def test_the_modal_sum_undamped_is_the_triangle_wave():
    """The hand formulas agree with each other (b = 0): the modal sum is the triangle."""
    M = modulus("strain")
    Tc = L / math.sqrt(M / RHO)
    p = np.array([0.3, 1.0, 1.7, 2.6, 3.3])
    us = SIGMA * L / M
    np.testing.assert_allclose(modal(p * Tc, L, M, 0.0, 20000) / us, triangle_end(p), atol=2e-4)
    np.testing.assert_allclose(modal(p * Tc, L / 2, M, 0.0, 20000) / us, triangle_mid(p),
                               atol=2e-4)


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_a_bar_pulled_at_its_free_end_carries_the_triangle_wave(tmp_path, plane):
    """Measured (h = 0.1, dt = L / c / 36.5 in plane strain, 38.7 in plane stress), u / (sigma L
    / M) against the triangle: the end at 0.5, 1, 1.5, 2.5, 3, 3.5 L / c within 0.0068 (strain;
    1.5068 at 2.5 L / c) and 0.0021 (stress), 1.9673 / 1.9709 at the 2 L / c corner and 0.046 /
    0.040 at 4 L / c (the mesh rounds the corners); the middle at 1, 2, 3 within 0.0004 / 0.0031,
    0.011 at 0.5 L / c where the wave front arrives. Plane stress the same with
    its own M and c (10.9 % slower): a modulus of the other plane would put the end 6 % off at
    L / c and the corners 0.1 L / c late. The energy rows' `gravity` (minus the work of the
    loads) is the traction times the end's travel, to 0.3 % (0.049 J of 29 J at the troughs)."""
    M = modulus(plane)
    c = math.sqrt(M / RHO)
    us, Tc = SIGMA * L / M, L / c
    s = run_scene(tmp_path, bar(plane), "bar8")
    assert s["status"] == "completed" and not s["warnings"]
    for probe, exact, at, tol in (
            ("end", triangle_end, [0.5, 1.0, 1.5, 2.5, 3.0, 3.5], 0.012),
            ("mid", triangle_mid, [1.0, 2.0, 3.0], 0.006),
            ("mid", triangle_mid, [0.25], 0.005)):         # at rest before the front arrives
        t, u = records(s, probe)
        got = np.interp(np.array(at) * Tc, t, u[:, 0]) / us
        np.testing.assert_allclose(got, exact(np.array(at)), atol=tol, err_msg=probe)
        assert np.abs(u[:, 1]).max() < 2e-3 * us        # the rollers (measured 5e-4)
    t, u = records(s, "end")
    assert abs(u[:, 0].max() / us - 2.0) < 0.04          # the peak, twice the static
    assert abs(t[np.argmax(u[:, 0])] / Tc - 2.0) < 0.05  # at 2 L / c
    energy = s["dynamic"]["energy"]
    scale = max(abs(e["strain"]) for e in energy)
    assert max(abs(e["total"]) for e in energy) < 1e-6 * scale
    assert "damping" not in energy[-1]
    # `gravity` is minus the work of the loads: the traction times the end's travel
    work = SIGMA * 0.4 * np.interp([e["time"] for e in energy], t, u[:, 0])
    np.testing.assert_allclose([-e["gravity"] for e in energy], work, rtol=3e-3,
                               atol=3e-3 * work.max())   # measured 0.049 J of 29


def test_stiffness_damping_of_the_bar_follows_its_modes(tmp_path):
    """b = 4.65e-3 s (zeta_1 = 0.1): measured |u - modal| at most 6.7e-4 (end) and 2.4e-4
    (middle) of sigma L / M over the whole run (the undamped run is 4.5e-2 off the modal sum
    of b = 0 at the corners, the damped field has none); the damping's work in each energy
    row, growing, and the total (with it) kept to 1e-8 J. A damping ratio b w / 2 read as b w
    (or b w / 4) would leave the end 11 % (7 %) off at 2 L / c: 1.426 (1.714) against 1.595."""
    M = modulus("strain")
    us = SIGMA * L / M
    b = 4.65e-3
    s = run_scene(tmp_path, bar("strain", b), "bar8")
    assert s["status"] == "completed"
    for probe, x, tol in (("end", L, 2e-3), ("mid", L / 2, 1e-3)):
        t, u = records(s, probe)
        err = np.abs(u[:, 0] - modal(t, x, M, b)) / us
        assert err.max() < tol, (probe, err.max())
    energy = s["dynamic"]["energy"]
    damping = [e["damping"] for e in energy]
    assert damping[-1] > 0.2 * max(abs(e["gravity"]) for e in energy)
    assert all(b2 >= b1 - 1e-12 for b1, b2 in zip(damping, damping[1:]))
    assert max(abs(e["total"]) for e in energy) < 1e-6


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE8_SLOW"),
                    reason="three runs, one on 2 ranks (about 40 s loaded): PMM_OUTSIDE8_SLOW=1")
def test_a_damped_run_restarted_on_two_ranks_ends_as_the_uninterrupted_run(tmp_path):
    """The damped bar with checkpoints every 40 steps: a 0.1 s run on one rank (checkpoints at
    steps 40 and 80) continued to 0.16 s on two ranks (`--restart`, the duration longer) ends
    as the uninterrupted 0.16 s run on one: measured every probe record to 4.8e-14 of its
    largest value, the damping's work 5.170128 J both (carried on, not restarted from 0), the
    `restarts` entry from step 80, 1 rank before, 2 after."""
    full = bar("strain", 4.65e-3).replace("[[probes]]", "[output]\ncheckpoint_every = 40\n"
                                          "[[probes]]", 1)
    (tmp_path / "full.toml").write_text(full)
    (tmp_path / "half.toml").write_text(full.replace("duration = 0.16", "duration = 0.1"))
    for name in ("full", "half"):
        done = run_cli([f"{name}.toml", "--out", name, "--quiet"], tmp_path)
        assert done.returncode == 0, done.stderr
    done = run_cli(["full.toml", "--restart", "half", "--quiet"], tmp_path, ranks=2)
    assert done.returncode == 0, done.stderr
    a = json.loads((tmp_path / "full" / "summary.json").read_text())
    b = json.loads((tmp_path / "half" / "summary.json").read_text())
    assert [(r["step"], r["ranks_before"], r["ranks"]) for r in b["restarts"]] == [(80, 1, 2)]
    assert b["dynamic"]["steps"] == a["dynamic"]["steps"] == 160
    for probe in ("end", "mid"):
        ta, ua = records(a, probe)
        tb, ub = records(b, probe)
        np.testing.assert_allclose(tb, ta, rtol=0, atol=1e-12)
        assert np.abs(ub - ua).max() < 1e-8 * np.abs(ua).max(), probe
    ea, eb = a["dynamic"]["energy"][-1], b["dynamic"]["energy"][-1]
    assert eb["damping"] == pytest.approx(ea["damping"], rel=1e-8)
    assert ea["damping"] > 1.0
