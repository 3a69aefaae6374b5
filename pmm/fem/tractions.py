"""Surface loads on piece edges: tractions, normal pressures, and water in cracks.

A traction linear along an edge times the linear phi is quadratic, so 2-point Gauss is exact.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid
from .edges import Edges
from .elasticity import shape_values
from .supports import GAUSS_T, GAUSS_W


def edge_load(grid: Grid, tri: np.ndarray, edges: Edges, traction_at) -> np.ndarray:
    """f_e (m, 6): int phi_k t ds over each edge; ``traction_at(points (m, 2)) -> (m, 2)``."""
    m = len(edges.piece)
    f = np.zeros((m, 6))
    if m == 0:
        return f
    L = edges.length
    t_piece = tri[edges.piece]
    for t, w in zip(GAUSS_T, GAUSS_W):
        x = edges.xy[:, 0] + t * (edges.xy[:, 1] - edges.xy[:, 0])
        phi = shape_values(grid, t_piece, x) * (w * L)[:, None]
        tr = traction_at(x)
        f[:, 0::2] += phi * tr[:, :1]
        f[:, 1::2] += phi * tr[:, 1:]
    return f


def clip_below(edges: Edges, level: float) -> Edges:
    """The parts of edges below the elevation ``level`` (water stands below it)."""
    y0, y1 = edges.xy[:, 0, 1], edges.xy[:, 1, 1]
    below0, below1 = y0 < level, y1 < level
    keep = below0 | below1
    xy = edges.xy.copy()
    cross = keep & (below0 != below1)
    t = (level - y0[cross]) / (y1[cross] - y0[cross])
    pt = edges.xy[cross, 0] + t[:, None] * (edges.xy[cross, 1] - edges.xy[cross, 0])
    end = np.where(below0[cross], 1, 0)          # the end that is above the level moves
    xy[np.flatnonzero(cross), end] = pt
    return Edges(edges.piece[keep], xy[keep])


def pressure_load(grid: Grid, tri: np.ndarray, edges: Edges, pressure_at) -> np.ndarray:
    """f_e for a normal pressure ``pressure_at(points) -> (m,)`` pushing into the piece."""
    n = edges.normal

    def traction(x: np.ndarray) -> np.ndarray:
        return -pressure_at(x)[:, None] * n

    return edge_load(grid, tri, edges, traction)
