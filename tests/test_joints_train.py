"""BENCHMARKS 11 in the dynamic stage: two blocks on the 30 degree incline with their own
friction angles ([[interfaces]]), as a train when the upper one has the lower friction, apart
when it has the higher."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.verify import builders as B
from pmm.verify.solve import run_dynamic

T = 0.5          # s: half the benchmark's second keeps the test short


def slides(phi_lower: float, phi_upper: float) -> np.ndarray:
    """(rows, 3): time, the lower and the upper block's slide down the incline."""
    text = B.train_scene(phi_lower, phi_upper, duration=T, every=10**6)
    h = run_dynamic(text).history
    return np.column_stack([h[:, 0], B.train_slides(h)])


def test_the_upper_block_with_the_lower_friction_pushes_a_train():
    """phi 25 (lower block) and 15 (upper): a = g [sin a - cos a (tan 25 + tan 15) / 2] =
    1.7860 m/s^2 (measured at 0.5 s: 1.7848 and 1.7851, -0.07 % and -0.05 %; each block
    alone would go 0.943 and 2.629). The lower block is the one in front, down the slope.
    Replaces the test that set the parts' friction through the API (BENCHMARKS 11 could not
    be written as a scene)."""
    h = slides(25.0, 15.0)
    assert h[-1, 0] == pytest.approx(T)
    a = 2 * h[-1, 1:] / T**2
    assert a == pytest.approx([B.train_acceleration(25.0, 15.0)] * 2, rel=5e-3)
    assert abs(h[-1, 1] - h[-1, 2]) < 1e-3 * h[-1, 1]             # together


def test_the_upper_block_with_the_higher_friction_falls_behind():
    """phi 15 (lower) and 25 (upper): each slides on its own, g (sin a - cos a tan phi)
    (measured 2.6275 of 2.6286 and 0.9424 of 0.9434 m/s^2)."""
    h = slides(15.0, 25.0)
    a = 2 * h[-1, 1:] / T**2
    alone = [B.incline_sliding(phi, 1.0) * 2 for phi in (15.0, 25.0)]
    assert a == pytest.approx(alone, rel=1e-2)
