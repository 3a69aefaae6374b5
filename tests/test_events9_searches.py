"""The small searches of a growth event's re-cut: ``Grid.locate`` (all six candidate triangles
of a point tested at once) and the membership tests of ``pmm.discretize.spliced_edges``
(search in sorted ids and disjoint ranges instead of ``np.isin``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pmm.discretize import _in_ranges, _in_sorted
from pmm.geometry.grid import barycentric, grid_covering


def _locate_one_by_one(grid, xy: np.ndarray) -> np.ndarray:
    """Grid.locate on an unmoved grid, candidate by candidate, in the order locate takes them
    (columns i-1, i, i+1 of the point's strip, up before down; the first that holds wins)."""
    xy = np.atleast_2d(xy)
    jf = (xy[:, 1] - grid.origin[1]) / grid.dy
    j = np.floor(jf).astype(np.int64)
    t = jf - j
    odd = (j % 2) == 1
    xl = (xy[:, 0] - grid.origin[0]) / grid.h - 0.5 * odd
    i = np.floor(xl - 0.5 * t * (~odd) + 0.5 * t * odd).astype(np.int64)
    best = np.full(len(xy), -1, dtype=np.int64)
    for di in (-1, 0, 1):
        for down in (0, 1):
            ir, jr = i + di - grid.i0, j - grid.j0
            ok = (ir >= 0) & (ir < grid.nx - 1) & (jr >= 0) & (jr < grid.ny - 1)
            tri = np.where(ok, 2 * (jr * (grid.nx - 1) + ir) + down, 0)
            lam = barycentric(grid.regular_xy(grid.triangle_nodes(tri)), xy)
            inside = ok & (lam.min(axis=1) >= -1e-12) & (best < 0)
            best[inside] = tri[inside]
    return best


@pytest.mark.parametrize("h, origin", [(0.034, (0.0, 0.0)), (0.5, (0.13, -0.2))])
def test_locate_holds_and_ties_as_candidate_by_candidate(h, origin):
    grid = grid_covering((-2.0, -2.0, 2.0, 2.0), h, origin)
    rng = np.random.default_rng(3)
    nodes = rng.integers(0, grid.nx * grid.ny, 500)
    others = rng.integers(0, grid.nx * grid.ny, 500)
    pts = np.concatenate([rng.uniform(-2.5, 2.5, (3000, 2)),          # some outside the window
                          grid.regular_xy(nodes),                       # on nodes: ties of 6
                          0.5 * (grid.regular_xy(nodes) + grid.regular_xy(others))])
    found = grid.locate(pts)
    assert np.array_equal(found, _locate_one_by_one(grid, pts))
    inside = found >= 0
    lam = barycentric(grid.triangle_xy(found[inside]), pts[inside])
    assert lam.min() >= -1e-9                               # each found triangle holds its point
    assert inside.sum() > 2000 and (~inside).sum() > 0
    assert grid.locate(np.zeros((0, 2))).shape == (0,)


def test_locate_on_moved_nodes_finds_a_holding_triangle():
    grid = grid_covering((-2.0, -2.0, 2.0, 2.0), 0.25)
    node = grid.nx * 7 + 9
    x, y = grid.regular_xy(np.array([node]))[0]
    moved = replace(grid, moved=((node, x + 0.08, y - 0.05),))
    pts = np.random.default_rng(5).uniform([x - 0.3, y - 0.3], [x + 0.3, y + 0.3], (2000, 2))
    found = moved.locate(pts)
    assert (found >= 0).all()
    lam = barycentric(moved.triangle_xy(found), pts)
    assert lam.min() >= -1e-9


def test_membership_by_search_equals_isin():
    rng = np.random.default_rng(7)
    for _ in range(50):
        lo = np.sort(rng.choice(400, 20, replace=False))[::2]
        hi = lo + rng.integers(0, 3, len(lo))                  # disjoint, some empty
        hi = np.minimum(hi, np.concatenate([lo[1:], [1000]]))
        members = np.concatenate([np.arange(a, b) for a, b in zip(lo, hi)] + [[]]).astype(int)
        x = rng.integers(-5, 420, 300)
        assert np.array_equal(_in_ranges(x, lo, hi), np.isin(x, members))
        ids = np.unique(rng.integers(0, 400, rng.integers(0, 30)))
        assert np.array_equal(_in_sorted(x, ids), np.isin(x, ids))
    assert not _in_ranges(np.arange(3), np.zeros(0, int), np.zeros(0, int)).any()
