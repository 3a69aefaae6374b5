"""Results on pieces: displacement at points, stress per piece, probe values (numpy only)."""

from __future__ import annotations

import numpy as np
import shapely

from .discretize import Discretization
from .fem.elasticity import piece_strain, shape_values
from .geometry.grid import barycentric


def displacement_at(disc: Discretization, pieces: np.ndarray, piece_u: np.ndarray,
                    xy: np.ndarray) -> np.ndarray:
    """u (m, 2) at points xy (m, 2) of pieces (m,) whose cover values are piece_u (m, 6)."""
    phi = barycentric(disc.grid.triangle_xy(disc.pieces.tri[pieces]), xy)
    u = piece_u.reshape(-1, 3, 2)
    return np.einsum("mk,mkc->mc", phi, u)


def piece_stress(disc: Discretization, D: np.ndarray, pieces: np.ndarray,
                 piece_u: np.ndarray) -> np.ndarray:
    """Constant stress (m, 3) = D B u of pieces (xx, yy, xy)."""
    B = piece_strain(disc.grid, disc.pieces.tri[pieces])
    Dp = D[disc.material[pieces]]
    return np.einsum("mij,mjk,mk->mi", Dp, B, piece_u)


def piece_at(disc: Discretization, point: np.ndarray) -> int:
    """The piece of material that holds a point (the nearest one when it is on a boundary)."""
    tri = disc.grid.locate(np.asarray(point, float)[None])[0]
    cand = np.flatnonzero(disc.pieces.tri == tri)
    if len(cand) == 0:  # on a boundary of the grid cell: look at the neighbouring cells' pieces
        c = disc.pieces.centroid
        cand = np.flatnonzero(np.hypot(*(c - point).T) < 2 * disc.grid.h)
    if len(cand) == 0:
        return -1
    dist = np.array([_distance(disc, p, point) for p in cand])
    return int(cand[np.argmin(dist)])


def _distance(disc: Discretization, piece: int, point: np.ndarray) -> float:
    g = disc.pieces.geoms[piece]
    if g is None:
        lam = barycentric(disc.grid.triangle_xy(disc.pieces.tri[[piece]]), point[None])[0]
        if lam.min() >= 0:
            return 0.0
        g = shapely.Polygon(disc.grid.triangle_xy(disc.pieces.tri[[piece]])[0])
    return float(shapely.distance(g, shapely.Point(point)))


__all__ = ["displacement_at", "piece_stress", "piece_at", "shape_values"]
