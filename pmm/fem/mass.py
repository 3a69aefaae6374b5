"""Mass of the pieces: rho * integral of phi_i phi_j over each piece, in closed form (numpy only).

The shape functions of a piece are its math triangle's linear phi_k, so on a piece P with
area A, centroid c and central second moments J = integral (x - c)(x - c)^T:

    integral_P phi_i phi_j = A phi_i(c) phi_j(c) + b_i^T J b_j,     b_k = grad phi_k,

exact for any polygon (cut pieces, holes). J comes from the ring edges (Green's theorem), so a
cut piece costs a few array operations per edge. The element matrix is laid out like the
stiffness's 6x6 block (u0x, u0y, u1x, ...), so the mass shares the stiffness's sparsity; the
lumped mass (row sums, rho A phi_i(c) on the diagonal) keeps the same 6x6 layout with zeros off
the diagonal.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid, barycentric
from ..geometry.pieces import Pieces
from .elasticity import piece_strain


def central_second_moments(pieces: Pieces) -> np.ndarray:
    """J (n, 2, 2) = integral over each piece of (x - c)(x - c)^T, c its centroid."""
    piece, xy = pieces.edges(only_cut=False)
    c = pieces.centroid[piece]
    x0, y0 = (xy[:, 0] - c).T
    x1, y1 = (xy[:, 1] - c).T
    cross = x0 * y1 - x1 * y0                 # rings are oriented: holes subtract themselves
    n = len(pieces)
    ixx = np.bincount(piece, cross * (x0 * x0 + x0 * x1 + x1 * x1), n) / 12.0
    iyy = np.bincount(piece, cross * (y0 * y0 + y0 * y1 + y1 * y1), n) / 12.0
    ixy = np.bincount(piece, cross * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0), n) / 24.0
    return np.stack([np.stack([ixx, ixy], -1), np.stack([ixy, iyy], -1)], -2)


def shape_products(grid: Grid, pieces: Pieces, of: np.ndarray, J: np.ndarray) -> np.ndarray:
    """integral phi_i phi_j (m, 3, 3) over the pieces ``of`` (J: their second moments)."""
    tri = pieces.tri[of]
    phi_c = barycentric(grid.triangle_xy(tri), pieces.centroid[of])         # (m, 3)
    B = piece_strain(grid, tri)                                              # (m, 3, 6)
    grad = np.stack([B[:, 0, 0::2], B[:, 1, 1::2]], axis=-1)                 # (m, 3, 2)
    return (pieces.area[of][:, None, None] * phi_c[:, :, None] * phi_c[:, None, :]
            + np.einsum("mia,mab,mjb->mij", grad, J, grad))


def piece_mass(grid: Grid, pieces: Pieces, of: np.ndarray, density: np.ndarray,
               lumped: bool = False, J: np.ndarray | None = None) -> np.ndarray:
    """Element mass matrices (m, 6, 6) of the pieces ``of`` with densities ``density`` (m,).

    ``J``: the second moments of every piece, when the caller keeps them."""
    of = np.asarray(of, dtype=np.int64)
    J = central_second_moments(pieces)[of] if J is None else J[of]
    m3 = density[:, None, None] * shape_products(grid, pieces, of, J)
    if lumped:
        m3 = np.einsum("mij,ij->mij", np.broadcast_to(m3.sum(axis=2)[:, :, None], m3.shape),
                       np.eye(3))
    M = np.zeros((len(of), 6, 6))
    M[:, 0::2, 0::2] = m3
    M[:, 1::2, 1::2] = m3
    return M
