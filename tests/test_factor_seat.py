"""What holds a rigid block held "at any strength": the seat the limit-equilibrium program
loads and the moments about the foot (pmm.stability, static.safety seat and overturning).

The geometry is the mass examples/slope_slanted.toml cuts off (12 events, h = 0.4, 1 rank):
its path runs down, steps left under an overhang, runs down again into a seat 0.3 m below the
toe and rises at 38 degrees to the face; the crack water stands to the tension crack's base
and drains to the exit (pmm.fem.tractions.CrackWater), water level 16.5 m."""

import numpy as np
import pytest

from pmm.fem.tractions import CrackWater
from pmm.stability import FS_CAP, factor_of_safety, split_at_level

PATH = np.array([
    [27.0, 20.0], [27.7, 16.1], [26.65708987313024, 15.506418946332937],
    [26.86908674848277, 14.325293497940276], [26.874783910001742, 13.125307022037056],
    [26.90351344053658, 11.925650982134265], [27.025524020239647, 10.731869838691079],
    [27.252267794429564, 9.553486513594311], [27.554384571802856, 8.392140117022825],
    [27.929781262262377, 7.252369383589105], [28.46382559362888, 6.17775473073195],
    [29.20314823345796, 5.232555262769679], [30.268288894999984, 4.679856998678123],
    [31.269001153517873, 5.469452440635035]])
# the mass: crest from the crack's mouth to the face's top, down the face to the exit, up the path
RING = np.vstack([[[27.0, 20.0], [30.0, 20.0]], PATH[::-1][:-1]])
LEVEL, GW, GAMMA = 16.5, 9810.0, 23.6e3
C, TAN_PHI = 3.59e3, np.tan(np.radians(28.0))


def _water() -> CrackWater:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(PATH, axis=0), axis=1))])
    base = 6                      # the lower end of the last segment steeper than 80 degrees
    return CrackWater(PATH, s, LEVEL, GW, (s[base], GW * (LEVEL - PATH[base, 1]), s[-1]))


def _slanted():
    surface, cs, ts = split_at_level(PATH, LEVEL, C, TAN_PHI)
    return factor_of_safety(RING, surface, cs, ts, _water().pressure(surface), GAMMA, inset=0.2)


def _water_by_quadrature(n: int = 4000):
    """Resultant water force on the mass and its moment about the exit, by the midpoint rule
    along each path segment (independent of the module's per-segment trapezoids)."""
    cw, force, moment = _water(), np.zeros(2), 0.0
    foot = PATH[-1]
    for a, b in zip(PATH[:-1], PATH[1:]):
        t = (np.arange(n) + 0.5) / n
        x = a + t[:, None] * (b - a)
        d = b - a
        normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)       # left of a->b: into the mass
        f = cw.pressure(x)[:, None] * normal * (np.linalg.norm(d) / n)
        force += f.sum(axis=0)
        r = x - foot
        moment += float(np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]))
    return force, moment


def _weight():
    x, y = RING[:, 0], RING[:, 1]
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cross = x * ys - xs * y
    area = 0.5 * cross.sum()
    cx = ((x + xs) * cross).sum() / (6 * area)
    return GAMMA * abs(area), cx


def test_slanted_mass_is_held_by_its_seat_not_by_the_slanted_crack():
    sf = _slanted()
    assert sf.factor == FS_CAP
    W, cx = _weight()
    assert W == pytest.approx(1154.4e3, rel=1e-4)
    water, m_water = _water_by_quadrature()
    # about the foot the weight turns the mass back (ccw), the water out of the slope (cw)
    m_weight = W * (PATH[-1, 0] - cx)
    assert m_water < 0 < m_weight
    assert sf.overturning == pytest.approx(-m_water / m_weight, rel=1e-4)
    assert sf.overturning == pytest.approx(0.783, abs=2e-3)
    # the forces that hold it: only the seat's two segments (down at 27 degrees, up at 38 to
    # the face), none on the slanted initial crack or the overhang
    seat = {(tuple(np.round(p["from"], 6)), tuple(np.round(p["to"], 6))): p for p in sf.seat}
    assert set(seat) == {(tuple(np.round(PATH[11], 6)), tuple(np.round(PATH[12], 6))),
                         (tuple(np.round(PATH[12], 6)), tuple(np.round(PATH[13], 6)))}
    total = np.zeros(2)
    for p in sf.seat:
        d = np.subtract(p["to"], p["from"])
        n = np.array([-d[1], d[0]]) / np.linalg.norm(d)              # into the mass (above)
        t = np.array([-n[1], n[0]])
        assert p["normal"] > 0.2 * W
        assert abs(p["shear"]) <= (C * np.linalg.norm(d) + p["normal"] * TAN_PHI) / FS_CAP * (1 + 1e-6)
        total += p["normal"] * n + p["shear"] * t
    # and they balance the weight and the water (the module integrates the water per segment
    # from its vertex pressures: 0.05 % off the quadrature where the drained law bends)
    np.testing.assert_allclose(total + water + [0.0, -W], 0.0, atol=1e-3 * W)
    rec = sf.record()
    assert rec["overturning"] == sf.overturning and len(rec["seat"]) == 2


def test_column_toppling_on_its_foot_has_no_seat():
    """A 1 m x 10 m column on a flat base with a full tension crack behind it: about its foot
    the water's gamma_w H^3 / 6 beats the weight's gamma b^2 H / 2 13.86 times: no strength
    holds it (factor 0, no seat)."""
    H, b = 10.0, 1.0
    mass = np.array([[0, 0], [b, 0], [b, H], [0, H]], float)
    surface = np.array([[0, H], [0, 0], [b, 0]], float)
    pressure = GW * (H - surface[:, 1])
    pressure[-1] = 0.0                                   # drains along the base to its exit
    sf = factor_of_safety(mass, surface, C, TAN_PHI, pressure, GAMMA, method="rigid")
    # the base's uplift turns it out too: gamma_w H b^2 / 3 about the foot
    expected = (GW * H ** 3 / 6 + GW * H * b ** 2 / 3) / (GAMMA * b * H * b / 2)
    assert sf.overturning == pytest.approx(expected, rel=1e-9)
    assert sf.factor == 0.0 and sf.seat == ()


def test_planar_record_has_no_seat():
    mass = np.array([[0, 0], [10, 0], [10, 5]], float)
    surface = np.array([[10, 5], [0, 0]], float)
    sf = factor_of_safety(mass[[0, 2, 1]], surface[::-1], C, TAN_PHI, np.zeros(2), GAMMA)
    assert sf.method.startswith("planar") and "seat" not in sf.record()
