"""Outside checks, seventh pass: the dynamic benchmarks in other units and at other values,
from SCENE.md alone.

- BENCHMARKS 17, free fall: a free 0.5 m square (no supports, `static = false`) under the
  Moon's gravity 1.62 m/s^2 falls y = -g t^2 / 2; with `density` twice unit_weight / gravity
  (taken as given, with a warning) the weight stays unit_weight and the inertia doubles, so it
  falls at unit_weight / density = g / 2 (docs/scene.md, `density`).
- BENCHMARKS 17-18 in N, mm, t (tonne), s, in plane strain and in plane stress: a laterally
  confined column 3000 mm high, 200 mm wide, E = 2e4 N/mm^2 (20 GPa), nu = 0.2, unit weight
  2.5e-5 N/mm^3, gravity 9810 mm/s^2 (so the density is 2.55e-9 t/mm^3), h = 50 mm, gravity
  applied at t = 0 from rest, dt = T1 / 40 (Newmark's period ratio (w dt/2) / atan(w dt/2) =
  1.0021 at the first mode; BENCHMARKS 16's "1.0008 at dt/T = 0.05" is 1.0082 by its own
  formula). In plane strain M = E (1 - nu) / ((1 + nu)(1 - 2 nu)) = 22 222 N/mm^2,
  c = sqrt(M / rho) = 2952 m/s, T1 = 4 H / c = 4.06 ms; the top reaches twice the static
  settlement gamma H^2 / (2 M) = 5.06e-3 mm at T1' / 2 and is back at 0 at T1'.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene

pytest.importorskip("petsc4py")


def fall(gravity: float, density: float | None) -> str:
    dens = "" if density is None else f"density = {density!r}\n"
    return f"""[scene]
name = "fall7"
gravity = {gravity!r}
[mesh]
size = 0.1
origin = [0.013, 0.029]
[material]
young = 1.0e8
poisson = 0.3
unit_weight = 2.0e4
{dens}[domain]
boundary = [[1.0, 1.0], [1.5, 1.0], [1.5, 1.5], [1.0, 1.5]]
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.6
time_step = 0.02
[output]
every = 10
[[probes]]
name = "c"
point = [1.25, 1.25]
"""


def dynamic_records(summary: dict, probe: str) -> tuple[np.ndarray, np.ndarray]:
    rec = [r for r in summary["probes"][probe] if r["stage"] == "dynamic"]
    return np.array([r["time"] for r in rec]), np.array([r["displacement"] for r in rec])


@pytest.mark.parametrize("gravity, density, fall_rate", [
    (1.62, None, 1.62),
    (1.62, 2.0 * 2.0e4 / 1.62, 0.81),
])
def test_free_fall_at_the_moon_s_gravity(tmp_path, gravity, density, fall_rate):
    """y(t) = -a t^2 / 2 with a = unit_weight / density: g = 1.62 m/s^2 (density from the
    unit weight), and with the density doubled a = 0.81 (a warning names the density); x stays
    0. Measured at 0.6 s: -0.29160 and -0.14580 m, exact to 1e-12."""
    s = run_scene(tmp_path, fall(gravity, density), "fall7")
    t, u = dynamic_records(s, "c")
    assert t[-1] == pytest.approx(0.6) and len(t) == 31
    np.testing.assert_allclose(u[:, 1], -fall_rate * t**2 / 2, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(u[:, 0], 0.0, atol=1e-9)
    warned = [w for w in s["warnings"] if "density" in w]
    assert bool(warned) == (density is not None), s["warnings"]


H, B, E, NU, GAMMA, G = 3000.0, 200.0, 2.0e4, 0.2, 2.5e-5, 9810.0
#: the column's constrained modulus: plane strain E (1 - nu) / ((1 + nu)(1 - 2 nu)), plane
#: stress (sigma_zz = 0, eps_xx = 0) E / (1 - nu^2)
MODULI = {"strain": E * (1 - NU) / ((1 + NU) * (1 - 2 * NU)), "stress": E / (1 - NU**2)}
M = MODULI["strain"]
T1 = 4 * H / np.sqrt(M / (GAMMA / G))
SETTLEMENT = GAMMA * H**2 / (2 * M)


def column_mm(dt: float, duration: float, plane: str = "strain") -> str:
    return f"""[scene]
name = "col7"
plane = "{plane}"
gravity = {G!r}
[mesh]
size = 50.0
origin = [3.7, 11.3]
[material]
young = {E!r}
poisson = {NU!r}
unit_weight = {GAMMA!r}
[domain]
boundary = [[0.0, 0.0], [{B!r}, 0.0], [{B!r}, {H!r}], [0.0, {H!r}]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = {dt!r}
[output]
every = 1000
[[probes]]
name = "top"
point = [{B / 2!r}, {H - 1e-6!r}]
"""


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_column_under_sudden_gravity_in_millimetres(tmp_path, plane):
    """The top's lowest point (the parabola through the lowest record and its neighbours)
    at T1 / 2 and -2 gamma H^2 / (2 M); the top back near 0 at T1' (the Newmark period).
    Measured (trough time / (T1 / 2), depth / (2 x settlement), the top at T1' / the
    depth): dt = T1 / 40: 0.99682, 0.99958, -0.0008; T1 / 80: 0.99879, 0.99999, 0.0004;
    T1 / 20: 0.99273, 0.99690, 0.0065 (the trough of the sampled sum of all modes, each
    lengthened by its own ratio, is no single mode's: at T1 / 20 it comes 1.5 % before the
    first mode's T1' / 2). In plane stress M = E / (1 - nu^2) = 20 833 N/mm^2 (T1 3.3 %
    longer, the settlement 6.7 % deeper): measured 0.99682, 0.99958, -0.0008."""
    M = MODULI[plane]
    T1 = 4 * H / np.sqrt(M / (GAMMA / G))
    SETTLEMENT = GAMMA * H**2 / (2 * M)
    dt = T1 / 40
    s = run_scene(tmp_path, column_mm(dt, 1.2 * T1, plane), "col7")
    t, u = dynamic_records(s, "top")
    uy = u[:, 1]
    k = int(np.argmin(uy))
    a, b, c = uy[k - 1], uy[k], uy[k + 1]
    x = 0.5 * (a - c) / (a - 2 * b + c)
    t_min, u_min = t[k] + x * dt, b - 0.25 * (a - c) * x
    ratio = (np.pi * dt / T1) / np.arctan(np.pi * dt / T1)
    assert t_min == pytest.approx(T1 / 2, rel=5e-3)
    assert u_min == pytest.approx(-2 * SETTLEMENT, rel=2e-3)
    back = np.interp(ratio * T1, t, uy)
    assert abs(back) < 0.01 * abs(u_min)
