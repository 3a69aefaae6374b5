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
from .elasticity import piece_strain

#: a cover whose pieces add up to less than this fraction of a triangle is weak
WEAK_COVER = 1e-3
#: penalty weight, relative to a whole triangle's stiffness
GAMMA = 1e-3


def weak_covers(grid: Grid, pieces: Pieces, covers: Covers) -> np.ndarray:
    """(ncovers,) bool: covers whose pieces add up to less than WEAK_COVER of a triangle."""
    support = np.zeros(covers.n)
    for k in range(3):
        support += np.bincount(covers.piece_covers[:, k], weights=pieces.area, minlength=covers.n)
    return support < WEAK_COVER * grid.triangle_area


def updated_weak_covers(grid: Grid, pieces: Pieces, covers: Covers, old_weak: np.ndarray,
                        old_to_new: np.ndarray, refound: np.ndarray,
                        star: np.ndarray) -> np.ndarray:
    """The weak flags after a growth event: carried over, found again for the re-found covers
    (all of whose pieces are in the re-found nodes' stars)."""
    weak = np.zeros(covers.n, dtype=bool)
    kept = old_to_new >= 0
    weak[old_to_new[kept]] = old_weak[kept]
    weak[refound] = refound_support(pieces, covers, refound, star) < WEAK_COVER * grid.triangle_area
    return weak


def refound_support(pieces: Pieces, covers: Covers, refound: np.ndarray,
                    star: np.ndarray) -> np.ndarray:
    """The summed area of the pieces of each cover ``refound`` (sorted ids), all of whose
    pieces are among ``star`` (sorted), summed as ``weak_covers`` sums them (the same pieces in
    the same order, so the same round-off)."""
    refound = np.asarray(refound, np.int64)
    support = np.zeros(len(refound))
    if not len(refound):
        return support
    pc = covers.piece_covers[star]
    area = pieces.area[star]
    for k in range(3):
        at = np.minimum(np.searchsorted(refound, pc[:, k]), len(refound) - 1)
        hit = refound[at] == pc[:, k]
        support += np.bincount(at[hit], weights=area[hit], minlength=len(refound))
    return support


def _pieces_on_covers(grid: Grid, pieces: Pieces, covers: Covers,
                      cover_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index into cover_ids, piece) for every piece that uses each cover: a search of the
    pieces of the cells around the cover's node, never of the whole table."""
    nodes = covers.node[cover_ids]
    jr, ir = nodes // grid.nx, nodes % grid.nx
    di, dj = np.meshgrid([-1, 0], [-1, 0])
    ci = ir[:, None] + di.ravel()
    cj = jr[:, None] + dj.ravel()
    ok = (ci >= 0) & (ci < grid.nx - 1) & (cj >= 0) & (cj < grid.ny - 1)
    cells = np.where(ok, cj * (grid.nx - 1) + ci, -1)
    tris = np.concatenate([2 * cells, 2 * cells + 1], axis=1)          # (k, 8)
    tris = np.where(np.concatenate([ok, ok], axis=1), tris, -1)
    owner = np.repeat(np.arange(len(cover_ids)), tris.shape[1])
    tris = tris.ravel()
    lo = np.searchsorted(pieces.tri, tris, side="left")
    hi = np.searchsorted(pieces.tri, tris, side="right")
    counts = np.where(tris >= 0, hi - lo, 0)
    own = np.repeat(owner, counts)
    piece = (np.repeat(lo, counts) + np.arange(counts.sum())
             - np.repeat(np.cumsum(counts) - counts, counts))
    uses = (covers.piece_covers[piece] == cover_ids[own][:, None]).any(axis=1)
    return own[uses], piece[uses]


def ghost_pairs(grid: Grid, pieces: Pieces, covers: Covers, weak_cover: np.ndarray) -> np.ndarray:
    """(k, 2) pairs (weak piece, neighbour sharing one of its sound covers), same body."""
    weak_ids = np.flatnonzero(weak_cover)
    if len(weak_ids) == 0:
        return np.zeros((0, 2), np.int64)
    _, weak = _pieces_on_covers(grid, pieces, covers, weak_ids)
    weak = np.unique(weak)
    pc = covers.piece_covers
    wp = np.repeat(weak, 3)
    wc = pc[weak].ravel()
    sound = ~weak_cover[wc]
    wp, wc = wp[sound], wc[sound]
    k, b = _pieces_on_covers(grid, pieces, covers, wc)
    a = wp[k]
    keep = (b != a) & ~np.isin(b, weak) & (pieces.body[a] == pieces.body[b])
    return np.unique(np.stack([a[keep], b[keep]], axis=1), axis=0).reshape(-1, 2)


def ghost_matrices(grid: Grid, tri: np.ndarray, pairs: np.ndarray, D: np.ndarray) -> np.ndarray:
    """K (k, 12, 12) on the covers [P's three, Q's three] of each pair; D (k, 3, 3)."""
    M = np.concatenate([piece_strain(grid, tri[pairs[:, 0]]),
                        -piece_strain(grid, tri[pairs[:, 1]])], axis=2)
    return GAMMA * grid.triangle_area * np.einsum("mai,mab,mbj->mij", M, D, M)
