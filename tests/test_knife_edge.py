"""The rigid block's contact points sit in from the path's vertices: a column whose weight and
water pass just inside its toe corner is not held on that corner (the coarse slope's factor
2.62 stood on such a knife edge while the model's column toppled)."""

import numpy as np
import pytest

from pmm.stability import factor_of_safety

GAMMA = 20e3
#: a 1 m wide, 4 m tall column on a level base, water in the crack behind it and under it
MASS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 4.0], [0.0, 4.0]])
SURFACE = np.array([[0.0, 4.0], [0.0, 0.0], [1.0, 0.0]])


def factor(p0: float, inset: float = 0.0) -> float:
    return factor_of_safety(MASS, SURFACE, 0.0, 1.0, np.array([0.0, p0, 0.0]), GAMMA,
                            method="rigid", inset=inset).factor


@pytest.fixture(scope="module")
def tipping():
    """The water pressure at the crack's bottom that tips the column over its toe corner."""
    lo, hi = 0.0, GAMMA
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if factor(mid) > 0 else (lo, mid)
    return lo


def test_on_the_corner_the_column_stands_to_the_last(tipping):
    assert factor(0.999 * tipping) > 1.0       # only sliding counts there
    assert factor(1.001 * tipping) == 0.0


def test_in_from_the_corner_it_topples_first(tipping):
    assert factor(0.999 * tipping, inset=0.1) == 0.0
    assert factor(0.5 * tipping, inset=0.1) == pytest.approx(factor(0.5 * tipping), rel=1e-6)
