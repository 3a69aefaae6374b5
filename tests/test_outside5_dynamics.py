"""Outside checks, fifth pass: dynamics by closed forms the earlier passes did not use.

- A free square (gravity off) turned by a couple of tractions that keep their directions:
  I theta'' = q L^2 cos(theta), I = rho L^4 / 6 (the forces act on the material points, whose
  lever arm shrinks as they turn); it turns by 0.93 rad in 0.8 s. Its centre stays put (no net
  force: momentum), its kinetic energy is the loads' work q L^2 sin(theta), the total energy
  stays 0 and the co-rotated stress stays of the order of q (a linear strain would read
  E theta^2 / 2 = 4e7 Pa). A restart from a checkpoint in mid-turn repeats the run.
- Newmark's numerical damping: the laterally confined column under sudden gravity
  (BENCHMARKS 17-18) with beta = 0.3025, gamma = 0.6 and with beta = 1/2, gamma = 1 at
  dt = T1 / 20: the top's oscillation decays per period as the principal eigenvalue of the
  single-degree-of-freedom amplification matrix at omega_1 dt says (|lambda|^(T'/dt): 0.9075
  and 0.6144), its period is T' = 2 pi dt / arg(lambda), and the total energy never rises.
"""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import run_cli, run_pmm, run_scene

pytest.importorskip("petsc4py")

Q, RHO, L = 1000.0, 2000.0, 1.0


def spin(duration: float = 0.8, checkpoint_every: int = 0) -> str:
    """The unit square, E = 1e8, rho = 2000, gravity off, q = 1000 Pa up its right side and
    down its left side, from rest, dt = 0.01, h = 0.25."""
    return f"""[scene]
name = "spin"
gravity = 0.0
[mesh]
size = 0.25
origin = [0.013, 0.021]
[material]
young = 1.0e8
poisson = 0.25
density = {RHO!r}
[domain]
boundary = [[0, 0], [1, 0], [1, 1], [0, 1]]
[[loads]]
side = "left"
traction = [0.0, {-Q!r}]
[[loads]]
side = "right"
traction = [0.0, {Q!r}]
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = 0.01
[output]
every = 10
checkpoint_every = {checkpoint_every}
[[probes]]
name = "c"
point = [0.5, 0.5]
[[probes]]
name = "r"
point = [1.0, 0.5]
"""


def history(s: dict, name: str) -> np.ndarray:
    """(n, 6) time, ux, uy, sxx, syy, sxy of a probe's dynamic records."""
    return np.array([[r["time"], *r["displacement"], *r["stress"]]
                     for r in s["probes"][name] if r["stage"] == "dynamic"])


def exact_turn(t: np.ndarray) -> np.ndarray:
    """theta(t) of I theta'' = q L^2 cos(theta) from rest (RK45 to 1e-11)."""
    from scipy.integrate import solve_ivp

    a0 = 6.0 * Q / (RHO * L * L)
    sol = solve_ivp(lambda _, y: [y[1], a0 * np.cos(y[0])], (0.0, float(t.max())), [0.0, 0.0],
                    dense_output=True, rtol=1e-11, atol=1e-13)
    return sol.sol(t)[0]


def test_a_free_square_turned_by_a_couple(tmp_path):
    """Measured: theta within 1.0e-4 rad of the exact 0.9318 at 0.8 s, the centre within
    9e-8 m, the total energy -0.15 J against 802 J of kinetic energy, the probe's stress
    below 1.7 q."""
    s = run_scene(tmp_path, spin(), "spin")
    c, r = history(s, "c"), history(s, "r")
    assert len(r) == 81 and r[-1, 0] == pytest.approx(0.8)
    theta = np.arctan2(r[:, 2] - c[:, 2], 0.5 + r[:, 1] - c[:, 1])
    exact = exact_turn(r[:, 0])
    assert exact[-1] == pytest.approx(0.9318, abs=1e-4)
    assert np.abs(theta - exact).max() < 3e-4
    assert np.abs(c[:, 1:3]).max() < 1e-6                       # no net force: it stays
    arm = np.hypot(0.5 + r[:, 1] - c[:, 1], r[:, 2] - c[:, 2])
    assert np.allclose(arm, 0.5, atol=1e-5)                      # rigid: the radius kept
    assert np.abs(r[:, 3:6]).max() < 3 * Q                        # co-rotated: no spurious stress
    energy = s["dynamic"]["energy"]
    last = energy[-1]
    assert last["time"] == pytest.approx(0.8)
    assert last["kinetic"] == pytest.approx(Q * L * L * np.sin(exact[-1]), rel=2e-3)
    assert max(abs(e["total"]) for e in energy) < 1e-3 * last["kinetic"]
    rows = np.loadtxt(tmp_path / "out_spin" / "probes.csv", delimiter=",", skiprows=1)
    head = (tmp_path / "out_spin" / "probes.csv").read_text().splitlines()[0].split(",")
    assert head[0] == "time" and rows.shape == (len(r), 11)     # one row a step, t = 0 too
    for k, name in enumerate(("r_ux", "r_uy", "r_sxx", "r_syy", "r_sxy")):
        assert np.allclose(rows[:, head.index(name)], r[:, 1 + k], rtol=1e-9, atol=1e-12)
    assert np.allclose(rows[:, 0], r[:, 0])


def test_a_restart_in_mid_turn_repeats_the_run(tmp_path):
    """Checkpoints every 25 steps; the finished run's directory restarted with a longer
    duration (1.0 s) goes on from the checkpoint of step 75 (theta 0.72 rad, the operator
    turned several times) and ends as an uninterrupted 1.0 s run, bit for bit."""
    (tmp_path / "a.toml").write_text(spin(0.8, checkpoint_every=25))
    (tmp_path / "b.toml").write_text(spin(1.0, checkpoint_every=25))
    first = run_cli(["a.toml", "--out", "lost", "--quiet"], tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    again = run_cli(["b.toml", "--restart", "lost", "--quiet"], tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    whole = run_cli(["b.toml", "--out", "whole", "--quiet"], tmp_path)
    assert whole.returncode == 0
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("lost", "whole"))
    assert [r["step"] for r in s1["restarts"]] == [75]
    assert s1["dynamic"]["steps"] == s2["dynamic"]["steps"] == 100
    for name in ("c", "r"):
        assert np.array_equal(history(s1, name), history(s2, name))
    assert (tmp_path / "lost" / "probes.csv").read_text() == \
        (tmp_path / "whole" / "probes.csv").read_text()
    shutil.rmtree(tmp_path / "lost")


def newmark_principal(beta: float, gamma: float, omega: float, dt: float):
    """(period T', decay per period) of Newmark on x'' + omega^2 x = 0: the principal
    eigenvalue of its (u, v, a) amplification matrix."""
    A = np.zeros((3, 3))
    for j, (u, v, a) in enumerate(np.eye(3)):
        a1 = -omega ** 2 * (u + dt * v + dt * dt * (0.5 - beta) * a) / (1 + beta * (omega * dt) ** 2)
        A[:, j] = [u + dt * v + dt * dt * ((0.5 - beta) * a + beta * a1),
                   v + dt * ((1 - gamma) * a + gamma * a1), a1]
    lam = np.linalg.eigvals(A)
    lam = lam[np.argmax(np.abs(lam.imag))]
    period = 2 * np.pi * dt / abs(np.angle(lam))
    return period, abs(lam) ** (period / dt)


def extremes(t: np.ndarray, u: np.ndarray, dt: float, sign: int) -> np.ndarray:
    """(time, value) of the maxima (sign 1) or minima (-1), by a parabola through 3 samples."""
    got = []
    for i in range(1, len(u) - 1):
        if sign * u[i] > sign * u[i - 1] and sign * u[i] >= sign * u[i + 1]:
            y0, y1, y2 = u[i - 1:i + 2]
            d = (y0 - y2) / (2 * (y0 - 2 * y1 + y2))
            got.append((t[i] + dt * d, y1 - (y0 - y2) * d / 4))
    return np.array(got)


@pytest.mark.parametrize("beta,gamma,decay", [(0.3025, 0.6, 0.9075), (0.5, 1.0, 0.6144)])
def test_newmark_damping_of_the_column_s_first_mode(tmp_path, beta, gamma, decay):
    """Measured (0.3025, 0.6): amplitude ratios 0.926 (the higher modes still in it), 0.909,
    0.904 against 0.9075, periods 1.008-1.012 T1 against 1.0084; (1/2, 1): 0.616, 0.614,
    0.614 against 0.6144, periods 1.011-1.012 against 1.0111."""
    E, nu, rho, H = 5.0e7, 0.2, 2500.0, 6.0
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    T1 = 4 * H / np.sqrt(M / rho)
    dt = T1 / 20
    text = B.sudden_column_scene(E, nu, 2.2e4, rho, H, 5.02 * T1, dt, None, name="damp")
    text = text.replace(f"time_step = {dt!r}\n",
                        f"time_step = {dt!r}\nbeta = {beta!r}\ngamma = {gamma!r}\n")
    s = run_scene(tmp_path, text, "damp")
    rec = [r for r in s["probes"]["top"] if r["stage"] == "dynamic"]
    t = np.array([r["time"] for r in rec])
    u = np.array([r["displacement"][1] for r in rec])
    highs, lows = extremes(t, u, dt, 1), extremes(t, u, dt, -1)
    assert len(highs) >= 4 and len(lows) >= 5
    amplitude = (highs[:4, 1] - lows[:4, 1]) / 2
    period, predicted = newmark_principal(beta, gamma, 2 * np.pi / T1, dt)
    assert predicted == pytest.approx(decay, abs=1e-4)
    ratios = amplitude[1:] / amplitude[:-1]
    assert np.allclose(ratios[1:], predicted, atol=0.006)
    assert np.diff(lows[:, 0]).mean() == pytest.approx(period, rel=0.004)
    total = np.array([e["total"] for e in s["dynamic"]["energy"]])
    assert np.all(np.diff(total) <= 1e-9 * np.abs(total).max())   # dissipative, never gains
    assert total[-1] < -0.1 * max(e["strain"] for e in s["dynamic"]["energy"])  # 0.17, 0.31


def test_a_block_pushed_sideways_in_free_fall(tmp_path):
    """Gravity on, q = 1000 Pa pushing the left side: the centre moves as
    (q / (rho L) t^2 / 2, -g t^2 / 2) (x to within the elastic wave's q L / E), no turn (the
    force through the centroid), energy 0."""
    text = spin(0.5).replace('gravity = 0.0', 'gravity = 9.81').replace(
        'density =', f'unit_weight = {RHO * 9.81!r}\ndensity =').replace(
        f'traction = [0.0, {-Q!r}]', 'pressure = 1000.0').replace(
        f'[[loads]]\nside = "right"\ntraction = [0.0, {Q!r}]\n', '')
    s = run_scene(tmp_path, text, "push")
    c, r = history(s, "c"), history(s, "r")
    t = c[:, 0]
    elastic = Q * L / 1.0e8                                     # the wave's strain scale
    assert np.abs(c[:, 1] - Q / (RHO * L) * t ** 2 / 2).max() < elastic
    assert np.allclose(c[:, 2], -9.81 * t ** 2 / 2, rtol=1e-4, atol=1e-6)
    assert np.allclose(r[:, 1:3], c[:, 1:3], atol=1e-5)           # no turn
    energy = s["dynamic"]["energy"]
    assert max(abs(e["total"]) for e in energy) < 1e-3 * energy[-1]["kinetic"]


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE5_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE5_SLOW=1")
def test_the_turn_on_two_ranks(tmp_path):
    """mpirun -n 2: the turned square's probes as on one rank (to the solver's round-off)."""
    (tmp_path / "s.toml").write_text(spin())
    assert run_cli(["s.toml", "--out", "one", "--quiet"], tmp_path).returncode == 0
    two = run_pmm(["s.toml", "--out", "two", "--quiet"], tmp_path, ranks=2)
    assert two.returncode == 0, two.stderr[-2000:]
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s2["ranks"] == 2
    for name in ("c", "r"):
        a, b = history(s1, name), history(s2, name)
        assert a.shape == b.shape
        assert np.allclose(a[:, 1:3], b[:, 1:3], rtol=1e-8, atol=1e-12)
        assert np.allclose(a[:, 3:], b[:, 3:], rtol=1e-6, atol=1e-6 * Q)
