"""Cracks within round-off of the grid: a crack 1e-9 h to 1e-5 h above or below a row of grid
nodes (tips on nodes), and one passing that close to a node at 23 degrees, open and load their
tips as the crack exactly on the row (or through the node) does.

A crack is cut out as a strip 2e-8 h wide, so at 1e-9 h the nodes lie inside the strip but off
the crack line: the triangles on the far side must still be cut by the strip (else they stay
whole, the strip's material stays in them and that face gets no pressure).
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.verify import builders as B
from pmm.verify import exact
from pmm.verify.solve import solve

pytest.importorskip("petsc4py")

H, A, W = 0.2, 1.0, 3.0          # tips on nodes (+-5, 0) of the row y = 0
OFFSETS = [1e-9, -1e-9, 1e-7, -1e-7, 1e-5, -1e-5]
BETA = 23.0                      # the slanted crack through (near) node (0, 0)


def _griffith(centre, beta: float):
    G = B.GRIFFITH
    return solve(B.cracked_plate(H, A, beta, (0.0, 0.0, 0.0), G["p"], W, G["E"], G["nu"],
                                 centre, (0.0, 0.0)))


def _opening_and_K(s, centre, beta: float) -> tuple[float, float]:
    t = np.radians(beta)
    n = np.array([-np.sin(t), np.cos(t)])
    cod = float(s.jump(centre, n) @ n)
    K = float(np.mean([tip.K_I for tip in s.tips()]))
    return cod, K


@pytest.fixture(scope="module")
def on_grid():
    """Opening and K_I of the crack exactly on the row and exactly through the node."""
    out = {}
    for beta in (0.0, BETA):
        s = _griffith((0.0, 0.0), beta)
        out[beta] = _opening_and_K(s, (0.0, 0.0), beta)
    return out


@pytest.mark.parametrize("beta", [0.0, BETA], ids=["row", "node"])
@pytest.mark.parametrize("offset", OFFSETS)
def test_crack_near_grid_matches_on_grid(on_grid, beta, offset):
    t = np.radians(beta)
    centre = offset * H * np.array([-np.sin(t), np.cos(t)])
    s = _griffith(centre, beta)
    faces = float(s.disc.faces.length.sum())
    assert abs(faces / (4 * A) - 1) < 1e-6, faces                       # both faces, end to end
    cod, K = _opening_and_K(s, centre, beta)
    cod0, K0 = on_grid[beta]
    K_exact = exact.griffith_K(B.GRIFFITH["p"], A)
    assert abs(K0 / K_exact - 1) < 0.08                                  # the on-grid accuracy
    assert abs(cod / cod0 - 1) < 5e-3, (cod / cod0 - 1)
    assert abs(K / K0 - 1) < 5e-3, (K / K0 - 1)
