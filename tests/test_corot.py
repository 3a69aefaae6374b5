"""The dynamic stage starts from an equilibrium of its own model (pmm.solvers.dynamic_start).

The static stage is linear; the dynamic stage co-rotates each piece's strain. A static
equilibrium whose pieces have turned is out of balance in the co-rotated model: the linear
strain of a turn theta holds a spurious -theta^2/2 (a cantilever bent to 0.03 rad under its
weight: the correction's force at u0 is 44 times the weight's, and started from u0 its tip
swung 3.2 mm with 185 J of kinetic energy in 0.2 s). The start is now settled into the
co-rotated model's own equilibrium, so a held body stays at rest; a body that the co-rotated
model does not hold (a column above its buckling load under its own weight, which the linear
stage holds) still moves, with a warning.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pmm.fem import rotation as R
from pmm.fem.elasticity import piece_stiffness
from pmm.geometry.grid import Grid
from pmm.solvers.dynamic_start import solved_equilibrium
from runner import run_cli

ORIGIN = (0.013, 0.021)         # off the grid's nodes, as a user's geometry is

CANTILEVER = """
[scene]
name = "beam"
plane = "stress"
gravity = 9.81
[mesh]
size = 0.5
[material]
young = {young!r}
poisson = 0.25
unit_weight = 2.0e4
[domain]
boundary = [[{x0}, {y0}], [{x1}, {y0}], [{x2}, {y1}], [{x3}, {y1}]]
[[supports]]
side = "{side}"
fix = "xy"
[[probes]]
name = "tip"
point = [{px}, {py}]
[analysis]
static = true
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = 0.01
"""


def beam(young: float = 1.0e9, duration: float = 0.2) -> str:
    """A 10 m x 1 m cantilever fixed at its left end, bent by its weight to 0.029 rad at the
    tip (linear: tip -0.2202 m)."""
    x, y = ORIGIN
    return CANTILEVER.format(young=young, x0=x, y0=y, x1=x + 10, x2=x + 10, y1=y + 1, x3=x,
                             side="left", px=10.0, py=0.5, duration=duration)


def column(young: float = 1.5e7, duration: float = 0.5) -> str:
    """A 10 m x 1 m column leaning 0.3 m over its height, fixed at its base. Under its weight
    it buckles (q L^3 = 7.84 EI) below E = 3.1e7: at 1.5e7 it is not held once its turn
    is counted; the linear stage holds it at any E."""
    x, y = ORIGIN
    return CANTILEVER.format(young=young, x0=x, y0=y, x1=x + 1, x2=x + 1.3, y1=y + 10,
                             x3=x + 0.3, side="bottom", px=0.8, py=10.0, duration=duration)


def run(tmp_path: Path, text: str) -> dict:
    (tmp_path / "scene.toml").write_text(text)
    res = run_cli(["scene.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads((tmp_path / "out" / "summary.json").read_text())


def tip(s: dict) -> np.ndarray:
    return np.array([r["displacement"] for r in s["probes"]["tip"]])


def test_a_held_turned_cantilever_starts_and_stays_at_rest(tmp_path):
    """Settled in 2 Newton pseudo-steps (out of balance 43.9 -> 1.7e-11 of the loads); the
    start differs from the linear state by the bent beam's foreshortening (tip u_x -0.62 ->
    -3.35 mm; u_y -0.2202 both), and from there the tip stays to 1e-13 m (kinetic energy
    2e-18 J); unsettled it swung 3.2 mm."""
    s = run(tmp_path, beam())
    start = s["dynamic"]["start"]
    assert start["settled"] and start["out_of_balance_static"] > 10
    assert start["out_of_balance"] < 1e-9
    u = tip(s)
    static, dynamic = u[0], u[1:]
    assert static[1] == pytest.approx(-0.2202, abs=1e-3)
    assert dynamic[0][0] - static[0] < -2e-3          # foreshortened: a nonlinear effect
    assert np.max(np.abs(dynamic - dynamic[0])) < 1e-9
    assert max(e["kinetic"] for e in s["dynamic"]["energy"]) < 1e-9
    assert not any("dynamic stage" in w for w in s["warnings"])


def test_a_column_beyond_buckling_is_not_held_and_moves(tmp_path):
    """The linear stage holds the leaning column (top 0.456 m); the co-rotated model has no
    equilibrium within h of it (Newton's first step moves 0.95 m): the stage starts from the
    static state with a warning and the column falls on (top +0.1 m in 0.5 s)."""
    s = run(tmp_path, column())
    start = s["dynamic"]["start"]
    assert not start["settled"]
    assert any("no equilibrium of it was found nearby" in w for w in s["warnings"])
    u = tip(s)
    assert u[-1][0] - u[0][0] > 0.05
    assert max(e["kinetic"] for e in s["dynamic"]["energy"]) > 100.0


def test_a_stiff_column_settles_and_stays(tmp_path):
    """The same column at 100 times the stiffness (far below buckling) is held: it settles and
    stays."""
    s = run(tmp_path, column(young=1.5e9, duration=0.1))
    assert s["dynamic"]["start"]["settled"]
    u = tip(s)[1:]
    assert np.max(np.abs(u - u[0])) < 1e-9


@pytest.mark.parametrize("static, expected", [
    ({"outcome": "stands"}, True),
    ({"outcome": "separated", "separated": True, "events": 12,
      "dynamic_start": {"events_before": 1, "unstable_events": [2, 3]}}, False),
    ({"outcome": "max_events", "events": 4,
      "dynamic_start": {"events_before": 4, "unstable_events": []}}, True),
    ({"outcome": "max_events", "events": 4,
      "dynamic_start": {"events_before": 2, "unstable_events": [3, 4]}}, False),
    (None, False)])
def test_only_a_solved_equilibrium_is_settled(static, expected):
    """A state carried onto a cut geometry starts out of balance by design (what the cut
    released accelerates): only the static stage's last solve, an equilibrium, is settled."""
    assert solved_equilibrium(static) is expected


def _pieces():
    grid = Grid(1.0, (0.0, 0.0), 0, 0, 4, 4)
    E, nu = 7.0e7, 0.3
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    D = np.array([[[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]]])
    tri = np.array([3, 8, 13])
    X = R.node_positions(grid, grid.triangle_nodes(tri))
    Ke = piece_stiffness(grid, tri, np.full(3, 0.43), np.zeros(3, int), D)
    theta = np.array([0.03, 0.4, 2.0])
    c, s = np.cos(theta), np.sin(theta)
    rng = np.random.default_rng(1)
    u = R._turn(c, s, X) - X + 0.01 * rng.standard_normal((3, 6)) + rng.standard_normal((3, 6))
    return grid, tri, X, Ke, u


def test_the_tangent_is_the_derivative_of_the_rotation_correction():
    """Central differences of internal_correction against correction_tangent at turns of 0.03,
    0.4 and 2 rad with strain (measured 7e-10 relative)."""
    grid, tri, X, Ke, u = _pieces()
    T = R.correction_tangent(grid, tri, X, u, Ke)
    eps, num = 1e-6, np.zeros_like(T)
    for j in range(6):
        d = np.zeros_like(u)
        d[:, j] = eps
        num[:, :, j] = (R.internal_correction(grid, tri, X, u + d, Ke)[0]
                        - R.internal_correction(grid, tri, X, u - d, Ke)[0]) / (2 * eps)
    assert np.abs(T - num).max() < 1e-6 * np.abs(num).max()

