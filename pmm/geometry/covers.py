"""Physical covers: the connected parts of each node's star, cut by the cracks.

A cover is a set of (piece, vertex) slots with the same math node. Two slots of node i join when
their pieces lie in the two triangles on either side of a grid edge through i, belong to the same
body, and touch along that edge over a positive length (their footprints on the edge overlap).
Whole triangles cover their edges fully; cut pieces cover the parts of their rings that lie on
the triangle's edges. The slots' connected components (pmm.graphs) are the covers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..graphs import connected_components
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


@dataclass(frozen=True)
class CoverChange:
    """How an update renumbered the covers: old cover -> new id (-1: found again, gone), the
    new ids of the covers found again, and the pieces (new ids) of their nodes' stars."""

    old_to_new: np.ndarray
    refound: np.ndarray
    star: np.ndarray


def _footprints(grid: Grid, pieces: Pieces, subset: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """Intervals (edge key, piece, s0, s1) that the pieces ``subset`` (sorted ids; None for
    all) cover on their triangles' edges."""
    if subset is None:
        whole = np.flatnonzero(~pieces.cut)
    else:
        whole = subset[~pieces.cut[subset]]
    # whole triangles: [0, 1] on each of their three edges
    wa = pieces.nodes[whole]
    wb = np.roll(wa, -1, axis=1)
    keys = [np.minimum(wa, wb).ravel() * grid.nx * grid.ny + np.maximum(wa, wb).ravel()]
    piece = [np.repeat(whole, 3)]
    s0, s1 = [np.zeros(3 * len(whole))], [np.ones(3 * len(whole))]

    # cut pieces: ring edges that lie on one of the triangle's edges
    ep, exy = pieces.edges(only_cut=True, of=subset)
    if len(ep):
        tn = pieces.nodes[ep]
        txy = grid.node_xy(tn)                                  # (e, 3, 2)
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


def _slot_joins(grid: Grid, pieces: Pieces,
                subset: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of slots (3 * piece + vertex) that join, among the pieces ``subset`` (sorted ids;
    None for all)."""
    key, piece, s0, s1 = _footprints(grid, pieces, subset)
    order = np.argsort(key, kind="stable")
    key, piece, s0, s1 = key[order], piece[order], s0[order], s1[order]
    a, b = _pairs_within_groups(key)
    pa, pb = piece[a], piece[b]
    overlap = np.minimum(s1[a], s1[b]) - np.maximum(s0[a], s0[b])
    ok = ((pieces.tri[pa] != pieces.tri[pb]) & (pieces.body[pa] == pieces.body[pb])
          & (overlap > MIN_OVERLAP))
    pa, pb, ek = pa[ok], pb[ok], key[a][ok]
    nn = grid.nx * grid.ny
    na, nb = pieces.nodes[pa], pieces.nodes[pb]
    rows, cols = [], []
    for node in (ek // nn, ek % nn):
        ka = np.argmax(na == node[:, None], axis=1)
        kb = np.argmax(nb == node[:, None], axis=1)
        rows.append(3 * pa + ka)
        cols.append(3 * pb + kb)
    return np.concatenate(rows), np.concatenate(cols)


def _order(comp_node: np.ndarray, label: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """Rank of each component in the order (node, first slot); ``slots`` ascending, one per
    labelled slot."""
    ncomp = len(comp_node)
    first = np.empty(ncomp, dtype=np.int64)
    first[label[::-1]] = slots[::-1]                   # the last write, the smallest slot, wins
    order = np.lexsort((first, comp_node))
    rank = np.empty(ncomp, dtype=np.int64)
    rank[order] = np.arange(ncomp)
    return rank


def build_covers(grid: Grid, pieces: Pieces) -> Covers:
    """Union-find the (piece, vertex) slots into physical covers, numbered by (node, first
    slot)."""
    n = len(pieces)
    rows, cols = _slot_joins(grid, pieces, None)
    ncomp, label = connected_components(rows, cols, 3 * n)
    comp_node = np.empty(ncomp, dtype=np.int64)
    comp_node[label] = pieces.nodes.ravel()
    rank = _order(comp_node, label, np.arange(3 * n))
    node = np.empty(ncomp, dtype=np.int64)
    node[rank] = comp_node
    return Covers(piece_covers=rank[label].reshape(-1, 3), node=node)


def star_pieces(grid: Grid, pieces: Pieces, nodes: np.ndarray) -> np.ndarray:
    """Ids (sorted) of the pieces whose triangle has one of ``nodes`` (sorted) as a vertex."""
    nodes = np.asarray(nodes, dtype=np.int64)
    jr, ir = nodes // grid.nx, nodes % grid.nx
    di, dj = np.meshgrid(np.arange(-2, 2), np.arange(-1, 1))
    ii = (ir[:, None] + di.ravel()).ravel()
    jj = (jr[:, None] + dj.ravel()).ravel()
    ok = (ii >= 0) & (ii < grid.nx - 1) & (jj >= 0) & (jj < grid.ny - 1)
    cells = np.unique(jj[ok] * (grid.nx - 1) + ii[ok])
    tris = np.stack([2 * cells, 2 * cells + 1], axis=1).ravel()
    tris = tris[np.isin(grid.triangle_nodes(tris), nodes).any(axis=1)]
    lo = np.searchsorted(pieces.tri, tris, side="left")
    hi = np.searchsorted(pieces.tri, tris, side="right")
    return np.repeat(lo, hi - lo) + _ramp(hi - lo)


def _ramp(counts: np.ndarray) -> np.ndarray:
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


def update_covers(grid: Grid, pieces: Pieces, old: Covers, splice, affected: np.ndarray,
                  in_place: bool = False) -> tuple[Covers, CoverChange]:
    """Covers after the triangles ``affected`` were re-cut (pieces and splice from ``recut``).

    Only the covers of the affected triangles' nodes are found again, by union-find over the
    pieces of those nodes' stars; every other cover keeps its slots. The numbering is the one a
    build from scratch gives: covers are ordered by node, so the old covers of the re-found
    nodes are contiguous ranges, which the new ones replace; every other cover id shifts by the
    net count inserted before it, and within an unchanged node the order by first slot holds
    because carried-over pieces keep their order. Also says what changed. ``in_place``: the
    old piece covers are not used again and take the new ones (Splice.apply).
    """
    redo_nodes = np.unique(grid.triangle_nodes(affected))
    star = star_pieces(grid, pieces, redo_nodes)
    slot_node = pieces.nodes[star].ravel()                        # local slot 3 * i + k
    redo = np.isin(slot_node, redo_nodes)
    rows, cols = _slot_joins(grid, pieces, star)
    # global slot 3 * p + k -> local slot 3 * i + k (p = star[i])
    rows = 3 * np.searchsorted(star, rows // 3) + rows % 3
    cols = 3 * np.searchsorted(star, cols // 3) + cols % 3
    keep = redo[rows] & redo[cols]
    sub = np.flatnonzero(redo)
    local = np.full(len(slot_node), -1, dtype=np.int64)
    local[sub] = np.arange(len(sub))
    ncomp, comp = connected_components(local[rows[keep]], local[cols[keep]], len(sub))
    comp_node = np.empty(ncomp, dtype=np.int64)
    comp_node[comp] = slot_node[sub]
    global_slot = 3 * star[sub // 3] + sub % 3
    rank = _order(comp_node, comp, global_slot)              # order among the new covers
    sorted_node = np.empty(ncomp, dtype=np.int64)
    sorted_node[rank] = comp_node

    # the old covers of each re-found node are old.node[a:b]; the new ones take their place
    node, old_to_new, new_ids, shift = renumbered(old.node, redo_nodes, np.bincount(
        np.searchsorted(redo_nodes, comp_node), minlength=len(redo_nodes)))
    # new cover of sorted rank q at re-found node k: the node's first new id + (q - c_lo[k])
    c_lo = np.searchsorted(sorted_node, redo_nodes, side="left")
    k_of = np.searchsorted(redo_nodes, sorted_node)
    first_new = np.searchsorted(node, redo_nodes, side="left")
    new_id = first_new[k_of] + np.arange(ncomp) - c_lo[k_of]

    # carried-over pieces keep their covers, shifted; the re-found slots get the new ones
    pc = splice.apply(old.piece_covers, np.zeros((int(splice.count.sum()), 3), np.int64),
                      in_place)
    _shift_piece_covers(grid, pieces, pc, redo_nodes, old_to_new, shift)
    pc.reshape(-1)[global_slot] = new_id[rank[comp]]
    return (Covers(piece_covers=pc, node=node), CoverChange(old_to_new, np.sort(new_id), star))


def renumbered(old_node: np.ndarray, nodes: np.ndarray,
               counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The covers after those of ``nodes`` (sorted) were found again, ``counts`` new ones each:
    (the new node of every cover, old_to_new (-1: found again), the new ids of the re-found
    covers, the shift of the covers after the last of them). Covers are numbered by node, so
    each node's old covers are one range, which its new ones replace; every other cover shifts
    by the net count inserted before it: a few long runs, copied and shifted in place."""
    nodes = np.asarray(nodes, old_node.dtype)     # a mixed search would convert old_node
    counts = np.asarray(counts, np.int64)
    a, b, delta = _node_runs(old_node, nodes, counts)
    start = a + delta[:-1]                              # new id of each node's first cover
    old_to_new = np.arange(len(old_node), dtype=np.int64)
    node = np.empty(len(old_node) + int(delta[-1]), dtype=old_node.dtype)
    for k, (e0, e1) in enumerate(zip(np.concatenate([[0], b]),
                                     np.concatenate([a, [len(old_node)]]))):
        if delta[k]:                                    # the run between re-found nodes
            old_to_new[e0:e1] += delta[k]
        node[e0 + delta[k]:e1 + delta[k]] = old_node[e0:e1]
    for k in range(len(nodes)):
        old_to_new[a[k]:b[k]] = -1
        node[start[k]:start[k] + counts[k]] = nodes[k]
    refound = np.repeat(start, counts) + (np.arange(counts.sum())
                                          - np.repeat(np.cumsum(counts) - counts, counts))
    return node, old_to_new, refound, int(delta[-1])


def carried_by_node(old_values: np.ndarray, old_node: np.ndarray, nodes: np.ndarray,
                    counts: np.ndarray, fill=0) -> np.ndarray:
    """Per-cover values in the numbering ``renumbered(old_node, nodes, counts)`` gives: the
    kept covers' from ``old_values``, copied run by run (no mask over the covers), the
    re-found ones ``fill``."""
    nodes = np.asarray(nodes, old_node.dtype)
    a, b, delta = _node_runs(old_node, nodes, np.asarray(counts, np.int64))
    out = np.empty((len(old_node) + int(delta[-1]),) + old_values.shape[1:], old_values.dtype)
    at = 0
    for k, (e0, e1) in enumerate(zip(np.concatenate([[0], b]),
                                     np.concatenate([a, [len(old_node)]]))):
        out[at:e0 + delta[k]] = fill                    # the re-found covers before the run
        out[e0 + delta[k]:e1 + delta[k]] = old_values[e0:e1]
        at = e1 + delta[k]
    return out


def _node_runs(old_node: np.ndarray, nodes: np.ndarray,
               counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, delta): the old covers of re-found node k are old_node[a[k]:b[k]]; the kept run
    before it (from b[k - 1], or 0) shifts by delta[k], the last one by delta[-1]."""
    a = np.searchsorted(old_node, nodes, side="left")
    b = np.searchsorted(old_node, nodes, side="right")
    return a, b, np.concatenate([[0], np.cumsum(counts - (b - a))])


def _shift_piece_covers(grid: Grid, pieces: Pieces, pc: np.ndarray, redo_nodes: np.ndarray,
                        old_to_new: np.ndarray, shift: int) -> None:
    """Old cover ids of the carried pieces ``pc`` (in the new piece order) to new ones, in
    place: the triangles of the cell rows below those of the re-found nodes have only covers
    before them (unchanged), those above only covers after them (all shifted alike); only the
    pieces in between are looked up."""
    if len(redo_nodes) == 0:
        return
    rows = redo_nodes // grid.nx
    t_lo = 2 * max(int(rows.min()) - 1, 0) * (grid.nx - 1)
    t_hi = 2 * (int(rows.max()) + 1) * (grid.nx - 1)
    p_lo, p_hi = np.searchsorted(pieces.tri, [t_lo, t_hi])
    mid = pc[p_lo:p_hi]
    mid[:] = old_to_new[mid]
    if shift:
        above = pc[p_hi:]
        above += shift


def part_labels(covers: Covers) -> np.ndarray:
    """The part (0, 1, ...) of each piece: pieces joined through shared covers form a part,
    numbered in the order of their lowest piece."""
    n = len(covers.piece_covers)
    if n == 0:
        return np.zeros(0, np.int64)
    pieces = np.repeat(np.arange(n), 3)
    _, label = connected_components(pieces, n + covers.piece_covers.ravel(), n + covers.n)
    _, first, part = np.unique(label[:n], return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return rank[part]


def cover_part_labels(covers: Covers, piece_part: np.ndarray) -> np.ndarray:
    """The part of each cover (ncovers,), from its pieces' parts (``part_labels``)."""
    cover_part = np.zeros(covers.n, dtype=np.int64)
    cover_part[covers.piece_covers.ravel()] = np.repeat(piece_part, 3)
    return cover_part


def count_parts(covers: Covers) -> int:
    """Number of separate parts of the material: pieces joined through shared covers."""
    labels = part_labels(covers)
    return int(labels.max()) + 1 if len(labels) else 0
