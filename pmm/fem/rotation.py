"""Rigid-rotation correction of the pieces' strain and stress (co-rotational, numpy only).

A piece deforms affinely: x = X + u(X) with the constant gradient F = I + grad u. Its
rotation R is the polar part of F (in 2D the angle atan2(F21 - F12, F11 + F22)). Strain is
measured in the piece's rotated frame, from the co-rotated cover values
u'_k = R^T (X_k + u_k) - X_k (X_k the triangle's nodes), so that eps' = B u' is zero for any
rigid motion, however large the rotation; the stress is D B u' turned back by R, and the
piece's internal force is R K_P u' (K_P = A_P B^T D B). For R = I all of this is the linear
theory; the difference from it, ``internal_correction``, is what the dynamic stage adds to
K u, and ``correction_tangent`` its derivative (for Newton on the dynamic model's static
problem, pmm.solvers.dynamic_start). The strain energy is 1/2 u'^T K_P u'.

This is the total (path-independent) form of "accumulate the stress increments and rotate the
accumulated stress with the piece": for a linear elastic piece both give the same stress for
small strain, and the total form has no drift under large rotations.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid
from .elasticity import piece_strain


def gradients(grid: Grid, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d phi_k / dx, d phi_k / dy), each (m, 3), of the pieces' triangles."""
    B = piece_strain(grid, tri)           # (m, 3, 6)
    return B[:, 0, 0::2], B[:, 1, 1::2]


def rotations(grid: Grid, tri: np.ndarray, piece_u: np.ndarray,
              grad: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Rotation angle (m,) of each piece from its cover values (m, 6) (``grad``: the
    pieces' gradients, when the caller keeps them)."""
    dx, dy = gradients(grid, tri) if grad is None else grad
    f11 = 1.0 + _dot3(piece_u, 0, dx)
    f12 = _dot3(piece_u, 0, dy)
    f21 = _dot3(piece_u, 1, dx)
    f22 = 1.0 + _dot3(piece_u, 1, dy)
    return np.arctan2(f21 - f12, f11 + f22)


def _dot3(piece_u: np.ndarray, c: int, g: np.ndarray) -> np.ndarray:
    """sum_k piece_u[:, 2 k + c] g[:, k] (m,): the sum over a piece's three nodes term by
    term, in the order of ``(piece_u[:, c::2] * g).sum(1)`` (the same numbers) without its
    slow reduction along a short axis."""
    return piece_u[:, c] * g[:, 0] + piece_u[:, c + 2] * g[:, 1] + piece_u[:, c + 4] * g[:, 2]


def _turn(c: np.ndarray, s: np.ndarray, v: np.ndarray, inverse: bool = False) -> np.ndarray:
    """R v (or R^T v) for (m, 6) cover vectors, R = [[c, -s], [s, c]] per row."""
    if inverse:
        s = -s
    x, y = v[:, 0::2], v[:, 1::2]
    out = np.empty_like(v)
    out[:, 0::2] = c[:, None] * x - s[:, None] * y
    out[:, 1::2] = s[:, None] * x + c[:, None] * y
    return out


def corotated(grid: Grid, tri: np.ndarray, X: np.ndarray, piece_u: np.ndarray,
              grad: tuple[np.ndarray, np.ndarray] | None = None,
              theta: np.ndarray | None = None, local: np.ndarray | None = None):
    """(angle (m,), u' (m, 6)): each piece's rotation and its co-rotated cover values; X
    (m, 6) the positions of its triangle's nodes (x0, y0, x1, ...). ``theta`` (the pieces'
    ``rotations``) and ``local`` (``local_positions(X)``), when the caller has them."""
    if theta is None:
        theta = rotations(grid, tri, piece_u, grad)
    c, s = np.cos(theta), np.sin(theta)
    X = local_positions(X) if local is None else local
    return theta, _turn(c, s, X + piece_u, inverse=True) - X


def local_positions(X: np.ndarray) -> np.ndarray:
    """Node positions (m, 6) relative to each piece's first node: R^T X0 - X0 is a translation,
    which K_P does not see, so u' is the same, its round-off that of the piece's size and not
    of its distance from the origin (a 10 m cantilever settles to 2e-11 of its weight instead
    of stalling at 4e-10)."""
    return X - np.tile(X[:, :2], 3)


def node_positions(grid: Grid, nodes: np.ndarray) -> np.ndarray:
    """(m, 6) positions of the nodes (m, 3) of the pieces' triangles."""
    return grid.node_xy(nodes).reshape(-1, 6)


def corotated_stress(grid: Grid, tri: np.ndarray, nodes: np.ndarray, piece_u: np.ndarray,
                     D: np.ndarray) -> np.ndarray:
    """Stress (m, 3) (xx, yy, xy) in the global frame; D (m, 3, 3) per piece."""
    theta, up = corotated(grid, tri, node_positions(grid, nodes), piece_u)
    B = piece_strain(grid, tri)
    sl = np.einsum("mij,mjk,mk->mi", D, B, up)
    c, s = np.cos(theta), np.sin(theta)
    sxx, syy, sxy = sl[:, 0], sl[:, 1], sl[:, 2]
    return np.stack([c * c * sxx - 2 * c * s * sxy + s * s * syy,
                     s * s * sxx + 2 * c * s * sxy + c * c * syy,
                     c * s * (sxx - syy) + (c * c - s * s) * sxy], -1)


def internal_correction(grid: Grid, tri: np.ndarray, X: np.ndarray, piece_u: np.ndarray,
                        Ke: np.ndarray, grad: tuple[np.ndarray, np.ndarray] | None = None,
                        theta: np.ndarray | None = None, local: np.ndarray | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(R K_P u' - K_P u (m, 6), 1/2 u'K_P u' - 1/2 u K_P u (m,)) per piece, Ke (m, 6, 6),
    X (m, 6) the node positions (node_positions); ``theta``, ``local`` as in ``corotated``."""
    theta, up = corotated(grid, tri, X, piece_u, grad, theta, local)
    ku = np.matmul(Ke, piece_u[:, :, None])[:, :, 0]
    kup = np.matmul(Ke, up[:, :, None])[:, :, 0]
    f = _turn(np.cos(theta), np.sin(theta), kup) - ku
    e = 0.5 * ((up * kup).sum(1) - (piece_u * ku).sum(1))
    return f, e


def correction_tangent(grid: Grid, tri: np.ndarray, X: np.ndarray, piece_u: np.ndarray,
                       Ke: np.ndarray, grad: tuple[np.ndarray, np.ndarray] | None = None
                       ) -> np.ndarray:
    """d(R K_P u' - K_P u)/du (m, 6, 6): the tangent of ``internal_correction``, the turned
    stiffness R K_P R^T - K_P plus the stress's turn, R (J K_P u' - K_P J u') (x) d theta/du
    (J the quarter turn of each node's vector; K_P J X = 0, a rigid turn has no strain).
    The second term is what makes a compressed column lean further (P-delta): the linear
    theory and the turned stiffness alone have none of it."""
    dx, dy = gradients(grid, tri) if grad is None else grad
    ux, uy = piece_u[:, 0::2], piece_u[:, 1::2]
    f11 = 1.0 + (ux * dx).sum(1)
    f12 = (ux * dy).sum(1)
    f21 = (uy * dx).sum(1)
    f22 = 1.0 + (uy * dy).sum(1)
    num, den = f21 - f12, f11 + f22
    theta = np.arctan2(num, den)
    c, s = np.cos(theta), np.sin(theta)
    X = local_positions(X)
    up = _turn(c, s, X + piece_u, inverse=True) - X
    m = len(theta)
    T = np.zeros((m, 6, 6))
    for k in range(3):                  # R per node (3 blocks; not a loop over pieces)
        T[:, 2 * k, 2 * k], T[:, 2 * k, 2 * k + 1] = c, -s
        T[:, 2 * k + 1, 2 * k], T[:, 2 * k + 1, 2 * k + 1] = s, c
    turned = np.einsum("mij,mjk,mlk->mil", T, Ke, T) - Ke
    kup = np.matmul(Ke, up[:, :, None])[:, :, 0]
    a = _turn(c, s, _quarter(kup) - np.matmul(Ke, _quarter(up)[:, :, None])[:, :, 0])
    q = num * num + den * den
    b = np.empty((m, 6))
    b[:, 0::2] = (-den[:, None] * dy - num[:, None] * dx) / q[:, None]
    b[:, 1::2] = (den[:, None] * dx - num[:, None] * dy) / q[:, None]
    return turned + a[:, :, None] * b[:, None, :]


def _quarter(v: np.ndarray) -> np.ndarray:
    """J v: each node's vector of (m, 6) turned by a quarter (x, y) -> (-y, x)."""
    out = np.empty_like(v)
    out[:, 0::2], out[:, 1::2] = -v[:, 1::2], v[:, 0::2]
    return out
