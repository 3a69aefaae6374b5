"""Rigid-rotation correction of the pieces' strain and stress (co-rotational, numpy only).

A piece deforms affinely: x = X + u(X) with the constant gradient F = I + grad u. Its
rotation R is the polar part of F (in 2D the angle atan2(F21 - F12, F11 + F22)). Strain is
measured in the piece's rotated frame, from the co-rotated cover values
u'_k = R^T (X_k + u_k) - X_k (X_k the triangle's nodes), so that eps' = B u' is zero for any
rigid motion, however large the rotation; the stress is D B u' turned back by R, and the
piece's internal force is R K_P u' (K_P = A_P B^T D B). For R = I all of this is the linear
theory; the difference from it, ``internal_correction``, is what the dynamic stage adds to
K u. The strain energy is 1/2 u'^T K_P u'.

This is the total (path-independent) form of "accumulate the stress increments and rotate the
accumulated stress with the piece": for a linear elastic piece both give the same stress for
small strain, and the total form has no drift under large rotations.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid
from .elasticity import reference_strain


def rotations(grid: Grid, tri: np.ndarray, piece_u: np.ndarray) -> np.ndarray:
    """Rotation angle (m,) of each piece from its cover values (m, 6)."""
    B = reference_strain(grid)[tri % 2]                      # (m, 3, 6)
    dx, dy = B[:, 0, 0::2], B[:, 1, 1::2]                     # (m, 3) grad phi_k
    u = piece_u.reshape(-1, 3, 2)
    F = np.eye(2) + np.stack([np.stack([np.einsum("mk,mk->m", u[..., 0], dx),
                                        np.einsum("mk,mk->m", u[..., 0], dy)], -1),
                              np.stack([np.einsum("mk,mk->m", u[..., 1], dx),
                                        np.einsum("mk,mk->m", u[..., 1], dy)], -1)], -2)
    return np.arctan2(F[:, 1, 0] - F[:, 0, 1], F[:, 0, 0] + F[:, 1, 1])


def _rot(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)     # (m, 2, 2)


def corotated(grid: Grid, tri: np.ndarray, nodes: np.ndarray, piece_u: np.ndarray):
    """(R (m, 2, 2), u' (m, 6)): each piece's rotation and its co-rotated cover values."""
    R = _rot(rotations(grid, tri, piece_u))
    X = grid.node_xy(nodes)                                  # (m, 3, 2)
    x = X + piece_u.reshape(-1, 3, 2)
    up = np.einsum("mba,mkb->mka", R, x) - X                 # R^T x - X
    return R, up.reshape(-1, 6)


def corotated_stress(grid: Grid, tri: np.ndarray, nodes: np.ndarray, piece_u: np.ndarray,
                     D: np.ndarray) -> np.ndarray:
    """Stress (m, 3) (xx, yy, xy) in the global frame; D (m, 3, 3) per piece."""
    R, up = corotated(grid, tri, nodes, piece_u)
    B = reference_strain(grid)[tri % 2]
    s = np.einsum("mij,mjk,mk->mi", D, B, up)
    S = np.stack([np.stack([s[:, 0], s[:, 2]], -1), np.stack([s[:, 2], s[:, 1]], -1)], -2)
    G = np.einsum("mab,mbc,mdc->mad", R, S, R)
    return np.stack([G[:, 0, 0], G[:, 1, 1], G[:, 0, 1]], -1)


def internal_correction(grid: Grid, tri: np.ndarray, nodes: np.ndarray, piece_u: np.ndarray,
                        Ke: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R K_P u' - K_P u (m, 6), 1/2 u'K_P u' - 1/2 u K_P u (m,)) per piece, Ke (m, 6, 6)."""
    R, up = corotated(grid, tri, nodes, piece_u)
    f_rot = np.einsum("mij,mj->mi", Ke, up).reshape(-1, 3, 2)
    f = np.einsum("mab,mkb->mka", R, f_rot).reshape(-1, 6) - np.einsum("mij,mj->mi", Ke, piece_u)
    e = 0.5 * (np.einsum("mi,mij,mj->m", up, Ke, up)
               - np.einsum("mi,mij,mj->m", piece_u, Ke, piece_u))
    return f, e
