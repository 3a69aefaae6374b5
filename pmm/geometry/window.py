"""A rank's window of the grid: the strips it cuts, and its covers' places in the global order.

Pure numpy. Rank r owns the node rows [r0, r1) and so the strips [r0, r1) of cells above them
(a piece belongs to the rank that owns its lowest cover, which lies on the lowest node row of
its triangle). It cuts those strips and HALO strips on either side. The cover of a node depends
only on the pieces of the node's star (the two strips around its row), so every node row whose
two strips the window holds ("complete" rows) gets exactly the covers a whole build gives it.
Covers are numbered by node, and nodes row by row, so the complete rows' covers are a
contiguous run of the global numbering: with the count of owned covers on the ranks below (an
exclusive scan), every rank numbers them itself, identically to one rank. The pieces of the
two outermost strips have a cover on an incomplete row; they serve only to complete the rows
next to them and are left out afterwards (pmm.parallel.geometry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .covers import Covers
from .grid import Grid

#: strips cut on either side of the owned ones: the owned pieces' covers and the covers and
#: pieces the owned rows' matrix rows couple to (neighbours of neighbours, ghost-penalty pairs
#: of a neighbouring piece) lie within them (three are needed below, where a pair of the rank
#: underneath can reach an owned row; two would do above)
HALO = 3


@dataclass(frozen=True)
class Window:
    """Node rows [r0, r1) owned, strips [s0, s1) cut, node rows [c0, c1) complete (relative to
    the grid's first row)."""

    r0: int
    r1: int
    s0: int
    s1: int
    c0: int
    c1: int


def window(grid: Grid, r0: int, r1: int, halo: int = HALO) -> Window:
    """The window of the node rows [r0, r1): their strips and ``halo`` strips either side."""
    n_strips = grid.ny - 1
    s0, s1 = max(r0 - halo, 0), min(max(r1, r0) + halo, n_strips)
    # row j is complete when strips j - 1 and j are cut or lie outside the grid
    c0 = 0 if s0 == 0 else s0 + 1
    c1 = grid.ny if s1 == n_strips else s1
    return Window(r0, r1, s0, s1, c0, c1)


def row_split(weights: np.ndarray, size: int) -> np.ndarray:
    """Boundaries (size + 1,) of contiguous ranges of rows with about equal total weight."""
    n = len(weights)
    c = np.concatenate([[0.0], np.cumsum(np.maximum(weights, 0.0))])
    if c[-1] <= 0:
        return (np.arange(size + 1) * n) // size
    b = np.searchsorted(c, np.arange(size + 1) * c[-1] / size, side="left")
    b[0], b[-1] = 0, n
    return np.maximum.accumulate(np.clip(b, 0, n))


def node_rows(grid: Grid, nodes: np.ndarray) -> np.ndarray:
    return np.asarray(nodes) // grid.nx


@dataclass(frozen=True)
class WindowCovers:
    """The window's covers in the global numbering.

    ``piece_covers`` (npieces, 3): the global cover of each slot, -1 where its node row is not
    complete (only pieces of the outer halo strips have such slots). ``first``: the local id of
    the first owned cover; global id = offset + local id - first for complete covers, offset
    the number of covers the ranks below own."""

    local: Covers              # the window's own covers (local numbering, by node)
    complete: np.ndarray       # (n_local,) bool: the cover's node row is complete
    owned: np.ndarray          # (n_owned,) local ids of the owned covers (contiguous)
    first: int

    @property
    def n_owned(self) -> int:
        return len(self.owned)

    def global_ids(self, offset: int) -> np.ndarray:
        """(n_local,) global id of each local cover, -1 for incomplete ones."""
        ids = offset + np.arange(self.local.n) - self.first
        return np.where(self.complete, ids, -1)


def window_covers(grid: Grid, covers: Covers, win: Window) -> WindowCovers:
    """Which of the window's covers are complete and which are owned."""
    row = node_rows(grid, covers.node)
    complete = (row >= win.c0) & (row < win.c1)
    lo = int(np.searchsorted(row, win.r0, side="left"))
    hi = int(np.searchsorted(row, win.r1, side="left"))
    return WindowCovers(covers, complete, np.arange(lo, hi), lo)
