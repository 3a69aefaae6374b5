"""Connected components of an undirected graph given by its edges, in numpy.

pmm's geometry, re-cut, contact search and mechanisms need the components of sparse graphs
(pieces joined through covers, parts coupled by contact). ``scipy.sparse.csgraph`` would do
it, but importing it loads ``scipy.sparse.linalg`` and ``scipy.linalg`` too: about 11 MiB of
every process, on every rank (docs/scaling.md, the start). This is the same labelling without
that import.
"""

from __future__ import annotations

import numpy as np


def connected_components(rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """Components of the undirected graph on nodes 0..n-1 with edges (rows[k], cols[k]).

    Returns (number of components, label of every node), the components numbered 0, 1, ... in
    the order of their lowest node: the labels of
    ``scipy.sparse.csgraph.connected_components(graph, directed=False)``. A node without edges
    is a component of its own; self-loops and repeated edges are allowed.

    Min-label hooking with pointer jumping: every node points to a node of its component no
    larger than itself; each round hooks the root of an edge's larger end under the smaller
    root, then jumps every pointer to its root. A round is a few passes over the edges; the
    roots at the end are the components' lowest nodes.
    """
    n = int(n)
    u, v = np.asarray(rows).ravel(), np.asarray(cols).ravel()
    if u.shape != v.shape:
        raise ValueError(f"rows and cols differ in length: {u.size} against {v.size}")
    if u.size and (min(u.min(), v.min()) < 0 or max(u.max(), v.max()) >= n):
        raise ValueError(f"an edge's end is outside the nodes 0..{n - 1}")
    index = np.int32 if n < 2**31 else np.int64     # half the memory traffic: 3x faster
    parent = np.arange(n, dtype=index)
    u, v = u.astype(index, copy=False), v.astype(index, copy=False)
    keep = u != v
    u, v = u[keep], v[keep]
    while u.size:
        ru, rv = parent[u], parent[v]
        lo = np.minimum(ru, rv)
        hi = np.maximum(ru, rv)
        live = lo != hi
        if not live.any():
            break
        lo, hi = lo[live], hi[live]
        u, v = u[live], v[live]             # an edge inside one tree stays inside it
        np.minimum.at(parent, hi, lo)       # hi is a root: it hooks under its least neighbour
        _jump(parent)
    root = parent == np.arange(n, dtype=index)
    label = (np.cumsum(root, dtype=index) - 1).astype(np.int32, copy=False)[parent]
    return int(np.count_nonzero(root)), label


def _jump(parent: np.ndarray) -> None:
    """Point every node at its root (in place): parent[x] <= x, roots point at themselves."""
    while True:
        grand = parent[parent]
        if np.array_equal(grand, parent):
            return
        parent[:] = grand
