"""Linear elasticity on pieces: constant strain per piece, so every integral is closed form.

All pieces of "up" triangles share one strain matrix B, all of "down" triangles another
(the grid is regular), so a piece's stiffness is its area times one of 2 x (materials)
reference matrices: assembly costs one multiply per entry. The few triangles around a node
moved onto a crack tip (Grid.moved_triangles) take their own B.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid, barycentric


def elastic_matrix(young: float, poisson: float, plane: str) -> np.ndarray:
    """Voigt D (3, 3) for stress (xx, yy, xy) from strain (xx, yy, 2 xy)."""
    if plane == "strain":
        e = young / (1 - poisson**2)
        nu = poisson / (1 - poisson)
    else:
        e, nu = young, poisson
    c = e / (1 - nu**2)
    return c * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1 - nu) / 2]])


def strain_matrix(tri_xy: np.ndarray) -> np.ndarray:
    """B (n, 3, 6) of linear triangles (n, 3, 2); dofs ordered (u0x, u0y, u1x, ...)."""
    a, b, c = tri_xy[:, 0], tri_xy[:, 1], tri_xy[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    dx = np.stack([b[:, 1] - c[:, 1], c[:, 1] - a[:, 1], a[:, 1] - b[:, 1]], -1) / det[:, None]
    dy = np.stack([c[:, 0] - b[:, 0], a[:, 0] - c[:, 0], b[:, 0] - a[:, 0]], -1) / det[:, None]
    B = np.zeros((len(tri_xy), 3, 6))
    B[:, 0, 0::2] = dx
    B[:, 1, 1::2] = dy
    B[:, 2, 0::2] = dy
    B[:, 2, 1::2] = dx
    return B


def reference_strain(grid: Grid) -> np.ndarray:
    """B (2, 3, 6) of the grid's regular up (0) and down (1) triangles."""
    return strain_matrix(grid.regular_xy(grid.triangle_nodes(np.array([0, 1]))))


def piece_strain(grid: Grid, tri: np.ndarray) -> np.ndarray:
    """B (n, 3, 6) of the triangles of the given pieces."""
    tri = np.asarray(tri)
    B = reference_strain(grid)[tri % 2]
    if grid.moved:
        odd = grid.is_moved_triangle(tri)
        if odd.any():
            B[odd] = strain_matrix(grid.triangle_xy(tri[odd]).reshape(-1, 3, 2))
    return B


def piece_stiffness(grid: Grid, tri: np.ndarray, area: np.ndarray, mat: np.ndarray,
                    D: np.ndarray, thickness: float = 1.0,
                    out: np.ndarray | None = None) -> np.ndarray:
    """K_P = A_P B^T D B (n, 6, 6) for pieces with triangle ``tri`` and material index ``mat``,
    written into ``out`` when given (one array of that size is touched, no temporaries)."""
    B = reference_strain(grid)
    kref = np.einsum("sji,mjk,skl->msil", B, D, B)          # (materials, 2, 6, 6)
    kind = 2 * np.asarray(mat) + np.asarray(tri) % 2
    if out is None:
        out = np.empty((len(kind), 6, 6))
    np.take(kref.reshape(-1, 6, 6), kind, axis=0, out=out)
    if grid.moved:
        odd = np.flatnonzero(grid.is_moved_triangle(tri))
        if len(odd):
            Bo = piece_strain(grid, np.asarray(tri)[odd])
            out[odd] = np.einsum("nji,njk,nkl->nil", Bo, D[np.asarray(mat)[odd]], Bo)
    out *= (thickness * np.asarray(area))[:, None, None]
    return out


def shape_values(grid: Grid, tri: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """phi_k (n, 3) of each piece's triangle at points xy (n, 2)."""
    return barycentric(grid.triangle_xy(tri), xy)


def body_force(grid: Grid, tri: np.ndarray, area: np.ndarray, centroid: np.ndarray,
               force: np.ndarray, whole: np.ndarray | None = None) -> np.ndarray:
    """f_k = A_P phi_k(x_P) b (n, 6) for a body force b (n, 2) per unit volume, exact for linear phi.

    ``whole`` (n,) marks pieces that are their whole triangle: phi_k(x_P) = 1/3 there."""
    if whole is None:
        phi = shape_values(grid, tri, centroid)
    else:
        phi = np.full((len(tri), 3), 1.0 / 3.0)
        cut = np.flatnonzero(~whole)
        phi[cut] = shape_values(grid, tri[cut], centroid[cut])
    phi = phi * area[:, None]
    f = np.zeros((len(tri), 6))
    f[:, 0::2] = phi * force[:, :1]
    f[:, 1::2] = phi * force[:, 1:]
    return f


def interpolation_matrix(phi: np.ndarray) -> np.ndarray:
    """N (n, 2, 6) so that u(x) = N u_P, from phi (n, 3)."""
    N = np.zeros((len(phi), 2, 6))
    N[:, 0, 0::2] = phi
    N[:, 1, 1::2] = phi
    return N


def von_mises(stress: np.ndarray, poisson: np.ndarray, plane: str) -> np.ndarray:
    """Von Mises stress of (n, 3) in-plane stresses; plane strain adds szz = nu (sxx + syy)."""
    sx, sy, txy = stress[:, 0], stress[:, 1], stress[:, 2]
    sz = poisson * (sx + sy) if plane == "strain" else np.zeros_like(sx)
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3 * txy**2)
