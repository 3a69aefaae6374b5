"""Physical covers: the connected parts of each node's star, cut by the cracks.

A cover is a set of (piece, vertex) slots with the same math node. Two slots of node i join when
their pieces lie in the two triangles on either side of a grid edge through i, belong to the same
body, and touch along that edge over a positive length (their footprints on the edge overlap).
Whole triangles cover their edges fully; cut pieces cover the parts of their rings that lie on
the triangle's edges. The slots' connected components (scipy's union-find) are the covers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .grid import Grid
from .pieces import Pieces

#: footprints must overlap by this fraction of an edge to join two pieces
MIN_OVERLAP = 1e-12


@dataclass(frozen=True)
class Covers:
    """The cover of each piece's three vertices, numbered by node so neighbours are close."""

    piece_covers: np.ndarray   # (npieces, 3) cover of vertex k of the piece's triangle
    node: np.ndarray           # (ncovers,) math node of each cover

    @property
    def n(self) -> int:
        return len(self.node)


def _footprints(grid: Grid, pieces: Pieces, subset: np.ndarray) -> tuple[np.ndarray, ...]:
    """Intervals (edge key, piece, s0, s1) that the pieces in ``subset`` (a mask) cover on
    their triangles' edges."""
    tri_nodes = grid.triangle_nodes(pieces.tri)
    whole = np.flatnonzero(~pieces.cut & subset)
    # whole triangles: [0, 1] on each of their three edges
    wa = tri_nodes[whole]
    wb = np.roll(wa, -1, axis=1)
    keys = [np.minimum(wa, wb).ravel() * grid.nx * grid.ny + np.maximum(wa, wb).ravel()]
    piece = [np.repeat(whole, 3)]
    s0, s1 = [np.zeros(3 * len(whole))], [np.ones(3 * len(whole))]

    # cut pieces: ring edges that lie on one of the triangle's edges
    ep, exy = pieces.edges(only_cut=True)
    ep, exy = ep[subset[ep]], exy[subset[ep]]
    if len(ep):
        txy = grid.triangle_xy(pieces.tri[ep])                  # (e, 3, 2)
        tn = tri_nodes[ep]
        scale = max(np.abs(txy).max(), grid.h)
        tol = max(1e-11 * grid.h, 64 * np.finfo(float).eps * scale)
        for k in range(3):
            a_id, b_id = tn[:, k], tn[:, (k + 1) % 3]
            lo = np.where(a_id < b_id, k, (k + 1) % 3)
            hi = np.where(a_id < b_id, (k + 1) % 3, k)
            A = txy[np.arange(len(ep)), lo]
            B = txy[np.arange(len(ep)), hi]
            d = B - A
            L2 = np.einsum("ij,ij->i", d, d)
            nrm = np.stack([-d[:, 1], d[:, 0]], -1) / np.sqrt(L2)[:, None]
            dist0 = np.abs(np.einsum("ij,ij->i", exy[:, 0] - A, nrm))
            dist1 = np.abs(np.einsum("ij,ij->i", exy[:, 1] - A, nrm))
            on = (dist0 < tol) & (dist1 < tol)
            t0 = np.einsum("ij,ij->i", exy[on, 0] - A[on], d[on]) / L2[on]
            t1 = np.einsum("ij,ij->i", exy[on, 1] - A[on], d[on]) / L2[on]
            keys.append(np.minimum(a_id, b_id)[on] * grid.nx * grid.ny + np.maximum(a_id, b_id)[on])
            piece.append(ep[on])
            s0.append(np.clip(np.minimum(t0, t1), 0, 1))
            s1.append(np.clip(np.maximum(t0, t1), 0, 1))
    return (np.concatenate(keys), np.concatenate(piece), np.concatenate(s0), np.concatenate(s1))


def _pairs_within_groups(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All index pairs (a, b), a < b, of entries with equal key (key sorted)."""
    _, start, count = np.unique(key, return_index=True, return_counts=True)
    group_end = np.repeat(start + count, count)
    pos = np.arange(len(key))
    n_after = group_end - pos - 1
    a = np.repeat(pos, n_after)
    b = a + 1 + (np.arange(n_after.sum()) - np.repeat(np.cumsum(n_after) - n_after, n_after))
    return a, b


def _slot_joins(grid: Grid, pieces: Pieces, subset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of slots (3 * piece + vertex) that join, among the pieces in ``subset`` (a mask)."""
    key, piece, s0, s1 = _footprints(grid, pieces, subset)
    order = np.argsort(key, kind="stable")
    key, piece, s0, s1 = key[order], piece[order], s0[order], s1[order]
    a, b = _pairs_within_groups(key)
    pa, pb = piece[a], piece[b]
    overlap = np.minimum(s1[a], s1[b]) - np.maximum(s0[a], s0[b])
    ok = ((pieces.tri[pa] != pieces.tri[pb]) & (pieces.body[pa] == pieces.body[pb])
          & (overlap > MIN_OVERLAP))
    pa, pb, ek = pa[ok], pb[ok], key[a][ok]
    tri_nodes = grid.triangle_nodes(pieces.tri)
    nn = grid.nx * grid.ny
    rows, cols = [], []
    for node in (ek // nn, ek % nn):
        ka = np.argmax(tri_nodes[pa] == node[:, None], axis=1)
        kb = np.argmax(tri_nodes[pb] == node[:, None], axis=1)
        rows.append(3 * pa + ka)
        cols.append(3 * pb + kb)
    return np.concatenate(rows), np.concatenate(cols)


def _components(rows: np.ndarray, cols: np.ndarray, n: int) -> np.ndarray:
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _numbered(label: np.ndarray, slot_node: np.ndarray) -> Covers:
    """Covers from a component label per slot, numbered by (node, first slot)."""
    _, label = np.unique(label, return_inverse=True)
    ncomp = int(label.max(initial=-1)) + 1
    nslots = len(label)
    comp_node = np.empty(ncomp, dtype=np.int64)
    comp_node[label] = slot_node
    first_slot = np.full(ncomp, nslots, dtype=np.int64)
    np.minimum.at(first_slot, label, np.arange(nslots))
    order = np.lexsort((first_slot, comp_node))
    new_id = np.empty(ncomp, dtype=np.int64)
    new_id[order] = np.arange(ncomp)
    return Covers(piece_covers=new_id[label].reshape(-1, 3), node=comp_node[order])


def build_covers(grid: Grid, pieces: Pieces) -> Covers:
    """Union-find the (piece, vertex) slots into physical covers."""
    n = len(pieces)
    rows, cols = _slot_joins(grid, pieces, np.ones(n, dtype=bool))
    label = _components(rows, cols, 3 * n)
    return _numbered(label, grid.triangle_nodes(pieces.tri).ravel())


def update_covers(grid: Grid, pieces: Pieces, old: Covers, source: np.ndarray,
                  affected: np.ndarray) -> tuple[Covers, int]:
    """Covers after the triangles ``affected`` were re-cut (pieces from ``recut``).

    Only the covers of the affected triangles' nodes are found again, by union-find over the
    pieces of those nodes' stars; every other slot keeps its cover. The numbering is the one a
    build from scratch gives. Also returns how many covers were re-found.
    """
    tri_nodes = grid.triangle_nodes(pieces.tri)
    nodes = np.unique(grid.triangle_nodes(affected))
    slot_node = tri_nodes.ravel()
    redo = np.isin(slot_node, nodes)
    star = redo.reshape(-1, 3).any(axis=1)
    rows, cols = _slot_joins(grid, pieces, star)
    keep = redo[rows] & redo[cols]
    rows, cols = rows[keep], cols[keep]
    label = np.empty(len(slot_node), dtype=np.int64)
    kept = np.flatnonzero(~redo)
    label[kept] = old.piece_covers[source[kept // 3], kept % 3]
    sub = np.flatnonzero(redo)
    local = np.full(len(slot_node), -1, dtype=np.int64)
    local[sub] = np.arange(len(sub))
    comp = _components(local[rows], local[cols], len(sub))
    label[sub] = old.n + comp
    return _numbered(label, slot_node), int(comp.max(initial=-1)) + 1


def count_parts(covers: Covers) -> int:
    """Number of separate parts of the material: pieces joined through shared covers."""
    n = len(covers.piece_covers)
    if n == 0:
        return 0
    pieces = np.repeat(np.arange(n), 3)
    graph = coo_matrix((np.ones(3 * n, dtype=np.int8), (pieces, n + covers.piece_covers.ravel())),
                       shape=(n + covers.n, n + covers.n))
    ncomp, label = connected_components(graph, directed=False)
    return len(np.unique(label[:n]))
