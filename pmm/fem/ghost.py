"""Ghost penalty for weak covers: ties a sliver piece's strain to its neighbours'.

A cover whose pieces add up to a sliver (a corner a boundary nearly cuts off) is barely held by
the stiffness, so the sliver's strain is not controlled (its stress grows as it shrinks). Each
piece that carries such a cover is coupled to every non-weak piece of its body that shares one
of its covers, by the energy

    1/2 gamma A_T (eps_P - eps_Q) . D (eps_P - eps_Q),

A_T the area of a grid triangle. An affine field has equal strain everywhere, so the term is
consistent (the patch test stays exact); it only acts where the strain jumps next to a sliver.
"""

from __future__ import annotations

import numpy as np

from ..geometry.covers import Covers
from ..geometry.grid import Grid
from ..geometry.pieces import Pieces
from .elasticity import reference_strain

#: a cover whose pieces add up to less than this fraction of a triangle is weak
WEAK_COVER = 1e-3
#: penalty weight, relative to a whole triangle's stiffness
GAMMA = 1e-3


def ghost_pairs(grid: Grid, pieces: Pieces, covers: Covers) -> np.ndarray:
    """(k, 2) pairs (weak piece, neighbour sharing one of its sound covers), same body."""
    pc = covers.piece_covers
    support = np.bincount(pc.ravel(), weights=np.repeat(pieces.area, 3), minlength=covers.n)
    weak_cover = support < WEAK_COVER * grid.triangle_area
    if not weak_cover.any():
        return np.zeros((0, 2), np.int64)
    weak = np.flatnonzero(weak_cover[pc].any(axis=1))
    is_weak = np.zeros(len(pc), dtype=bool)
    is_weak[weak] = True
    # pieces of each cover, by a sort of the (cover, piece) incidences
    inc_cover = pc.ravel()
    inc_piece = np.repeat(np.arange(len(pc)), 3)
    order = np.argsort(inc_cover, kind="stable")
    inc_cover, inc_piece = inc_cover[order], inc_piece[order]
    start = np.searchsorted(inc_cover, np.arange(covers.n))
    end = np.searchsorted(inc_cover, np.arange(covers.n), side="right")
    # the sound covers of the weak pieces, then every piece on them
    wp = np.repeat(weak, 3)
    wc = pc[weak].ravel()
    sound = ~weak_cover[wc]
    wp, wc = wp[sound], wc[sound]
    counts = end[wc] - start[wc]
    a = np.repeat(wp, counts)
    b = inc_piece[np.repeat(start[wc], counts) + np.arange(counts.sum())
                  - np.repeat(np.cumsum(counts) - counts, counts)]
    keep = (b != a) & ~is_weak[b] & (pieces.body[a] == pieces.body[b])
    pairs = np.unique(np.stack([a[keep], b[keep]], axis=1), axis=0)
    return pairs.reshape(-1, 2)


def ghost_matrices(grid: Grid, tri: np.ndarray, pairs: np.ndarray, D: np.ndarray) -> np.ndarray:
    """K (k, 12, 12) on the covers [P's three, Q's three] of each pair; D (k, 3, 3)."""
    B = reference_strain(grid)
    M = np.concatenate([B[tri[pairs[:, 0]] % 2], -B[tri[pairs[:, 1]] % 2]], axis=2)
    return GAMMA * grid.triangle_area * np.einsum("mai,mab,mbj->mij", M, D, M)
