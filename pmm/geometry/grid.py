"""The mathematical mesh: a regular grid of equilateral triangles that covers every body.

Rows of nodes lie at y = oy + j * h * sqrt(3)/2; odd rows are shifted by h/2. Indices (i, j)
are absolute (node (0, 0) is the grid origin), so a grid built for a larger box has the same
nodes where the two overlap. Each strip between rows j and j+1 holds an "up" and a "down"
triangle per column i, both listed counter-clockwise.

``moved`` relocates a few nodes (pmm.geometry.tipnodes: the node nearest each crack tip sits on
the tip, so the jump reaches it as in body-fitted P1). The topology, the ids and the numbering
stay the grid's; only the triangles around a moved node change shape, and ``moved_triangles``
names them so that what assumes the regular shape (whole pieces, the up/down strain matrices)
treats them on their own.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

SQRT3 = np.sqrt(3.0)


@dataclass(frozen=True)
class Grid:
    """A window of the infinite triangular grid of edge ``h`` and origin ``origin``."""

    h: float
    origin: tuple[float, float]
    i0: int
    j0: int
    nx: int  # nodes per row
    ny: int  # rows
    moved: tuple = ()  # ((node id, x, y), ...) ascending by node: nodes off their grid place

    @property
    def dy(self) -> float:
        return self.h * SQRT3 / 2.0

    @property
    def triangle_area(self) -> float:
        return self.h * self.h * SQRT3 / 4.0

    @property
    def n_triangles(self) -> int:
        return 2 * (self.nx - 1) * (self.ny - 1)

    def regular_xy(self, nodes: np.ndarray) -> np.ndarray:
        """Coordinates (n, 2) of node ids at their places in the regular grid."""
        nodes = np.asarray(nodes)
        jj = nodes // self.nx + self.j0
        ii = nodes % self.nx + self.i0
        x = self.origin[0] + (ii + 0.5 * (jj % 2)) * self.h
        y = self.origin[1] + jj * self.dy
        return np.stack([x, y], axis=-1)

    def node_xy(self, nodes: np.ndarray) -> np.ndarray:
        """Coordinates (n, 2) of node ids (moved nodes where they were moved to)."""
        xy = self.regular_xy(nodes)
        if self.moved:
            ids = self.moved_nodes
            nodes = np.asarray(nodes)
            k = np.minimum(np.searchsorted(ids, nodes), len(ids) - 1)
            hit = ids[k] == nodes
            if hit.any():
                xy[hit] = self.moved_xy[k[hit]]
        return xy

    @cached_property
    def moved_nodes(self) -> np.ndarray:
        """Ids (ascending) of the moved nodes."""
        return np.array([m[0] for m in self.moved], dtype=np.int64)

    @cached_property
    def moved_xy(self) -> np.ndarray:
        """Where the moved nodes are (k, 2)."""
        return np.array([m[1:] for m in self.moved], dtype=float).reshape(-1, 2)

    @cached_property
    def moved_triangles(self) -> np.ndarray:
        """Ids (ascending) of the triangles that have a moved node: their shape is not the
        regular one."""
        return self.star_triangles(self.moved_nodes)

    def star_triangles(self, nodes: np.ndarray) -> np.ndarray:
        """Ids (ascending) of the triangles of the window that have one of ``nodes``."""
        nodes = np.asarray(nodes, dtype=np.int64)
        if len(nodes) == 0:
            return np.zeros(0, np.int64)
        jr, ir = nodes // self.nx, nodes % self.nx
        di, dj = np.meshgrid(np.arange(-2, 2), np.arange(-1, 1))
        ii = (ir[:, None] + di.ravel()).ravel()
        jj = (jr[:, None] + dj.ravel()).ravel()
        ok = (ii >= 0) & (ii < self.nx - 1) & (jj >= 0) & (jj < self.ny - 1)
        cells = np.unique(jj[ok] * (self.nx - 1) + ii[ok])
        tris = np.stack([2 * cells, 2 * cells + 1], axis=1).ravel()
        return tris[np.isin(self.triangle_nodes(tris), nodes).any(axis=1)]

    def is_moved_triangle(self, tris: np.ndarray) -> np.ndarray:
        """(n,) bool: the triangles ``tris`` have a moved node."""
        tris = np.asarray(tris)
        moved = self.moved_triangles
        if len(moved) == 0:
            return np.zeros(tris.shape, dtype=bool)
        k = np.minimum(np.searchsorted(moved, tris), len(moved) - 1)
        return moved[k] == tris

    def triangle_nodes(self, tris: np.ndarray) -> np.ndarray:
        """Node ids (n, 3), counter-clockwise, of triangle ids."""
        tris = np.asarray(tris)
        down = tris % 2
        cell = tris // 2
        jr = cell // (self.nx - 1)          # strip index relative to j0
        ir = cell % (self.nx - 1)
        odd = (jr + self.j0) % 2 == 1
        n00 = jr * self.nx + ir             # (i, j)
        n10 = n00 + 1                       # (i+1, j)
        n01 = n00 + self.nx                 # (i, j+1)
        n11 = n01 + 1                       # (i+1, j+1)
        # even strip: up (00, 10, 01), down (10, 11, 01); odd strip: up (00, 10, 11), down (00, 11, 01)
        odd_up = odd & (down == 0)
        out = np.empty(tris.shape + (3,), dtype=np.int64)
        out[..., 0] = np.where((down == 1) & ~odd, n10, n00)
        out[..., 1] = np.where(down == 0, n10, n11)
        out[..., 2] = np.where(odd_up, n11, n01)
        return out

    def triangle_xy(self, tris: np.ndarray) -> np.ndarray:
        """Vertex coordinates (n, 3, 2) of triangle ids."""
        return self.node_xy(self.triangle_nodes(tris))

    def locate(self, xy: np.ndarray) -> np.ndarray:
        """Id of the triangle that holds each point (n, 2); -1 outside the window."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        ox, oy = self.origin
        h = self.h
        jf = (xy[:, 1] - oy) / self.dy
        j = np.floor(jf).astype(np.int64)
        t = jf - j                                  # height within the strip, 0..1
        odd = (j % 2) == 1
        # x in units of h, relative to node (i, j) of the lower row
        xl = (xy[:, 0] - ox) / h - 0.5 * odd
        i = np.floor(xl - 0.5 * t * (~odd) + 0.5 * t * odd).astype(np.int64)
        # candidate cells: test up/down of columns i-1..i+1 by barycentric coordinates, all
        # six at once; the first candidate (in that order) that holds the point wins
        di = np.repeat(np.arange(-1, 2), 2)
        down = np.tile(np.arange(2), 3)
        ir = i[:, None] + di - self.i0
        jr = np.repeat((j - self.j0)[:, None], len(di), axis=1)
        ok = (ir >= 0) & (ir < self.nx - 1) & (jr >= 0) & (jr < self.ny - 1)
        tri = np.where(ok, 2 * (jr * (self.nx - 1) + ir) + down, 0).ravel()
        lam = barycentric(self.regular_xy(self.triangle_nodes(tri)), np.repeat(xy, len(di), 0))
        inside = ok & (lam.min(axis=1) >= -1e-12).reshape(ok.shape)
        tri = tri.reshape(ok.shape)
        first = np.argmax(inside, axis=1)
        best = np.where(inside.any(axis=1), tri[np.arange(len(xy)), first], -1).astype(np.int64)
        if self.moved:
            # a moved node's star covers the same hexagon: find the point among its triangles
            redo = np.flatnonzero(self.is_moved_triangle(best) & (best >= 0))
            if len(redo):
                tris = self.moved_triangles
                lam = barycentric(np.repeat(self.triangle_xy(tris)[None], len(redo), 0)
                                  .reshape(-1, 3, 2), np.repeat(xy[redo], len(tris), 0))
                inside = (lam.min(axis=1) >= -1e-12).reshape(len(redo), len(tris))
                best[redo] = np.where(inside.any(axis=1), tris[np.argmax(inside, axis=1)],
                                      best[redo])
        return best


def grid_covering(bounds: tuple[float, float, float, float], h: float,
                  origin: tuple[float, float] = (0.0, 0.0)) -> Grid:
    """The smallest grid window (plus a margin of one triangle) that covers ``bounds``."""
    xmin, ymin, xmax, ymax = bounds
    dy = h * SQRT3 / 2.0
    j0 = int(np.floor((ymin - origin[1]) / dy)) - 1
    j1 = int(np.ceil((ymax - origin[1]) / dy)) + 1
    i0 = int(np.floor((xmin - origin[0]) / h)) - 2
    i1 = int(np.ceil((xmax - origin[0]) / h)) + 2
    return Grid(h=h, origin=(float(origin[0]), float(origin[1])), i0=i0, j0=j0,
                nx=i1 - i0 + 1, ny=j1 - j0 + 1)


def barycentric(tri_xy: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (n, 3) of points xy (n, 2) in triangles tri_xy (n, 3, 2)."""
    a, b, c = tri_xy[:, 0], tri_xy[:, 1], tri_xy[:, 2]
    v0, v1, v2 = b - a, c - a, xy - a
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    l1 = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / det
    l2 = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / det
    return np.stack([1.0 - l1 - l2, l1, l2], axis=1)


def shape_functions(tri_xy: np.ndarray) -> np.ndarray:
    """Affine barycentric functions of triangles (n, 3, 2) as coefficients (n, 3, 3).

    phi_k(x, y) = c[k, 0] + c[k, 1] x + c[k, 2] y.
    """
    n = tri_xy.shape[0]
    m = np.ones((n, 3, 3))
    m[:, :, 1:] = tri_xy            # rows: vertices [1, x, y]
    # phi_k(vertex_l) = delta_kl  =>  M @ C^T = I  =>  C = inv(M)^T
    return np.transpose(np.linalg.inv(m), (0, 2, 1))
