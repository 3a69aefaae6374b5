"""Fixed supports by Nitsche's method, integrated along the supported boundary edges.

The manifold method's nodes lie outside the body, so a support cannot be put on a node. The
symmetric Nitsche terms keep the method consistent (an affine field is reproduced exactly,
unlike a plain penalty) and symmetric:

    -int (P t(u)) . v  - int (P t(v)) . u  + int beta (P u) . v,     t(u) = sigma(u) n,

with P the projector on the fixed directions. The strain is constant on a piece, so the first
two terms are L * phi(mid) exactly. Coercivity needs beta >= 4 C L_P / A_P with L_P the fixed
length of piece P, A_P its area and C = 1.5 lambda_max(D) (the trace bound for constant stress);
beta is that, but never below BETA_MIN * lambda_max(D) / h. On a sliver piece beta grows as
1/A_P: the sliver is held as by a stiff penalty, which is what keeps it finite.
"""

from __future__ import annotations

import numpy as np

from ..geometry.grid import Grid
from .edges import Edges
from .elasticity import interpolation_matrix, piece_strain, shape_values

BETA_MIN = 10.0
TRACE_C = 1.5
#: 2-point Gauss rule on [0, 1]
GAUSS_T = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])
GAUSS_W = np.array([0.5, 0.5])

FIX_PROJECTOR = {"x": np.diag([1.0, 0.0]), "y": np.diag([0.0, 1.0]), "xy": np.eye(2)}


def traction_operator(normal: np.ndarray) -> np.ndarray:
    """Nn (m, 2, 3) mapping Voigt stress to the traction on a face of normal n."""
    N = np.zeros((len(normal), 2, 3))
    N[:, 0, 0] = normal[:, 0]
    N[:, 0, 2] = normal[:, 1]
    N[:, 1, 1] = normal[:, 1]
    N[:, 1, 2] = normal[:, 0]
    return N


def nitsche_beta(grid: Grid, area: np.ndarray, edges: Edges, D: np.ndarray) -> np.ndarray:
    """Nitsche parameter (m,) per edge: the coercivity bound of its piece, at least BETA_MIN/h."""
    lam_max = np.linalg.eigvalsh(D)[:, -1]
    fixed_len = np.bincount(edges.piece, weights=edges.length, minlength=len(area))[edges.piece]
    return lam_max * np.maximum(4 * TRACE_C * fixed_len / area[edges.piece], BETA_MIN / grid.h)


def nitsche_matrices(grid: Grid, tri: np.ndarray, area: np.ndarray, edges: Edges,
                     projector: np.ndarray, D: np.ndarray, thickness: float = 1.0) -> np.ndarray:
    """K_e (m, 6, 6) of each supported edge, on the covers of its piece.

    ``tri``/``area`` are per piece; ``projector`` (m, 2, 2) and ``D`` (m, 3, 3) per edge.
    """
    m = len(edges.piece)
    if m == 0:
        return np.zeros((0, 6, 6))
    L = edges.length
    t_piece = tri[edges.piece]
    B = piece_strain(grid, t_piece)
    T = traction_operator(edges.normal) @ D @ B                     # (m, 2, 6)
    mid = 0.5 * (edges.xy[:, 0] + edges.xy[:, 1])
    Nm = interpolation_matrix(shape_values(grid, t_piece, mid))     # (m, 2, 6)
    cons = L[:, None, None] * np.einsum("mai,mab,mbj->mij", Nm, projector, T)
    beta = nitsche_beta(grid, area, edges, D)
    pen = np.zeros((m, 6, 6))
    for t, w in zip(GAUSS_T, GAUSS_W):
        x = edges.xy[:, 0] + t * (edges.xy[:, 1] - edges.xy[:, 0])
        Ng = interpolation_matrix(shape_values(grid, t_piece, x))
        pen += (w * L * beta)[:, None, None] * np.einsum("mai,mab,mbj->mij", Ng, projector, Ng)
    return thickness * (pen - cons - np.transpose(cons, (0, 2, 1)))


def nitsche_rhs(grid: Grid, tri: np.ndarray, area: np.ndarray, edges: Edges,
                projector: np.ndarray, D: np.ndarray, value, thickness: float = 1.0) -> np.ndarray:
    """f_e (m, 6) of an imposed displacement g: -int (P t(v)) . g + int beta (P g) . v."""
    m = len(edges.piece)
    if m == 0:
        return np.zeros((0, 6))
    L = edges.length
    t_piece = tri[edges.piece]
    T = traction_operator(edges.normal) @ D @ piece_strain(grid, t_piece)
    beta = nitsche_beta(grid, area, edges, D)
    f = np.zeros((m, 6))
    for t, w in zip(GAUSS_T, GAUSS_W):
        x = edges.xy[:, 0] + t * (edges.xy[:, 1] - edges.xy[:, 0])
        Pg = np.einsum("mab,mb->ma", projector, value(x))
        Ng = interpolation_matrix(shape_values(grid, t_piece, x))
        f += (w * L)[:, None] * (np.einsum("mai,ma->mi", Ng, beta[:, None] * Pg)
                                 - np.einsum("mai,ma->mi", T, Pg))
    return thickness * f
